#pragma once
// Anderson acceleration of a fixed-point iteration x <- G(x): the next iterate is
// the affine combination of the last m images G(x_j) whose residuals f_j = G(x_j) - x_j
// combine to the smallest norm (Walker & Ni, SIAM J. Numer. Anal. 49 (2011), "type II"):
//   gamma = argmin |f_k - dF gamma|^2 + lambda |gamma|^2,   x_{k+1} = G(x_k) - dG gamma,
// with dF, dG the differences of consecutive residuals and images. It works on a flat vector
// of doubles, so it knows nothing of particles: the phi-scheme packs its state into one.
#include "electrodem/core/exact_sum.hpp"

#include <cstddef>
#include <cstdint>
#include <functional>
#include <span>
#include <vector>

namespace electrodem {

struct AndersonParams {
  /// m: the number of past differences kept (2 to 8 are useful).
  int window = 4;
  /// lambda of the least-squares problem relative to |dF|_F^2 / m (Tikhonov): keeps the
  /// mixing step bounded when two differences are nearly parallel.
  double regularization = 1e-10;
  /// Fall back to the plain iteration when a mixed iterate raised the residual norm.
  bool safeguard = true;
  /// Drop the oldest differences while the condition number of dF^T dF exceeds this.
  double maxCondition = 1e10;
};

/// Throws InvalidArgument naming the bad value.
void validate(const AndersonParams& p);

/// Where the dot products of the least squares run. The vector is made of blocks (one
/// particle's entries, AndersonMixer::reset); a dot product adds each block's products in
/// order and the blocks' sums exactly (ExactSum), so its bits depend neither on the order of
/// the blocks nor on their split between threads or processes, and a vector spread over
/// processes (each mixing its own blocks) gets the mixing weights one process would.
struct AndersonReduction {
  /// One flag per block: whether this process's dot products count it (it owns the
  /// particle). Empty: every block. An uncounted block is still mixed, with the weights.
  std::span<const std::uint8_t> counted;
  /// Sums each ExactSum over the processes, in place (collective). Empty: one process.
  std::function<void(std::span<ExactSum>)> reduce;
};

class AndersonMixer {
public:
  explicit AndersonMixer(AndersonParams p = {});
  const AndersonParams& params() const { return p_; }

  /// What next() did.
  enum class Outcome {
    Plain,   ///< x_{k+1} = G(x_k): no differences yet (first call after reset())
    Mixed,   ///< the Anderson combination
    Fallback ///< the safeguard: the mixed iterate x_k raised the residual; x_{k+1} is the
             ///< previous image G(x_{k-1}) and the window restarts
  };

  /// Starts a new solve for vectors of length n in blocks of `block` entries (keeps the
  /// buffers' memory). Throws InvalidArgument unless block >= 1 divides n.
  void reset(std::size_t n, std::size_t block = 1);
  /// Given the iterate x = x_k that was fed to the map and its image g = G(x_k), overwrites
  /// x with the next iterate x_{k+1}. Collective over the processes of `reduction`: every
  /// one calls it with its own blocks and gets the same Outcome.
  Outcome next(std::span<double> x, std::span<const double> g,
               const AndersonReduction& reduction = {});
  /// Euclidean norm of the last residual G(x_k) - x_k given to next().
  double residualNorm() const { return fNorm_; }
  /// Differences in the window now.
  int columns() const { return cols_; }
  /// Counters since construction, for run statistics.
  long fallbacks() const { return fallbacks_; }
  long dropped() const { return dropped_; }

private:
  void dropOldest();
  void clearWindow();
  /// out[k] = a_k . b_k over the counted blocks of every process (one reduction).
  void dots(std::span<const double* const> a, std::span<const double* const> b,
            std::span<double> out, const AndersonReduction& reduction);

  AndersonParams p_;
  std::size_t n_ = 0;
  int cols_ = 0;
  std::vector<double> dF_, dG_;           ///< columns, oldest first, each of length n_
  std::vector<double> fPrev_, gPrev_, f_; ///< f_{k-1}, G(x_{k-1}), f_k
  std::size_t block_ = 1;
  /// dF^T dF of the columns in the window, window x window row-major (a new column adds a
  /// row and a column; a drop shifts them).
  std::vector<double> H_;
  std::vector<ExactSum> sums_; ///< scratch of dots()
  double fNorm_ = 0.0, fPrevNorm_ = 0.0;
  bool havePrev_ = false, lastMixed_ = false;
  long fallbacks_ = 0, dropped_ = 0;
};

} // namespace electrodem
