#pragma once
// When a loop is worth a team of threads. A parallel region's fork, join and barriers cost a
// few microseconds on an idle machine, but on a loaded one each barrier can wait a scheduler
// time slice (milliseconds) for a thread whose core another job holds: the quickstart (44
// particles) took 1.7 s with one thread and 2.4 to 6.6 s with two while a busy process ran on
// each core (BENCHMARKS.md, "Threads on a shared machine"). Below kMinParallelItems items a
// region runs on the calling thread alone. Results do not depend on it: every parallel loop
// gives the same bits for any thread count (tests/unit/test_threading.cpp).
#include <cstddef>

namespace electrodem {

inline constexpr std::size_t kMinParallelItems = 256;

/// For `#pragma omp parallel if (worthThreads(n))`.
constexpr bool worthThreads(std::size_t items) {
  return items >= kMinParallelItems;
}

/// The first item of block t of `blocks` contiguous blocks of 0 ... n - 1 that share the work
/// evenly: work(i) is the work of the items before i (non-decreasing, work(0) = 0; e.g. a
/// list's entry offsets plus a constant per item). Block t is [blockStart(t), blockStart(t + 1)).
template <class Work>
std::size_t blockStart(std::size_t n, int t, int blocks, Work&& work) {
  if (t <= 0) return 0;
  if (t >= blocks) return n;
  const double target = static_cast<double>(work(n)) * t / blocks;
  std::size_t lo = 0, hi = n; // the first item whose work before it reaches the target
  while (lo < hi) {
    const std::size_t mid = lo + (hi - lo) / 2;
    if (static_cast<double>(work(mid)) < target)
      lo = mid + 1;
    else
      hi = mid;
  }
  return lo;
}

} // namespace electrodem
