#pragma once
// Persistent per-contact state (bond flag, tangential spring) keyed by particle pair or by
// particle-wall pair. It lives apart from the interaction lists, so it survives rebuilds.
#include "electrodem/core/vec3.hpp"

#include <cstddef>
#include <cstdint>
#include <span>
#include <unordered_map>

namespace electrodem {

struct ContactHistory {
  bool bonded = false;
  Vec3 spring; ///< Cundall-Strack tangential displacement
};

class PairHistory {
public:
  /// Key of the unordered pair {i, j}.
  static std::uint64_t pairKey(std::size_t i, std::size_t j) {
    const auto a = static_cast<std::uint64_t>(i < j ? i : j);
    const auto b = static_cast<std::uint64_t>(i < j ? j : i);
    return (a << 32) | b;
  }
  static std::uint64_t wallKey(std::size_t i, std::size_t wall) {
    return (static_cast<std::uint64_t>(i) << 32) | static_cast<std::uint64_t>(wall);
  }

  const ContactHistory* findPair(std::size_t i, std::size_t j) const {
    return find(pairs_, pairKey(i, j));
  }
  const ContactHistory* findWall(std::size_t i, std::size_t wall) const {
    return find(walls_, wallKey(i, wall));
  }
  ContactHistory& pair(std::size_t i, std::size_t j) {
    ++version_;
    return pairs_[pairKey(i, j)];
  }
  ContactHistory& wall(std::size_t i, std::size_t w) {
    ++version_;
    return walls_[wallKey(i, w)];
  }
  void erasePair(std::size_t i, std::size_t j) {
    ++version_;
    pairs_.erase(pairKey(i, j));
  }
  void eraseWall(std::size_t i, std::size_t w) {
    ++version_;
    walls_.erase(wallKey(i, w));
  }

  bool empty() const { return pairs_.empty() && walls_.empty(); }
  std::size_t pairCount() const { return pairs_.size(); }
  std::size_t wallCount() const { return walls_.size(); }
  std::size_t bondCount() const;
  void clear() {
    ++version_;
    pairs_.clear();
    walls_.clear();
  }

  using Map = std::unordered_map<std::uint64_t, ContactHistory>;
  Map& pairs() {
    ++version_;
    return pairs_;
  }
  Map& walls() {
    ++version_;
    return walls_;
  }
  const Map& pairs() const { return pairs_; }
  const Map& walls() const { return walls_; }
  /// Removes the pair (wall: false) or wall (true) entries for which pred(key, entry) holds;
  /// changes version() only if one was removed.
  template <class Pred>
  std::size_t eraseIf(bool wall, Pred pred) {
    const std::size_t removed = std::erase_if(
        wall ? walls_ : pairs_, [&](const auto& kv) { return pred(kv.first, kv.second); });
    if (removed > 0) ++version_;
    return removed;
  }
  /// Particles at `removed` (strictly increasing indices) were removed and the others
  /// compacted in order (ParticleStore::remove): drops the entries of removed particles and
  /// re-keys the others with the new indices (i becomes i minus the removed indices below
  /// it), so a bond or spring stays with its two particles. Changes version().
  void removeParticles(std::span<const std::size_t> removed);
  /// Sets the entry of key, in place when it exists (version() unchanged: pointers taken
  /// before stay valid and see the new value), else inserted.
  void store(bool wall, std::uint64_t key, const ContactHistory& entry) {
    Map& m = wall ? walls_ : pairs_;
    if (auto it = m.find(key); it != m.end()) {
      it->second = entry;
    } else {
      m.emplace(key, entry);
      ++version_;
    }
  }
  /// Counts the accesses that may insert or erase entries (the non-const ones other than an
  /// in-place store()): a cache of entry pointers (HistorySlots) taken at one version is
  /// valid while it is unchanged.
  /// Pointers into the maps themselves survive inserts and rehashing, not erasure.
  std::uint64_t version() const { return version_; }

private:
  static const ContactHistory* find(const Map& m, std::uint64_t k) {
    if (m.empty()) return nullptr;
    auto it = m.find(k);
    return it == m.end() ? nullptr : &it->second;
  }
  Map pairs_, walls_;
  std::uint64_t version_ = 0;
};

} // namespace electrodem
