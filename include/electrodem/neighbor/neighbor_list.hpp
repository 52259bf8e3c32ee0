#pragma once
// Interaction lists (paper Remark 3, docs/model.md §9): full per-particle neighbour lists in CSR
// form, built by sparse multi-size cell binning (O(N) memory and work wherever the particles
// are) or by the O(N^2) brute-force oracle, with a Verlet skin. Each
// particle's partners are sorted by index, so both methods give the same list, entry for
// entry, for any thread count. With periodic axes a partner across a face carries its image.
// The list owns its rebuild rule: it rebuilds when any particle has moved more than half the
// skin since the last build, so no pair within range is ever missed.
#include "electrodem/core/vec3.hpp"
#include "electrodem/geometry/periodic_box.hpp"

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <utility>
#include <vector>

namespace electrodem {

class ParticleStore;

/// Which pairs a list must contain: those with d < radiusFactor (R_i + R_j) + fixed.
/// Contacts: (1, 0). Near field with centre-distance cut-off r_c: (0, r_c).
struct CutoffRule {
  double radiusFactor = 1.0;
  double fixed = 0.0;
  double range(double ri, double rj) const { return radiusFactor * (ri + rj) + fixed; }
};

enum class NeighborMethod { CellList, BruteForce };

struct NeighborSettings {
  NeighborMethod method = NeighborMethod::CellList;
  /// Verlet skin [m]; <= 0 chooses 0.5 * the smallest radius at the first build.
  double skin = 0.0;
  /// Periodic axes and box: pairs are found across the periodic faces (minimum image; the
  /// largest pair range plus the skin must be at most half of each period).
  PeriodicBox periodic{};
  /// Size classes of the cell binning (LAMMPS's `neighbor multi`): radii are binned by powers
  /// of two and each class gets cells sized for its own pair range, so small-small pairs do
  /// not scan cells sized for the largest spheres. 1 = one class (a single grid).
  int maxSizeClasses = 4;
  /// Steps between reorderings of the particle store by cell (RunLoop, cellOrder; 0:
  /// never): neighbours then sit near each other in memory. The scenarios' default, every
  /// 1000 steps as LAMMPS's `atom_modify sort`, measured in BENCHMARKS.md; the run loop
  /// reads it through RunSchedule::sortEvery.
  std::size_t sortEvery = 1000;
};

struct NeighborListState {
  double skin = 0.0;
  std::vector<Vec3> reference; ///< positions at the last build (empty: never built)
};

struct NeighborStats {
  std::size_t builds = 0;
  std::size_t pairs = 0;       ///< directed entries in the current list (each pair twice)
  std::size_t ghosts = 0;      ///< periodic ghost images binned at the last build
  std::size_t sizeClasses = 0; ///< size classes of the last cell build
  /// Particles appended to the list without a rebuild (update() after a feed's insertion).
  std::size_t inserted = 0;
  /// Process-wide unique id of the current build (0: never built): data derived from a list
  /// (a colouring) can tell whether it is still for this build, even across list objects.
  std::uint64_t stamp = 0;
};

class NeighborList {
public:
  NeighborList() = default;
  NeighborList(CutoffRule rule, NeighborSettings settings);

  /// Rebuilds if the list is stale (never built, particle count changed, or some particle
  /// moved more than skin/2 since the last build). Returns true when it rebuilt.
  /// Particles appended to the store since the last update (a feed) are inserted
  /// without a rebuild when the list is built and not periodic (insertAppended): the
  /// displacement rule then decides as before.
  bool update(const ParticleStore& s);
  /// Rebuilds unconditionally.
  void build(const ParticleStore& s);
  /// What determines the list: the positions and skin of the last build (checkpoints).
  NeighborListState state() const { return {.skin = skin_, .reference = reference_}; }
  /// Rebuilds as the build that state() describes did: the list, neighbour order included,
  /// is then the same. s gives the radii; its positions are not used. A state with no
  /// positions (never built) leaves the list as it is. Throws InvalidArgument when the
  /// sizes differ or the skin is not finite and > 0.
  void restore(const ParticleStore& s, const NeighborListState& st);
  /// True when particle i, now at r, has moved more than skin/2 since the last build (or the
  /// list was never built for it): the list may then miss a pair of i.
  bool movedTooFar(std::size_t i, const Vec3& r) const {
    return i >= reference_.size() || norm2(r - reference_[i]) > 0.25 * skin_ * skin_;
  }

  std::span<const std::uint32_t> neighbors(std::size_t i) const {
    return {indices_.data() + offsets_[i], indices_.data() + offsets_[i + 1]};
  }
  /// Whether entries carry periodic images (the settings have a periodic axis).
  bool periodic() const { return settings_.periodic.any(); }
  const PeriodicBox& box() const { return settings_.periodic; }
  /// The images of particle i's entries, in list order (empty when not periodic): entry k's
  /// partner j sits at r_j + box().shift(images(i)[k]).
  std::span<const PeriodicImage> images(std::size_t i) const {
    if (images_.empty()) return {};
    return {images_.data() + offsets_[i], images_.data() + offsets_[i + 1]};
  }
  /// The shift to add to the partner's position for entry `entry` (zero when not periodic).
  Vec3 partnerShift(std::size_t entry) const {
    return images_.empty() ? Vec3{} : settings_.periodic.shift(images_[entry]);
  }
  /// Index of particle i's first entry in the list's flat entry array (entries of i are
  /// entryBegin(i) ... entryBegin(i + 1) - 1), for data kept per entry (HistorySlots).
  std::size_t entryBegin(std::size_t i) const { return offsets_[i]; }
  std::size_t entryCount() const { return indices_.size(); }
  /// For every entry, the flat index of its mirror (i's entry in its partner's row), as the
  /// cell build finds it at no cost (MirrorEntries takes it from here); empty for a
  /// brute-force build and after insertAppended.
  std::span<const std::uint32_t> mirrors() const { return mirrors_; }
  double skin() const { return skin_; }
  const CutoffRule& rule() const { return rule_; }
  const NeighborStats& stats() const { return stats_; }

private:
  /// Appends the particles reference_.size() ... s.size() - 1 to the list: each pair (a, j)
  /// with j new is listed when |ref_a - ref_j| < range + skin, the references of the new
  /// ones being their current positions. That is the criterion of a build at the references,
  /// so the list equals what restore() of state() builds, entry for entry (rows stay sorted:
  /// the new partners have the largest indices). O(K N) for K new particles, no binning.
  void insertAppended(const ParticleStore& s);
  void buildBrute(const ParticleStore& s);
  void buildCells(const ParticleStore& s);

  /// Throws InvalidArgument unless 2 reach fits in every period (one image within range).
  void requireHalfPeriod(double reach) const;
  /// Fills points_ with the particles wrapped into the periodic box and their ghost images.
  void makePoints(const ParticleStore& s, double reach);
  /// The full list, each row sorted by partner, from the half rows of the scan (indices_,
  /// images_): two transposes, no sort.
  void assemble(std::size_t n);

  CutoffRule rule_;
  NeighborSettings settings_;
  double skin_ = 0.0;
  std::vector<std::uint32_t> offsets_{0}, indices_;
  std::vector<PeriodicImage> images_;  ///< per entry, when periodic
  std::vector<std::uint32_t> mirrors_; ///< per entry, from the cell build (mirrors())
  std::vector<Vec3> reference_;        ///< positions at the last build
  NeighborStats stats_;

  // Scratch of the cell build, kept to avoid reallocation.
  /// A binned point: a particle (wrapped into the periodic box) or one of its ghost images.
  /// Its position is r_owner + image * period.
  struct Point {
    Vec3 r;
    double radius;
    std::uint32_t owner;
    PeriodicImage image;
    std::uint8_t sizeClass;
    bool ghost; ///< a periodic image of its owner, not the owner itself
  };
  struct SizeClass {
    double rmax = 0.0, edge = 0.0, inv = 0.0;
    std::vector<std::uint64_t> keys;  ///< occupied cells, sorted
    std::vector<std::uint32_t> start; ///< `points` range of cell c: start[c] ... start[c+1]
    /// The class's points by cell, then by point id: copies, so a stencil scan reads them in
    /// sequence instead of gathering them from the particle-order array.
    std::vector<Point> points;
    /// Bounds of the occupied cells' coordinates (x, y, z): a stencil is clipped to them.
    std::array<std::uint64_t, 3> lo{}, hi{};
    /// Open-addressing hash of the occupied cells: (key, cell index), empty key = ~0. A short
    /// stencil row looks its cells up here, a long one bisects `keys`.
    std::vector<std::pair<std::uint64_t, std::uint32_t>> table;
    unsigned shift = 64;
    /// Dense alternative to the table when the occupied cells' bounding box lo ... hi is small
    /// (empty otherwise): the cell index at (x, y, z), x fastest, ~0 where unoccupied.
    std::vector<std::uint32_t> dense;
    std::uint64_t nx = 0, ny = 0;
    std::size_t denseIndex(std::uint64_t x, std::uint64_t y, std::uint64_t z) const {
      return static_cast<std::size_t>(((z - lo[2]) * ny + (y - lo[1])) * nx + (x - lo[0]));
    }
    std::uint32_t find(std::uint64_t key) const {
      const std::size_t mask = table.size() - 1;
      for (std::size_t h = static_cast<std::size_t>((key * 0x9E3779B97F4A7C15ull) >> shift);;
           h = (h + 1) & mask) {
        if (table[h].first == key) return table[h].second;
        if (table[h].first == ~0ull) return ~0u;
      }
    }
  };
  /// The dense index is used while the bounding box has at most this many cells per occupied
  /// cell (4 bytes each: 32 bytes per occupied cell at most).
  static constexpr double kDenseCellsPerOccupied = 8.0;
  std::vector<Point> points_;
  std::vector<SizeClass> classes_;
  std::vector<std::pair<std::uint64_t, std::uint32_t>> keyed_, sortScratch_; ///< (cell key, point)
  /// Per-thread scan output: the half rows (partners above the particle only), as packed
  /// entries (partner, image), and (particle, begin, count) per row.
  struct ThreadScan {
    std::vector<std::uint64_t> entries;
    std::vector<std::array<std::uint32_t, 3>> owners;
    std::vector<std::array<std::uint32_t, 2>> ranges; ///< candidate point ranges of a cell
  };
  std::vector<ThreadScan> scans_;
  // The steps of buildCells (docs/model.md §9, the interaction lists' rows; BENCHMARKS.md).
  /// Fills points_ (makePoints) and the size classes: classes_ with their cell edges,
  /// classOfParticle_ and each point's class. Returns the grid origin (the lowest corner).
  Vec3 makeSizeClasses(const ParticleStore& s);
  /// The cell binning of class c: its points sorted by cell key, its occupied cells, bounds.
  void binClass(std::size_t c, const Vec3& origin);
  /// The lookup of a class's occupied cells: a dense index of their bounding box, or a hash.
  static void indexCells(SizeClass& k);
  /// The half rows of every particle, cell by cell in parallel, into scans_ and where_.
  void scanCells(std::size_t n, const Vec3& origin);
  /// The half rows of the particles in cell `cell` of class ka (one work item).
  void scanCell(const SizeClass& ka, std::uint32_t cell, const Vec3& origin, ThreadScan& out,
                std::uint32_t thread);
  /// Appends the point ranges of class kb's occupied cells in the stencil s0 ... s1.
  static void stencilRanges(const SizeClass& kb, const std::array<std::uint64_t, 3>& s0,
                            const std::array<std::uint64_t, 3>& s1,
                            std::vector<std::array<std::uint32_t, 2>>& ranges);
  /// The pair tests of the cell's particles mBegin ... mEnd - 1 against out.ranges.
  void halfRows(const SizeClass& ka, std::uint32_t mBegin, std::uint32_t mEnd, ThreadScan& out,
                std::uint32_t thread);

  std::vector<std::array<std::uint32_t, 2>> where_; ///< per particle: thread, index in owners
  std::vector<std::uint32_t> cursor_;               ///< per particle: next entry to fill
  std::vector<std::uint8_t> classOfParticle_;       ///< per particle: its size class
};

} // namespace electrodem
