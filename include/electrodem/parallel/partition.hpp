#pragma once
// Spatial domain decomposition across MPI ranks (docs/parallel.md): Zoltan's geometric
// partitioners assign each particle an owner rank and each rank a subdomain box.
#include "electrodem/core/vec3.hpp"

#include <mpi.h>

#include <cstdint>
#include <span>
#include <vector>

namespace electrodem::parallel {

/// A closed axis-aligned box. An empty one (a rank that owns nothing) has lo > hi.
struct Box {
  Vec3 lo, hi;
  bool empty() const { return lo.x > hi.x || lo.y > hi.y || lo.z > hi.z; }
  bool contains(const Vec3& p) const {
    return p.x >= lo.x && p.x <= hi.x && p.y >= lo.y && p.y <= hi.y && p.z >= lo.z && p.z <= hi.z;
  }
  /// Euclidean distance from p to the box (0 inside); infinite for an empty box.
  double distance(const Vec3& p) const;
};

enum class PartitionMethod {
  Rcb,  ///< recursive coordinate bisection: boxes are the bisection's cells
  Hsfc, ///< Hilbert space-filling curve: boxes are the owned particles' bounding boxes
};

struct PartitionOptions {
  PartitionMethod method = PartitionMethod::Rcb;
  /// Zoltan's IMBALANCE_TOL: the largest accepted (max rank weight) / (mean rank weight).
  double imbalanceTolerance = 1.05;
};

struct Partition {
  std::vector<int> owner; ///< the new owner rank of each local particle (input order)
  /// Each rank's subdomain (index = rank), the same on every rank. Every particle lies in
  /// its owner's box. Rcb: the bisection cell clipped to the particles' global bounding box
  /// (its outer faces are infinite otherwise); Hsfc: the bounding box of the owned particles.
  std::vector<Box> boxes;
  /// Rcb: each rank's bisection cell, unclipped (outer faces infinite): the cells tile space,
  /// so assignToCells() can place particles by them later. Hsfc: empty.
  std::vector<Box> cells;
};

/// Partitions the particles that the ranks of `comm` hold (positions and global ids, one
/// per local particle; weights one per particle, or empty for equal weights) over the ranks
/// of comm (fewer than two per rank in all: every one to rank 0, whose box is unbounded, the
/// others' empty). Collective. Deterministic: the same particles on the same ranks, in the same
/// local order, give the same partition. Throws InvalidArgument on spans of unequal
/// length, a non-finite position or a negative or non-finite weight (on the rank that sees
/// it, after which the others wait: check inputs before calling in production code), and
/// std::runtime_error when Zoltan fails.
/// partSizes: each rank's share of the total weight (index = rank, the same on every rank;
/// relative, any positive scale), or empty for equal shares: a slower rank gets less.
Partition partition(MPI_Comm comm, std::span<const Vec3> positions,
                    std::span<const std::uint64_t> ids, std::span<const double> weights = {},
                    const PartitionOptions& options = {}, std::span<const double> partSizes = {});

/// The partition that keeps the given cells (Partition::cells of an earlier one): each local
/// particle to the first rank whose cell holds it, the boxes those cells clipped to the
/// particles' global bounding box (as partition() clips them). Collective. Throws
/// InvalidArgument for a particle in no cell (the cells must tile space).
Partition assignToCells(MPI_Comm comm, std::span<const Vec3> positions, std::span<const Box> cells);

} // namespace electrodem::parallel
