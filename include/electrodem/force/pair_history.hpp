#pragma once
// Persistent per-contact state (bond flag, tangential spring) keyed by particle pair or by
// particle-wall pair. It lives apart from the interaction lists, so it survives rebuilds.
#include "electrodem/core/vec3.hpp"

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <unordered_map>
#include <vector>

namespace electrodem {

struct ContactHistory {
  bool bonded = false;
  Vec3 spring; ///< Cundall-Strack tangential displacement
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

  const ContactHistory* findPair(std::size_t i, std::size_t j) const {
    return find(pairs_, pairKey(i, j));
  }
  const ContactHistory* findWall(std::size_t i, std::size_t wall, std::uint32_t feature = 0) const {
    return find(walls_, wallKey(i, wall, feature));
  }
  ContactHistory& pair(std::size_t i, std::size_t j) {
    unlogged();
    mayHoldBonds_ = true; // the caller may bond it
    return pairs_[pairKey(i, j)];
  }
  ContactHistory& wall(std::size_t i, std::size_t w) {
    mayHoldBonds_ = true;
    return walls_[wallKey(i, w)];
  }
  void erasePair(std::size_t i, std::size_t j) {
    unlogged();
    pairs_.erase(pairKey(i, j));
  }
  void eraseWall(std::size_t i, std::size_t w) { walls_.erase(wallKey(i, w)); }
  /// Erases the pair entries of these keys (logged changes, as eraseIf's).
  void erasePairs(std::span<const std::uint64_t> keys) {
    for (const std::uint64_t key : keys)
      if (pairs_.erase(key) > 0) logged(key);
  }

  bool empty() const { return pairs_.empty() && walls_.empty(); }
  std::size_t pairCount() const { return pairs_.size(); }
  std::size_t wallCount() const { return walls_.size(); }
  std::size_t bondCount() const;
  /// False only when no entry is bonded: the force evaluation then runs the contact kernel
  /// compiled without bonds (ContactLaws). Set by every access that may bond an entry (a
  /// bonded store(), the mutable pair(), wall(), pairs(), walls()); cleared by clear() and
  /// recheckBonds().
  bool mayHoldBonds() const { return mayHoldBonds_; }
  /// Sets mayHoldBonds() from the entries (bondCount() > 0), e.g. after filling the maps.
  void recheckBonds() { mayHoldBonds_ = bondCount() > 0; }
  void clear() {
    unlogged();
    pairs_.clear();
    walls_.clear();
    mayHoldBonds_ = false;
  }

  using Map = std::unordered_map<std::uint64_t, ContactHistory>;
  Map& pairs() {
    unlogged();
    mayHoldBonds_ = true;
    return pairs_;
  }
  Map& walls() {
    mayHoldBonds_ = true;
    return walls_;
  }
  const Map& pairs() const { return pairs_; }
  const Map& walls() const { return walls_; }
  /// Removes the pair (wall: false) or wall (true) entries for which pred(key, entry) holds;
  /// each removed pair is a logged change of version().
  template <class Pred>
  std::size_t eraseIf(bool wall, Pred pred) {
    if (wall)
      return std::erase_if(walls_, [&](const auto& kv) { return pred(kv.first, kv.second); });
    erased_.clear();
    const std::size_t removed = std::erase_if(pairs_, [&](const auto& kv) {
      if (!pred(kv.first, kv.second)) return false;
      erased_.push_back(kv.first);
      return true;
    });
    for (const std::uint64_t key : erased_) logged(key);
    return removed;
  }
  /// Particles at `removed` (strictly increasing indices) were removed and the others
  /// compacted in order (ParticleStore::remove): drops the entries of removed particles and
  /// re-keys the others with the new indices (i becomes i minus the removed indices below
  /// it), so a bond or spring stays with its two particles. Changes version().
  void removeParticles(std::span<const std::size_t> removed);
  /// Sets the entry of key, in place when it exists (version() unchanged: pointers taken
  /// before stay valid and see the new value), else inserted.
  void store(bool wall, std::uint64_t key, const ContactHistory& entry) {
    mayHoldBonds_ = mayHoldBonds_ || entry.bonded;
    Map& m = wall ? walls_ : pairs_;
    if (auto it = m.find(key); it != m.end()) {
      it->second = entry;
    } else {
      m.emplace(key, entry);
      if (!wall) logged(key);
    }
  }
  /// Counts the accesses that may insert or erase pair entries (the non-const ones other
  /// than an in-place store(); wall entries are not cached and do not count): a cache of
  /// pair-entry pointers (HistorySlots) taken at one version is valid while it is unchanged.
  /// Pointers into the maps themselves survive inserts and rehashing, not erasure.
  std::uint64_t version() const { return version_; }
  /// The keys of the pairs inserted or erased since version v, one per version step, when
  /// the log still reaches back to v (store() and eraseIf() log; the other changes and a
  /// long log start it afresh): a cache at v then needs to look up only these pairs.
  std::optional<std::span<const std::uint64_t>> pairChangesSince(std::uint64_t v) const {
    if (v < logBase_ || v > version_) return std::nullopt;
    return std::span<const std::uint64_t>(log_).subspan(static_cast<std::size_t>(v - logBase_));
  }

private:
  static const ContactHistory* find(const Map& m, std::uint64_t k) {
    if (m.empty()) return nullptr;
    auto it = m.find(k);
    return it == m.end() ? nullptr : &it->second;
  }
  /// A change that is not logged: the log starts afresh at the new version.
  void unlogged() {
    ++version_;
    log_.clear();
    logBase_ = version_;
  }
  /// A logged insertion or erasure of the pair `key` (log_[v - logBase_] is the change from
  /// version v to v + 1). Past a size where a full refresh is as cheap, it starts afresh.
  void logged(std::uint64_t key) {
    if (log_.size() >= 4096 + pairs_.size()) {
      unlogged();
      return;
    }
    log_.push_back(key);
    ++version_;
  }

  Map pairs_, walls_;
  bool mayHoldBonds_ = false;
  std::uint64_t version_ = 0;
  std::uint64_t logBase_ = 0;
  std::vector<std::uint64_t> log_, erased_;
};

} // namespace electrodem
