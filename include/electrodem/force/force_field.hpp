#pragma once
// Evaluates the total force and moment on one particle from the current state (docs/model.md §1,
// (2.1)). Per-particle evaluation is what the staggered Gauss-Seidel sweep needs (§9, §12.1).
#include "electrodem/force/contact_kernel.hpp"
#include "electrodem/force/ewald_slab.hpp"
#include "electrodem/force/force_model.hpp"
#include "electrodem/force/pair_history.hpp"
#include "electrodem/neighbor/interactions.hpp"
#include "electrodem/neighbor/mirror_entries.hpp"
#include "electrodem/neighbor/multipole_tree.hpp"
#include "electrodem/state/particles.hpp"
#include "electrodem/state/species.hpp"

#include <cstdint>
#include <span>
#include <vector>

namespace electrodem {

struct ParticleForce {
  Vec3 force;
  Vec3 moment;
};

class ForceField {
public:
  ForceField(ForceModel model, SpeciesTable species);

  /// Derives the per-particle data the laws read (K_p,i from temperature, near-field
  /// measures). Call after particles or temperatures change.
  void prepare(const ParticleStore& s);

  /// Force and moment on particle i; dt is the current attempt's step (stick law, §12.3).
  /// The pairs' history is read from the history's rows beside the list's (pair_history.hpp).
  /// nearFieldPositions, when not empty
  /// (one per particle), are the positions the near-field sum reads instead of s's: a
  /// coloured sweep passes a copy so that no thread reads a position another one writes.
  ParticleForce forceOn(std::size_t i, const ParticleStore& s, const Interactions& lists,
                        const PairHistory& history, double dt, EvalPoint at,
                        std::span<const Vec3> nearFieldPositions = {}) const;

  /// Rebuilds the Coulomb tree (or the Ewald slab's structure factors in the periodic box),
  /// when [coulomb] sums by one, over the charged particles and, with a grounded plane, their
  /// images, at the current positions and charges (with the lists: System::updateLists). Within a
  /// Gauss-Seidel sweep the groups keep the sweep's start while the pairs summed directly see the
  /// latest positions, as the near field's.
  void updateCoulombTree(const ParticleStore& s, const PeriodicBox& box = {});
  /// The Coulomb force on particle i ([coulomb]: CoulombLaw::force, or the tree's sum).
  Vec3 coulombForce(std::size_t i, const ParticleStore& s) const;
  /// A bound on |coulombForce(i) - the direct sum| from the tree's truncation (round-off
  /// aside): CoulombLaw::groupErrorBound over the groups particle i takes by their moments.
  /// 0 for the direct sum.
  double coulombErrorBound(std::size_t i, const ParticleStore& s) const;
  /// The dielectrophoretic force on particle i ([dielectrophoresis]): from the field map's
  /// gradient where E acts (a uniform field alone gives none).
  Vec3 dielectrophoreticForce(std::size_t i, const ParticleStore& s) const;

  /// Forces and moments on all particles 0 ... n - 1 (arguments as forceOn's; force and moment
  /// are resized to n). The model's contactPairs and nearFieldPairs choose how the pairs of
  /// the lists are visited (PairEvaluation): Half evaluates each pair once, in parallel over
  /// the lower particles, into per-entry buffers, then every particle gathers its sum in the
  /// order forceOn adds it (body forces, contacts in list order, walls, near field), so the
  /// contact part is bitwise forceOn's. Either way the result does not depend on the thread
  /// count. The buffers and the lists' mirror entries are kept and rebuilt only with a list.
  /// active, when not empty (one flag per particle): only the active particles' forces are
  /// wanted (a domain decomposition's owned particles; the others are copies that are
  /// overwritten): a contact pair of two inactive particles is not evaluated (nor committed
  /// by commitHistory(afterForces)), an inactive particle's force and moment are zero, and
  /// an active particle's are the same bits as without flags.
  void forcesOnAll(const ParticleStore& s, const Interactions& lists, const PairHistory& history,
                   double dt, EvalPoint at, std::vector<Vec3>& force, std::vector<Vec3>& moment,
                   std::span<const std::uint8_t> active = {});

  /// Bonds the contacts of the initial state whose eps is above eps_crit (springs at zero),
  /// so that a pair that starts bonded is bonded in the first step, not only after it (§4).
  /// Contacts below eps_crit get no entry. No-op without bonds.
  void bondInitialOverlaps(const ParticleStore& s, const Interactions& lists,
                           PairHistory& history) const;

  /// Updates bond and spring history on an accepted state (§12.4). afterForces: nothing has
  /// changed since the last forcesOnAll(s, lists, history, dt, Trial), so its half-list pair
  /// results are this state's and their springs are stored instead of evaluating every
  /// contact again (without bonds, whose activation changes the kernel; bitwise the same).
  /// The pair rows are written anew in one pass over the list's rows (PairRows).
  void commitHistory(const ParticleStore& s, const Interactions& lists, PairHistory& history,
                     double dt, bool afterForces = false) const;

  const ForceModel& model() const { return model_; }
  const SpeciesTable& species() const { return species_; }
  /// K_p,i of particle i after thermal softening (4.1).
  double particleStiffness(std::size_t i) const { return kp_[i]; }
  double wallStiffness(std::size_t w) const { return kpWall_[w]; }
  /// Signed near-field measures s_i c_i of (2.15), one per particle.
  std::span<const double> nearFieldMeasures() const { return nfMeasure_; }
  /// Number of particles the derived data was prepared for.
  std::size_t preparedCount() const { return prepared_; }

private:
  /// Kinematics and stiffness of the pair (a, b), seen from a, with what Laws read (its
  /// rStar and mEff: ContactLaws), and of particle i on wall w.
  template <class Laws>
  ContactInput pairInput(const ParticleStore& s, std::size_t a, std::size_t b, double dt,
                         EvalPoint at) const;
  ContactInput wallInput(const ParticleStore& s, std::size_t i, std::size_t w, double dt,
                         EvalPoint at) const;
  /// Calls f(laws) with the model's contact laws as one ContactLaws type (visitContactLaws),
  /// bonds on when the history may hold a bond: the one dispatch of an evaluation.
  template <class F>
  void withContactLaws(const PairHistory& h, F&& f) const;
  /// The body forces on i (gravity, Lorentz, drag), the start of every particle's sum.
  Vec3 bodyForce(std::size_t i, const ParticleStore& s) const;
  /// The contact of the pair (a, b), a < b, b seen at rb (its position, or its periodic
  /// image), with its history (null: none); false when the two do not touch. Both evaluations call
  /// this, so their pair results are the same bits.
  template <class Laws>
  bool pairContact(const Laws& laws, const ParticleStore& s, std::size_t a, std::size_t b,
                   const Vec3& rb, const ContactHistory* hist, double dt, EvalPoint at,
                   ContactOutput& c) const;
  /// Adds i's wall contacts to out; true when there was one.
  template <class Laws>
  bool addWalls(std::size_t i, const Laws& laws, const ParticleStore& s, const PairHistory& h,
                double dt, EvalPoint at, ParticleForce& out) const;
  template <class Laws>
  void forcesOnAllWith(const Laws& laws, const ParticleStore& s, const Interactions& lists,
                       const PairHistory& h, double dt, EvalPoint at, std::vector<Vec3>& force,
                       std::vector<Vec3>& moment, std::span<const std::uint8_t> active);
  /// Half near field, first phase: the force on i from each partner j > i of i's list, at
  /// the entry (the force on j is its negation).
  void nearFieldHalfPairs(std::size_t i, std::span<const Vec3> pos, const NeighborList& list);
  template <class Laws>
  void addContacts(std::size_t i, const Laws& laws, const ParticleStore& s,
                   const Interactions& lists, const PairHistory& h, double dt, EvalPoint at,
                   ParticleForce& out) const;
  void addNearField(std::size_t i, std::span<const Vec3> pos, const Interactions& lists,
                    ParticleForce& out) const;
  template <class Laws>
  void commitWith(const Laws& laws, const ParticleStore& s, const Interactions& lists,
                  PairHistory& history, double dt, bool afterForces) const;

  /// A wall contact's new history entry, computed in parallel by commitWith, then stored.
  struct HistoryUpdate {
    std::uint64_t key;
    ContactHistory entry;
  };
  /// One thread's new pair rows (a contiguous run of rows), before they are copied into place.
  struct RowBuffer {
    std::vector<std::uint32_t> partners;
    std::vector<ContactHistory> entries;
  };
  mutable std::vector<std::vector<HistoryUpdate>> commitBuffers_; ///< per thread (kept)
  mutable std::vector<RowBuffer> commitRowBuffers_;               ///< per thread (kept)
  mutable std::vector<std::size_t> commitFirstRow_;               ///< per thread
  mutable PairRows commitRows_; ///< the new rows, swapped with the history's (buffers kept)

  /// A contact pair's result at the entry of its lower particle (half-list evaluation).
  struct PairResult {
    Vec3 force, momentI, momentJ, spring;
  };
  std::vector<std::uint8_t> contactTouching_; ///< per upper entry: whether its PairResult is set
  std::vector<std::uint8_t> wallTouching_; ///< per particle: a wall contact in the half evaluation
  /// What the pair results were computed for (commitHistory's afterForces check).
  struct PairResultsKey {
    std::uint64_t listStamp = 0, historyVersion = 0;
    double dt = 0.0;
    bool valid = false;
  };
  PairResultsKey pairResultsKey_;
  std::vector<PairResult> contactPairs_; ///< per upper contact-list entry (kept)
  /// Per particle i: the lower entries (partner below the row's particle) of rows 0 ... i.
  std::vector<std::uint32_t> contactLowerThrough_;
  std::vector<Vec3> nearPairs_; ///< per near-field-list entry: force on i from j
  MirrorEntries contactMirror_, nearMirror_;

  ForceModel model_;
  SpeciesTable species_;
  std::vector<double> kp_, kpWall_, nfMeasure_;
  std::vector<std::uint32_t> everyIndex_; ///< 0 ... n - 1: the all-pairs near field's "list"
  /// The Coulomb tree's sources: the m charged particles (tree index t < m is particle
  /// coulombParticle_[t]), then their images (t >= m: particle coulombParticle_[t - m]'s).
  MultipoleTree coulombTree_;
  EwaldSlab ewald_; ///< the same sources, when [coulomb] sums the periodic slab
  std::vector<Vec3> coulombSources_;
  std::vector<double> coulombCharges_;
  std::vector<std::uint32_t> coulombParticle_;
  std::vector<std::int64_t> coulombSlot_; ///< per particle: its tree index, -1 if uncharged
  std::size_t prepared_ = 0;
};

} // namespace electrodem
