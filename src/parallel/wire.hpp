#pragma once
// Helpers shared by the MPI exchanges of src/parallel: counts and displacements for
// MPI_Alltoallv, with a check that the byte counts fit MPI's int.
#include "electrodem/core/error.hpp"

#include <mpi.h>

#include <cstddef>
#include <limits>
#include <vector>

namespace electrodem::parallel::detail {

struct Layout {
  std::vector<int> counts, displs;
  std::size_t total = 0;
};

/// Displacements of the counts (each an entry count times `unit` bytes): int, as MPI wants.
inline Layout layoutOf(const std::vector<std::size_t>& counts, std::size_t unit) {
  Layout l;
  for (const std::size_t c : counts) {
    const std::size_t bytes = c * unit;
    require(l.total + bytes <= static_cast<std::size_t>(std::numeric_limits<int>::max()),
            "bytes exchanged with the other ranks", l.total + bytes,
            "below 2^31 per rank and exchange");
    l.counts.push_back(static_cast<int>(bytes));
    l.displs.push_back(static_cast<int>(l.total));
    l.total += bytes;
  }
  return l;
}

/// Sends `send` counts (one per rank) and returns what every rank sends to this one.
inline std::vector<std::size_t> exchangeCounts(MPI_Comm comm,
                                               const std::vector<std::size_t>& send) {
  std::vector<std::uint64_t> s(send.begin(), send.end()), r(send.size());
  MPI_Alltoall(s.data(), 1, MPI_UINT64_T, r.data(), 1, MPI_UINT64_T, comm);
  return {r.begin(), r.end()};
}

/// One MPI_Alltoallv of raw bytes laid out by `send` and `recv`.
inline void alltoallvBytes(MPI_Comm comm, const void* sendBuf, const Layout& send, void* recvBuf,
                           const Layout& recv) {
  MPI_Alltoallv(sendBuf, send.counts.data(), send.displs.data(), MPI_BYTE, recvBuf,
                recv.counts.data(), recv.displs.data(), MPI_BYTE, comm);
}

/// Every rank's `mine` (trivially copyable), concatenated in rank order, on `root` (empty
/// elsewhere); with `counts`, on root each rank's element count.
template <class T>
std::vector<T> gatherToRoot(MPI_Comm comm, const std::vector<T>& mine, int root,
                            std::vector<std::size_t>* counts = nullptr) {
  int rank = 0, ranks = 1;
  MPI_Comm_rank(comm, &rank);
  MPI_Comm_size(comm, &ranks);
  require(mine.size() * sizeof(T) <= static_cast<std::size_t>(std::numeric_limits<int>::max()),
          "bytes gathered from a rank", mine.size() * sizeof(T), "below 2^31");
  const int bytes = static_cast<int>(mine.size() * sizeof(T));
  std::vector<int> sizes(static_cast<std::size_t>(ranks)), displs(sizes.size());
  MPI_Gather(&bytes, 1, MPI_INT, sizes.data(), 1, MPI_INT, root, comm);
  std::vector<T> all;
  if (rank == root) {
    std::vector<std::size_t> n(sizes.size());
    for (std::size_t r = 0; r < sizes.size(); ++r)
      n[r] = static_cast<std::size_t>(sizes[r]) / sizeof(T);
    const Layout l = layoutOf(n, sizeof(T));
    displs = l.displs;
    all.resize(l.total / sizeof(T));
    if (counts) *counts = std::move(n);
  }
  MPI_Gatherv(mine.data(), bytes, MPI_BYTE, all.data(), sizes.data(), displs.data(), MPI_BYTE, root,
              comm);
  return all;
}

/// gatherToRoot() split by rank: one vector per rank on `root` (empty elsewhere).
template <class T>
std::vector<std::vector<T>> gatherPerRank(MPI_Comm comm, const std::vector<T>& mine, int root) {
  std::vector<std::size_t> counts;
  const std::vector<T> all = gatherToRoot(comm, mine, root, &counts);
  std::vector<std::vector<T>> out;
  std::size_t at = 0;
  for (const std::size_t c : counts) {
    out.emplace_back(all.begin() + static_cast<std::ptrdiff_t>(at),
                     all.begin() + static_cast<std::ptrdiff_t>(at + c));
    at += c;
  }
  return out;
}

} // namespace electrodem::parallel::detail
