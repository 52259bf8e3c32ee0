#pragma once
// The two interaction lists a force evaluation walks (docs/model.md §10): contacts and near field,
// plus the Barnes-Hut tree when the near field sums all pairs.
#include "electrodem/neighbor/multipole_tree.hpp"
#include "electrodem/neighbor/neighbor_list.hpp"
#include "electrodem/state/particles.hpp"

#include <cmath>
#include <limits>
#include <span>

namespace electrodem {

/// What the lists need of the near-field law (docs/model.md §5): whether it acts, its
/// centre-distance cut-off (infinite: all pairs), and whether an all-pairs sum goes through
/// a Barnes-Hut tree of opening angle theta. The force layer fills it from the law
/// (nearFieldRange() of force/force_model.hpp); the lists do not see the laws.
struct NearFieldRange {
  bool enabled = false;
  double cutoff = std::numeric_limits<double>::infinity();
  bool tree = false;
  double theta = 0.5;
  bool allPairs() const { return !std::isfinite(cutoff); }
};

/// The two interaction lists: contacts (range R_i + R_j) and near field (range r_c).
class Interactions {
public:
  Interactions() = default;
  Interactions(const NearFieldRange& nearField, NeighborSettings settings);
  /// Rebuilds whichever list is stale (see NeighborList::update).
  void update(const ParticleStore& s);
  /// update() of the contact list alone (what the observables read).
  void updateContacts(const ParticleStore& s) { contacts_.update(s); }
  /// Rebuilds the chosen lists at the current positions (the near field's only when used).
  void rebuild(const ParticleStore& s, bool contacts, bool nearField) {
    if (contacts) contacts_.build(s);
    if (nearField && useNearFieldList_) nearField_.build(s);
  }
  /// Rebuilds the lists if particle i alone has moved too far: lets a Gauss-Seidel sweep keep
  /// the lists valid after every single-particle update, not only between sweeps.
  void updateAfterMove(const ParticleStore& s, std::size_t i);
  /// Whether particle i, now at r, has moved too far for the contact or the near-field list
  /// (the test updateAfterMove rebuilds on); read-only.
  bool movedTooFar(std::size_t i, const Vec3& r) const {
    return contacts_.movedTooFar(i, r) || (useNearFieldList_ && nearField_.movedTooFar(i, r));
  }
  /// Rebuilds both lists as their builds described by the states did (NeighborList::restore).
  void restore(const ParticleStore& s, const NeighborListState& contacts,
               const NeighborListState& nearField);
  const NeighborList& contacts() const { return contacts_; }
  const NeighborList& nearField() const { return nearField_; }
  bool nearFieldAllPairs() const { return nearFieldAllPairs_; }
  /// Whether the near field is summed over nearField() (a cut-off list is in use).
  bool usesNearFieldList() const { return useNearFieldList_; }
  /// The Barnes-Hut tree, when the all-pairs near field is summed by one; else null.
  const MultipoleTree* nearFieldTree() const { return useTree_ ? &tree_ : nullptr; }
  /// Rebuilds the tree (if used) at the current positions with the signed measures s_i c_i.
  /// Within a Gauss-Seidel sweep the tree's groups keep the sweep's start positions while
  /// the pairs summed directly see the latest ones; at the fixed point the two agree.
  void updateTree(const ParticleStore& s, std::span<const double> measures);

private:
  NeighborList contacts_, nearField_;
  MultipoleTree tree_;
  bool useNearFieldList_ = false, nearFieldAllPairs_ = false, useTree_ = false;
};

} // namespace electrodem
