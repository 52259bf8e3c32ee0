#pragma once
// Persistent per-contact state (bond flag, tangential spring) of particle pairs and of
// particle-wall pairs. It lives apart from the interaction lists, so it survives rebuilds.
//
// The pairs are stored in rows, as the contact list is: row a holds the partners b > a that
// have history, in increasing order, beside their entries (so the entries are in key order).
// A row is then a sorted subsequence of the upper half of the list's row a, and the force
// loop and the commit find each pair's history by walking the two rows together (a merge),
// with no hash lookup; the commit writes the new rows in one sequential pass (PairRows). The
// few wall contacts stay in a hash map keyed by particle, wall and feature.
#include "electrodem/core/vec3.hpp"

#include <cstddef>
#include <cstdint>
#include <span>
#include <unordered_map>
#include <utility>
#include <vector>

namespace electrodem {

struct ContactHistory {
  bool bonded = false;
  Vec3 spring; ///< Cundall-Strack tangential displacement
};

/// Pair rows in CSR form: offsets (one per row plus one), partners and entries per entry.
/// The commit fills one and swaps it in (PairHistory::swapPairs), so buffers are reused.
struct PairRows {
  std::vector<std::uint32_t> offsets{0};
  std::vector<std::uint32_t> partners;
  std::vector<ContactHistory> entries;
  std::size_t rows() const { return offsets.size() - 1; }
};

class PairHistory {
public:
  /// Key of the unordered pair {i, j}.
  static std::uint64_t pairKey(std::size_t i, std::size_t j) {
    const auto a = static_cast<std::uint64_t>(i < j ? i : j);
    const auto b = static_cast<std::uint64_t>(i < j ? j : i);
    return (a << 32) | b;
  }
  /// Key of particle i on wall `wall` (< kMaxWalls) at one of its features (WallContact:
  /// 0 for planes and boxes, < 2^24): i in the high 32 bits, feature << 8 | wall in the low
  /// ones, so the keys of feature 0 are those of the format before meshes (docs/checkpoint.md).
  static std::uint64_t wallKey(std::size_t i, std::size_t wall, std::uint32_t feature = 0) {
    return (static_cast<std::uint64_t>(i) << 32) | (static_cast<std::uint64_t>(feature) << 8) |
           static_cast<std::uint64_t>(wall);
  }
  static constexpr std::size_t kMaxWalls = 256;
  static std::size_t wallOfKey(std::uint64_t key) { return static_cast<std::size_t>(key & 0xffu); }
  static std::uint32_t featureOfKey(std::uint64_t key) {
    return static_cast<std::uint32_t>((key >> 8) & 0xffffffu);
  }

  /// The pair {i, j}'s entry, or null (bisection in the lower particle's row).
  const ContactHistory* findPair(std::size_t i, std::size_t j) const;
  const ContactHistory* findWall(std::size_t i, std::size_t wall, std::uint32_t feature = 0) const {
    if (walls_.empty()) return nullptr;
    const auto it = walls_.find(wallKey(i, wall, feature));
    return it == walls_.end() ? nullptr : &it->second;
  }
  /// The entry of a pair (wall: false) or wall key, or null.
  const ContactHistory* find(bool wall, std::uint64_t key) const {
    return wall ? findWallKey(key)
                : findPair(static_cast<std::size_t>(key >> 32),
                           static_cast<std::size_t>(key & 0xffffffffu));
  }
  /// The pair's entry, inserted (zero) when absent: O(entries) for a new one, for tests and
  /// single changes (the commit builds whole rows). The caller may bond it.
  ContactHistory& pair(std::size_t i, std::size_t j);
  ContactHistory& wall(std::size_t i, std::size_t w) {
    mayHoldBonds_ = true;
    return walls_[wallKey(i, w)];
  }
  void erasePair(std::size_t i, std::size_t j);
  void eraseWall(std::size_t i, std::size_t w) { walls_.erase(wallKey(i, w)); }

  bool empty() const { return pairs_.entries.empty() && walls_.empty(); }
  std::size_t pairCount() const { return pairs_.entries.size(); }
  std::size_t wallCount() const { return walls_.size(); }
  std::size_t bondCount() const;
  /// False only when no entry is bonded: the force evaluation then runs the contact kernel
  /// compiled without bonds (ContactLaws). Set by every access that may bond an entry (a
  /// bonded store(), the mutable pair(), wall(), walls()); cleared by clear() and
  /// recheckBonds().
  bool mayHoldBonds() const { return mayHoldBonds_; }
  /// Sets mayHoldBonds() from the entries (bondCount() > 0), e.g. after filling them.
  void recheckBonds() { mayHoldBonds_ = bondCount() > 0; }
  void clear() {
    changed();
    pairs_ = PairRows{};
    walls_.clear();
    mayHoldBonds_ = false;
  }

  /// The rows: row a's partners (all > a, increasing) and their entries; empty beyond the
  /// last row.
  std::size_t rowCount() const { return pairs_.rows(); }
  std::span<const std::uint32_t> partners(std::size_t a) const {
    if (a >= pairs_.rows()) return {};
    return {pairs_.partners.data() + pairs_.offsets[a],
            pairs_.partners.data() + pairs_.offsets[a + 1]};
  }
  std::span<const ContactHistory> entries(std::size_t a) const {
    if (a >= pairs_.rows()) return {};
    return {pairs_.entries.data() + pairs_.offsets[a],
            pairs_.entries.data() + pairs_.offsets[a + 1]};
  }
  /// f(key, entry) for every pair, in increasing key order.
  template <class F>
  void forEachPair(F&& f) const {
    for (std::size_t a = 0; a < pairs_.rows(); ++a)
      for (std::uint32_t e = pairs_.offsets[a]; e < pairs_.offsets[a + 1]; ++e)
        f((static_cast<std::uint64_t>(a) << 32) | pairs_.partners[e], pairs_.entries[e]);
  }
  /// Every pair as (key, entry), in increasing key order.
  std::vector<std::pair<std::uint64_t, ContactHistory>> pairEntries() const;
  /// Replaces the pairs with these, in strictly increasing key order with a < b in each key
  /// (a checkpoint's); InvalidArgument names the first entry that is not.
  void assignPairs(std::span<const std::pair<std::uint64_t, ContactHistory>> sorted);
  /// Sets these pairs' entries (strictly increasing keys, a < b), inserting the new ones, in
  /// one merge: O(entries + these).
  void storePairs(std::span<const std::pair<std::uint64_t, ContactHistory>> sorted);
  /// Exchanges the pair rows with `rows` (the commit's new rows; rows stay sorted: the
  /// caller's responsibility, checked in debug builds); anyBonded: whether one of the new
  /// entries is bonded (mayHoldBonds()). Changes version().
  void swapPairs(PairRows& rows, bool anyBonded);

  using Map = std::unordered_map<std::uint64_t, ContactHistory>;
  Map& walls() {
    mayHoldBonds_ = true;
    return walls_;
  }
  const Map& walls() const { return walls_; }
  /// Removes the wall entries for which pred(key, entry) holds.
  template <class Pred>
  std::size_t eraseWallsIf(Pred pred) {
    return std::erase_if(walls_, [&](const auto& kv) { return pred(kv.first, kv.second); });
  }
  /// Particles at `removed` (strictly increasing indices) were removed and the others
  /// compacted in order (ParticleStore::remove): drops the entries of removed particles and
  /// re-keys the others with the new indices (i becomes i minus the removed indices below
  /// it), so a bond or spring stays with its two particles. Changes version().
  void removeParticles(std::span<const std::size_t> removed);
  /// The particles were reordered (ParticleStore::permute: the particle at old index
  /// order[k] is now at k): re-keys every entry with the new indices, so a bond or spring
  /// stays with its two particles. A pair whose lower index becomes the higher one has its
  /// spring negated: the spring is the tangential displacement of the lower particle
  /// relative to the higher one (pairs are evaluated in canonical order). Changes version().
  void permuteParticles(std::span<const std::size_t> order);
  /// Sets the entry of key, inserted when new (a new pair costs O(entries): see storePairs).
  void store(bool wall, std::uint64_t key, const ContactHistory& entry) {
    mayHoldBonds_ = mayHoldBonds_ || entry.bonded;
    if (wall) {
      walls_[key] = entry;
      return;
    }
    const std::pair<std::uint64_t, ContactHistory> one{key, entry};
    storePairs(std::span(&one, 1));
  }
  /// Counts the changes of the pair entries (every non-const access that may change one):
  /// results computed from the history at one version are for it while it is unchanged.
  std::uint64_t version() const { return version_; }

private:
  const ContactHistory* findWallKey(std::uint64_t key) const {
    if (walls_.empty()) return nullptr;
    const auto it = walls_.find(key);
    return it == walls_.end() ? nullptr : &it->second;
  }
  void changed() { ++version_; }

  PairRows pairs_;
  Map walls_;
  bool mayHoldBonds_ = false;
  std::uint64_t version_ = 0;
};

} // namespace electrodem
