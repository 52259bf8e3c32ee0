#include "electrodem/neighbor/interactions.hpp"

#include "electrodem/core/error.hpp"

namespace electrodem {

Interactions::Interactions(const NearFieldRange& nf, NeighborSettings settings)
    : contacts_(CutoffRule{.radiusFactor = 1.0, .fixed = 0.0}, settings) {
  if (nf.enabled) {
    nearFieldAllPairs_ = nf.allPairs();
    // An all-pairs sum has no minimum image: with periodic axes it would sum one copy of an
    // infinite lattice, i.e. something else than the periodic system.
    if (nearFieldAllPairs_ && settings.periodic.any())
      throw InvalidArgument("the near field over all pairs (cut-off = infinity) cannot be used "
                            "with periodic boundaries: give a finite cut-off of at most half "
                            "the period");
    useNearFieldList_ = !nearFieldAllPairs_;
    if (useNearFieldList_)
      nearField_ = NeighborList(CutoffRule{.radiusFactor = 0.0, .fixed = nf.cutoff}, settings);
    useTree_ = nearFieldAllPairs_ && nf.tree;
    if (useTree_) tree_ = MultipoleTree(nf.theta);
  }
}

void Interactions::updateTree(const ParticleStore& s, std::span<const double> measures) {
  if (useTree_) tree_.build(s.positions(), measures);
}

void Interactions::update(const ParticleStore& s) {
  contacts_.update(s);
  if (useNearFieldList_) nearField_.update(s);
}

void Interactions::restore(const ParticleStore& s, const NeighborListState& contacts,
                           const NeighborListState& nearField) {
  contacts_.restore(s, contacts);
  if (useNearFieldList_) nearField_.restore(s, nearField);
}

void Interactions::updateAfterMove(const ParticleStore& s, std::size_t i) {
  const Vec3& r = s.position(i);
  if (contacts_.movedTooFar(i, r)) contacts_.build(s);
  if (useNearFieldList_ && nearField_.movedTooFar(i, r)) nearField_.build(s);
}

} // namespace electrodem
