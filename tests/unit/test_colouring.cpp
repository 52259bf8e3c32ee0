// The greedy colouring of the coloured Gauss-Seidel sweep (docs/model.md §9): on a random dense
// packing no two list neighbours share a colour (in the contact list, the near-field list or
// their union), the classes cover every particle once in ascending order, the result is the
// same on every call, and it reports itself stale once a list is rebuilt.
#include "electrodem/neighbor/colouring.hpp"
#include "electrodem/neighbor/neighbor_list.hpp"
#include "electrodem/state/particles.hpp"
#include "electrodem/state/species.hpp"
#include "support/random.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <vector>

using namespace electrodem;

namespace {

/// 600 overlapping spheres at random in a cube (solid fraction ~1 counted with overlaps):
/// dozens of contacts and near-field neighbours each.
ParticleStore densePacking() {
  SpeciesTable sp;
  sp.add(Species{});
  test_support::Rng rng{11};
  ParticleStore ps;
  for (int k = 0; k < 600; ++k) {
    ParticleSpec p;
    p.radius = k % 10 == 0 ? 0.1 : 0.05;
    p.position = rng.inBox(0.4);
    ps.add(p, sp);
  }
  return ps;
}

void expectProper(const Colouring& col, std::size_t n, std::span<const NeighborList* const> lists) {
  ASSERT_GT(col.colourCount(), 1u);
  std::vector<int> seen(n, 0);
  for (std::size_t c = 0; c < col.colourCount(); ++c) {
    const auto m = col.members(c);
    ASSERT_FALSE(m.empty()) << "colour " << c;
    EXPECT_TRUE(std::is_sorted(m.begin(), m.end())) << "colour " << c;
    for (const std::uint32_t i : m) {
      ++seen[i];
      EXPECT_EQ(col.colourOf(i), c);
    }
  }
  for (std::size_t i = 0; i < n; ++i) ASSERT_EQ(seen[i], 1) << "particle " << i;
  for (const NeighborList* list : lists)
    for (std::size_t i = 0; i < n; ++i)
      for (const std::uint32_t j : list->neighbors(i))
        ASSERT_NE(col.colourOf(i), col.colourOf(j)) << "neighbours " << i << ", " << j;
}

} // namespace

TEST(Colouring, ProperOnTheUnionOfTheListsAndDeterministic) {
  const ParticleStore ps = densePacking();
  NeighborList contacts(CutoffRule{.radiusFactor = 1.0, .fixed = 0.0}, {}),
      nearField(CutoffRule{.radiusFactor = 0.0, .fixed = 0.2}, {});
  contacts.build(ps);
  nearField.build(ps);
  ASSERT_GT(contacts.stats().pairs, 8 * ps.size()); // dense: the test is not trivial
  const std::array<const NeighborList*, 2> both{&contacts, &nearField};
  Colouring a;
  a.build(ps.size(), both);
  expectProper(a, ps.size(), both);
  // Greedy bound: at most (largest degree in the union) + 1 colours.
  std::size_t degree = 0;
  for (std::size_t i = 0; i < ps.size(); ++i)
    degree = std::max(degree, contacts.neighbors(i).size() + nearField.neighbors(i).size());
  EXPECT_LE(a.colourCount(), degree + 1);

  // The same colouring from another object, and from the same object rebuilt.
  Colouring b;
  b.build(ps.size(), both);
  a.build(ps.size(), both);
  ASSERT_EQ(a.colourCount(), b.colourCount());
  for (std::size_t i = 0; i < ps.size(); ++i) ASSERT_EQ(a.colourOf(i), b.colourOf(i));

  // A null list (all-pairs near field) is skipped: the contact graph alone needs fewer colours.
  const std::array<const NeighborList*, 2> contactOnly{&contacts, nullptr};
  Colouring c;
  c.build(ps.size(), contactOnly);
  expectProper(c, ps.size(), std::span<const NeighborList* const>(contactOnly).first(1));
  EXPECT_LT(c.colourCount(), a.colourCount());
}

TEST(Colouring, StaleAfterAListRebuild) {
  const ParticleStore ps = densePacking();
  NeighborList contacts(CutoffRule{.radiusFactor = 1.0, .fixed = 0.0}, {});
  contacts.build(ps);
  const std::array<const NeighborList*, 1> lists{&contacts};
  Colouring col;
  EXPECT_FALSE(col.current(ps.size(), lists));
  col.build(ps.size(), lists);
  EXPECT_TRUE(col.current(ps.size(), lists));
  EXPECT_FALSE(col.current(ps.size() - 1, lists));
  contacts.build(ps); // same pairs, but a new build: the colouring cannot know, so recolours
  EXPECT_FALSE(col.current(ps.size(), lists));
  // Another list object is another build, whatever its build count.
  NeighborList other(CutoffRule{.radiusFactor = 1.0, .fixed = 0.0}, {});
  other.build(ps);
  col.build(ps.size(), lists);
  const std::array<const NeighborList*, 1> others{&other};
  EXPECT_FALSE(col.current(ps.size(), others));
}
