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

} // namespace electrodem
