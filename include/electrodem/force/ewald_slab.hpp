#pragma once
// The Ewald sum for charges periodic along two axes in a slab (docs/model.md §5, "The periodic
// slab"): the system is made periodic along the third axis too, with an empty gap that
// stretches the cell to slabFactor times the charges' extent (and to a gap of at least L
// ln(1 / accuracy) / (2 pi), L the smaller period), and the Yeh-Berkowitz term
// removes the interaction of the copies' dipoles along that axis (Yeh & Berkowitz, J. Chem.
// Phys. 111 (1999) 3155; LAMMPS' `kspace_modify slab`). The sources must be neutral (with a
// grounded substrate they are: each charge and its image). Fields are per unit of k = 1 /
// (4 pi eps).
#include "electrodem/core/vec3.hpp"
#include "electrodem/geometry/periodic_box.hpp"

#include <array>
#include <cstddef>
#include <span>
#include <vector>

namespace electrodem {

class EwaldSlab {
public:
  /// What prepare() chose: the splitting alpha, the real-space cut-off, the largest
  /// wave-vector index per axis, the slab axis, and the cell's lengths and volume.
  struct Params {
    double alpha = 0.0, cutoff = 0.0;
    std::array<int, 3> nmax{};
    int slabAxis = 0;
    std::array<double, 3> length{};
    double volume = 0.0;
    std::size_t waveVectors = 0; ///< k vectors in the half space summed
  };

  /// Sets the sum up for sources (positions, charges) in box, periodic along exactly two axes,
  /// at relative accuracy `accuracy` (the real-space and reciprocal truncations are each about
  /// exp(-(alpha r_c)^2) = accuracy): r_c is half the smaller period, alpha = sqrt(-ln
  /// accuracy) / r_c, k_max = 2 alpha sqrt(-ln accuracy). Computes the structure factors.
  void prepare(const PeriodicBox& box, std::span<const Vec3> sources, std::span<const double> q,
               double accuracy, double slabFactor);

  /// The field E / k at r of every source but `self` (a source index, or -1: none): real space
  /// by minimum image along the periodic axes, the reciprocal sum and the slab term.
  Vec3 field(const Vec3& r, std::ptrdiff_t self) const;

  const Params& params() const { return p_; }

private:
  Params p_;
  std::span<const Vec3> src_;
  std::span<const double> q_;
  std::array<bool, 3> periodic_{};
  std::vector<Vec3> k_; ///< half space, |k| <= k_max
  std::vector<std::array<int, 3>> n_;
  std::vector<double> weight_;          ///< 2 (4 pi / V) exp(-k^2 / (4 alpha^2)) / k^2
  std::vector<double> cosSum_, sinSum_; ///< sum_j q_j cos(k.r_j), sum_j q_j sin(k.r_j)
  double dipole_ = 0.0;                 ///< M = sum_j q_j r_j along the slab axis
  double origin_ = 0.0;                 ///< the cell's low edge along the slab axis
};

} // namespace electrodem
