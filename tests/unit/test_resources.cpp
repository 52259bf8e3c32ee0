// The memory and packing-work estimates of a scenario (electrodem/io/resources.hpp): the
// parts and their keys, Feder's RSA kinetics, and the refusals before anything is allocated.
#include "electrodem/io/resources.hpp"
#include "electrodem/io/scenario.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <string>

using namespace electrodem;
using namespace electrodem::io;

namespace {

Scenario boxOf(std::size_t count, double radius, double side, const std::string& extra = "") {
  const std::string text = "[scenario]\nname = \"r\"\nduration = 0.5\n[[species]]\nname = \"a\"\n"
                           "[[particles.rsa]]\nregion = \"box\"\nlo = [0.0, 0.0, 0.0]\nhi = [" +
                           std::to_string(side) + ", " + std::to_string(side) + ", " +
                           std::to_string(side) +
                           "]\nmembers = [ { species = \"a\", count = " + std::to_string(count) +
                           ", radius = " + std::to_string(radius) + " } ]\n" + extra;
  return parseScenario(text, "in.toml");
}

double ball(double r) {
  return (4.0 / 3.0) * std::numbers::pi * r * r * r;
}

} // namespace

TEST(Resources, ParticlesCostTheirBytesEachAndNameTheirCount) {
  const MemoryEstimate e = estimateMemory(boxOf(100000000, 0.05, 1000.0), 0);
  ASSERT_FALSE(e.parts.empty());
  EXPECT_EQ(e.particles, 1e8);
  EXPECT_EQ(e.parts.front().key, "particles.rsa[0].members[0].count");
  EXPECT_DOUBLE_EQ(e.parts.front().bytes, 1e8 * kBytesPerParticle);
  EXPECT_GE(e.bytes, e.parts.front().bytes);
}

TEST(Resources, NearFieldListIsCountedAtTheInitialDensity) {
  // 20000 particles in a 10 m box with a cut-off of 100 m: every other particle is a
  // neighbour (4e8 entries), and the key names the cut-off.
  const MemoryEstimate all =
      estimateMemory(boxOf(20000, 0.05, 10.0, "[near_field]\nenabled = true\ncutoff = 100.0\n"), 0);
  ASSERT_FALSE(all.parts.empty());
  EXPECT_DOUBLE_EQ(all.parts.front().bytes,
                   20000.0 * (kBytesPerParticle + 19999.0 * kBytesPerNearFieldEntry));
  EXPECT_EQ(all.parts.front().key, "particles.rsa[0].members[0].count or near_field.cutoff");
  // A short cut-off: the neighbours within cut-off + skin (half the radius) at the density.
  const MemoryEstimate some =
      estimateMemory(boxOf(20000, 0.05, 10.0, "[near_field]\nenabled = true\ncutoff = 0.5\n"), 0);
  const double each = 20000.0 / 1000.0 * ball(0.5 + 0.025);
  EXPECT_DOUBLE_EQ(some.parts.front().bytes,
                   20000.0 * (kBytesPerParticle + each * kBytesPerNearFieldEntry));
  EXPECT_EQ(some.parts.front().key, "particles.rsa[0].members[0].count");
  // All pairs keep no list.
  const MemoryEstimate none = estimateMemory(
      boxOf(20000, 0.05, 10.0, "[near_field]\nenabled = true\ncutoff = \"all_pairs\"\n"), 0);
  EXPECT_DOUBLE_EQ(none.parts.front().bytes, 20000.0 * kBytesPerParticle);
}

TEST(Resources, AFeedCountsEveryParticleItRequests) {
  const std::string feed =
      "[[feed]]\nradius = 0.2\nspeed = 1.0\nstop = 0.3\nposition = [0.0, 0.0, 5.0]\n"
      "members = [ { species = \"a\", radius = 0.01, count_rate = 1e12 } ]\n";
  const MemoryEstimate e = estimateMemory(boxOf(10, 0.05, 10.0, feed), 0);
  EXPECT_EQ(e.parts.front().key, "feed[0].members[0].count_rate");
  EXPECT_DOUBLE_EQ(e.particles, 10.0 + 1e12 * 0.3); // open from 0 to stop = 0.3 < duration
  EXPECT_THROW(checkMemory(boxOf(10, 0.05, 10.0, feed), 0), ScenarioError);
}

TEST(Resources, RsaAttemptsFollowFedersKinetics) {
  // Sparse: about one attempt per sphere.
  EXPECT_NEAR(expectedRsaAttempts(boxOf(1000, 0.01, 10.0), 0), 1000.0, 1.0);
  // 30000 spheres of radius 0.04 in a 3 m box: phi = 0.323 of the centres' 2.92 m box, about
  // 1.9e6 attempts (the packing tries 1.1e6 to 1.4e6 at that fraction).
  const double phi = 30000.0 * ball(0.04) / std::pow(2.92, 3.0);
  const double x = phi / kRsaJammingFraction;
  EXPECT_DOUBLE_EQ(expectedRsaAttempts(boxOf(30000, 0.04, 3.0), 0),
                   30000.0 * kRsaJammingFraction / (3.0 * phi) * (std::pow(1.0 - x, -3.0) - 1.0));
  // Beyond jamming: cannot finish.
  EXPECT_EQ(expectedRsaAttempts(boxOf(50000, 0.04, 3.0), 0),
            std::numeric_limits<double>::infinity());
}

TEST(Resources, RsaWorkRefusesJammingAndEndlessPackings) {
  EXPECT_NO_THROW(checkRsaWork(boxOf(30000, 0.04, 3.0), 0));
  try {
    checkRsaWork(boxOf(50000, 0.04, 3.0), 0);
    FAIL() << "expected ScenarioError";
  } catch (const ScenarioError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("particles.rsa[0]"), std::string::npos) << msg;
    EXPECT_NE(msg.find("jams at 0.3841"), std::string::npos) << msg;
  }
  // 1e8 spheres at phi = 0.37 of a big box: too many attempts.
  const double side = std::cbrt(1e8 * ball(0.01) / 0.37) + 0.02;
  try {
    checkRsaWork(boxOf(100000000, 0.01, side), 0);
    FAIL() << "expected ScenarioError";
  } catch (const ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("random attempts"), std::string::npos) << e.what();
  }
}

TEST(Resources, HeadroomAndBytesAreReadable) {
  const MemoryHeadroom h = memoryHeadroom();
  EXPECT_GT(h.bytes, 0.0);
  EXPECT_FALSE(h.limit.empty());
  EXPECT_EQ(formatBytes(1.3e11), "130 GB");
  EXPECT_EQ(formatBytes(2.5e6), "2.5 MB");
  EXPECT_EQ(formatBytes(1300.0), "1.3 kB");
}
