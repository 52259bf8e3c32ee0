#pragma once
// Union-find with path halving and union by size: the connected groups (clusters) of the
// observables, on one process and over the processes of a distributed run.
#include <cstddef>
#include <numeric>
#include <utility>
#include <vector>

namespace electrodem {

class DisjointSets {
public:
  explicit DisjointSets(std::size_t n) : parent_(n), size_(n, 1) {
    std::iota(parent_.begin(), parent_.end(), std::size_t{0});
  }
  std::size_t find(std::size_t i) {
    while (parent_[i] != i) {
      parent_[i] = parent_[parent_[i]];
      i = parent_[i];
    }
    return i;
  }
  void unite(std::size_t a, std::size_t b) {
    a = find(a);
    b = find(b);
    if (a == b) return;
    if (size_[a] < size_[b]) std::swap(a, b);
    parent_[b] = a;
    size_[a] += size_[b];
  }
  std::size_t size() const { return parent_.size(); }

private:
  std::vector<std::size_t> parent_, size_;
};

} // namespace electrodem
