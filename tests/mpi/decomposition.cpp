// A System spread over the ranks (parallel/decomposition.hpp) gives the single process's bits:
// a deposition with bonds, friction, the cut-off near field, a substrate, an external field
// and particles crossing periodic faces, stepped by velocity Verlet on 1 to 4 ranks, ends in
// exactly the state (every position, velocity and spin bit, every image count, every bond
// and spring) that one process reaches with the store in id order. Nothing is tolerated:
// the owned particles' sums are the same sums in the same order (docs/parallel.md).
#include "electrodem/parallel/decomposition.hpp"
#include "electrodem/integrate/velocity_verlet.hpp"
#include "electrodem/io/scenario.hpp"
#include "electrodem/system/system.hpp"
#include "support/particles.hpp"

#include <gtest/gtest.h>

#include <cstring>
#include <string>

namespace electrodem {
namespace {

using test::commRank;
using test::commSize;

// Example 4's laws in a slab periodic along y and z: binder and functionalizing particles
// thrown at the substrate with a sideways velocity (they cross the periodic faces), charged
// (near field and Lorentz force), bonding on impact. Velocity Verlet at the explicit bench's
// step; sort_every = 0 keeps one process's store in id order.
constexpr const char* kDeposition = R"(
[scenario]
name = "mpi_deposition"
duration = 1.0
seed = 3
[[species]]
name = "binder"
density = 2000.0
[[species]]
name = "functionalizing"
density = 5000.0
[[species]]
name = "substrate"
[[particles.rsa]]
region = "box"
lo = [-1.85, -0.6, -0.6]
hi = [-1.0, 0.6, 0.6]
velocity = [-1.5, 0.8, 0.5]
members = [
  { species = "binder", count = 260, radius = 0.05 },
  { species = "functionalizing", count = 12, radius = 0.15 },
]
[charge]
rule = "per_unit_area"
qbar = 100.0
[[walls]]
point = [-2.0, 0.0, 0.0]
normal = [1.0, 0.0, 0.0]
species = "substrate"
[near_field]
enabled = true
basis = "mass"
cutoff = 0.3
taper = 0.1
[electric]
E = [-100.0, 0.0, 0.0]
[gravity]
g = [-9.81, 0.0, 0.0]
[domain]
lo = [-2.5, -0.6, -0.6]
hi = [3.0, 0.6, 0.6]
periodic = ["y", "z"]
[integrator]
scheme = "verlet"
dt = 1e-4
[neighbors]
sort_every = 0
)";

System makeSystem(const std::vector<std::string>& overrides = {}) {
  io::BuiltScenario b = io::build(io::parseScenario(kDeposition, "mpi_deposition.toml", overrides));
  return System(std::move(b.particles), b.species, b.model, b.neighbors);
}

bool sameBits(const Vec3& a, const Vec3& b) {
  return std::memcmp(&a, &b, sizeof(Vec3)) == 0;
}

// Every field of every particle bit for bit, ids and image counts included.
void expectSameParticles(const ParticleStore& a, const ParticleStore& b) {
  ASSERT_EQ(a.size(), b.size());
  std::size_t differ = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const bool same = a.id(i) == b.id(i) && sameBits(a.position(i), b.position(i)) &&
                      sameBits(a.velocity(i), b.velocity(i)) &&
                      sameBits(a.angularVelocity(i), b.angularVelocity(i)) &&
                      a.image(i) == b.image(i);
    if (!same && differ++ < 5)
      ADD_FAILURE() << "particle id " << a.id(i) << " differs: x " << a.position(i).x << " vs "
                    << b.position(i).x;
  }
  EXPECT_EQ(differ, 0u);
}

struct Serial {
  ParticleStore particles;
  std::vector<std::pair<std::pair<std::uint64_t, std::uint64_t>, ContactHistory>> pairs;
  std::size_t bonds = 0, crossed = 0;
};

Serial runSerial(std::size_t steps) {
  System sys = makeSystem();
  VelocityVerlet vv(1e-4);
  for (std::size_t k = 0; k < steps; ++k) vv.step(sys, 1.0);
  Serial out;
  const ParticleStore& s = sys.particles();
  sys.history().forEachPair([&](std::uint64_t key, const ContactHistory& e) {
    out.pairs.push_back({{s.id(key >> 32), s.id(key & 0xffffffffu)}, e});
  });
  out.bonds = sys.history().bondCount();
  for (std::size_t i = 0; i < s.size(); ++i)
    if (s.image(i) != ImageCount{0, 0, 0}) ++out.crossed;
  out.particles = s;
  return out;
}

TEST(Decomposition, VelocityVerletDepositionIsBitwiseTheSingleProcessOnAnyRankCount) {
  constexpr std::size_t kSteps = 1500;
  const Serial serial = runSerial(kSteps);
  // The run must exercise what it claims: bonds formed, periodic crossings.
  ASSERT_GT(serial.bonds, 0u);
  ASSERT_GT(serial.crossed, 0u);

  System sys = makeSystem();
  parallel::Decomposition dec(MPI_COMM_WORLD, sys);
  VelocityVerlet vv(1e-4);
  for (std::size_t k = 0; k < kSteps; ++k) vv.step(sys, 1.0);
  EXPECT_GT(dec.stats().redistributions, 2u); // migrations with history mid-run
  if (commSize() > 1) {
    EXPECT_GT(dec.stats().ghosts, 0u);
  }

  const ParticleStore all = dec.gather(0);
  const auto pairs = dec.gatherPairHistory(0);
  if (commRank() != 0) return;
  expectSameParticles(all, serial.particles);
  ASSERT_EQ(pairs.size(), serial.pairs.size());
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    EXPECT_EQ(pairs[k].first, serial.pairs[k].first);
    EXPECT_EQ(pairs[k].second.bonded, serial.pairs[k].second.bonded);
    EXPECT_TRUE(sameBits(pairs[k].second.spring, serial.pairs[k].second.spring));
  }
}

TEST(Decomposition, RefusesTheAllPairsNearField) {
  System sys = makeSystem({"near_field.cutoff=\"all_pairs\"", "domain.periodic=[]"});
  try {
    parallel::Decomposition dec(MPI_COMM_WORLD, sys);
    FAIL() << "an all-pairs near field was accepted";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("cutoff"), std::string::npos) << e.what();
  }
}

} // namespace
} // namespace electrodem
