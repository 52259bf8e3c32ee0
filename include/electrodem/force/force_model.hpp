#pragma once
// The choice of force laws and their global parameters: what a scenario selects.
#include "electrodem/force/contact_law_set.hpp"
#include "electrodem/force/models/coulomb.hpp"
#include "electrodem/force/models/dielectrophoresis.hpp"
#include "electrodem/force/models/drag.hpp"
#include "electrodem/force/models/gravity.hpp"
#include "electrodem/force/models/lorentz.hpp"
#include "electrodem/force/models/near_field.hpp"
#include "electrodem/force/models/thermal.hpp"
#include "electrodem/geometry/contact_geometry.hpp"
#include "electrodem/geometry/wall.hpp"
#include "electrodem/neighbor/interactions.hpp"

#include <cstdint>
#include <vector>

namespace electrodem {

/// How an all-particle force evaluation (ForceField::forcesOnAll, System::computeForces) visits
/// the pairs of a list. Half: each pair once (Newton's third law), at the entry of its lower
/// particle, and both partners gather the result; Full: every particle sums its own list
/// (forceOn), so each pair is evaluated twice. A Gauss-Seidel or coloured sweep evaluates one
/// particle at a time and always uses forceOn.
enum class PairEvaluation { Half, Full };

/// The contact laws (ContactLawSet: normal, friction, dissipation, rolling, bond; each
/// variant's first law by default) and the rest of the model.
struct ForceModel : ContactLawSet {
  bool contacts = true; ///< particle-particle contacts (and bonds)
  ThermalSoftening thermal;
  NearFieldLaw nearField;
  LorentzLaw lorentz;
  CoulombLaw coulomb;                     ///< off by default (docs/model.md §5)
  DielectrophoresisLaw dielectrophoresis; ///< off by default (docs/model.md §5)
  DragLaw drag;                           ///< chow by default (docs/model.md §6)
  GravityLaw gravity;
  std::vector<Wall> walls;
  /// Contact pairs in an all-particle evaluation: Half gives forces bitwise equal to Full's.
  PairEvaluation contactPairs = PairEvaluation::Half;
  /// Near-field pairs of a cut-off list in an all-particle evaluation (the all-pairs and tree
  /// sums are always per particle): Half agrees with Full to rounding (another summation
  /// order), is antisymmetric bit for bit and independent of the thread count. Full by
  /// default: the per-particle SSE2 sum reads only positions, while the half gather reads a
  /// 24-byte result per entry through the mirror, out of cache for long rows; it was 1.3x
  /// slower on 20k particles with about 120 near-field neighbours each (BM_ComputeForces).
  PairEvaluation nearFieldPairs = PairEvaluation::Full;
};

/// Throws InvalidArgument naming the bad parameter (negative coefficient, non-unit normal...).
void validate(const ForceModel& m, std::size_t speciesCount);

/// What the interaction lists need of the model's near-field law.
inline NearFieldRange nearFieldRange(const ForceModel& m) {
  return {.enabled = m.nearField.enabled,
          .cutoff = m.nearField.cutoff,
          .tree = m.nearField.sum == NearFieldSum::Tree,
          .theta = m.nearField.theta};
}

} // namespace electrodem
