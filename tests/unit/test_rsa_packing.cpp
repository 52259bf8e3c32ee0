// RSA packing (docs/model.md §10): non-overlapping, inside the region, deterministic per seed.
#include "electrodem/core/error.hpp"
#include "electrodem/packing/rsa_packing.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

using namespace electrodem;

namespace {

std::vector<double> paperRadii() {
  std::vector<double> r(1900, 0.05);
  r.insert(r.end(), 100, 0.2);
  return r;
}

const PackingRegion kCylinder = PackingRegion::cylinderX({3.5, 0.0, 0.0}, 1.0, 8.0);
const PackingRegion kBox = PackingRegion::box({3.5, 0.0, 0.0}, {8.0, 2.0, 2.0});

void expectValidPacking(const std::vector<double>& radii, const RsaResult& res,
                        const PackingRegion& region) {
  ASSERT_EQ(res.centres.size(), radii.size());
  const double tol = 1e-12;
  for (std::size_t i = 0; i < radii.size(); ++i) {
    const Vec3 d = res.centres[i] - region.centre;
    const double r = radii[i];
    if (region.kind == PackingRegion::Kind::CylinderX) {
      EXPECT_LE(std::abs(d.x) + r, 0.5 * region.length + tol) << "sphere " << i;
      EXPECT_LE(std::hypot(d.y, d.z) + r, region.radius + tol) << "sphere " << i;
    } else {
      EXPECT_LE(std::abs(d.x) + r, 0.5 * region.size.x + tol) << "sphere " << i;
      EXPECT_LE(std::abs(d.y) + r, 0.5 * region.size.y + tol) << "sphere " << i;
      EXPECT_LE(std::abs(d.z) + r, 0.5 * region.size.z + tol) << "sphere " << i;
    }
  }
  // O(N^2) oracle for overlaps, independent of the grid.
  std::size_t overlaps = 0;
  for (std::size_t i = 0; i < radii.size(); ++i)
    for (std::size_t j = i + 1; j < radii.size(); ++j)
      if (norm(res.centres[i] - res.centres[j]) < radii[i] + radii[j] - 1e-12) ++overlaps;
  EXPECT_EQ(overlaps, 0u);
}

} // namespace

TEST(RsaPacking, PaperMixturePacksInCylinderWithoutOverlap) {
  const auto radii = paperRadii();
  const RsaResult res = rsaPack(radii, kCylinder, {42, 100000});
  expectValidPacking(radii, res, kCylinder);
  // 1900 (4/3) pi 0.05^3 + 100 (4/3) pi 0.2^3 over pi 1^2 8.
  EXPECT_NEAR(res.volumeFraction, 4.345 / 25.133, 1e-3);
  EXPECT_GE(res.attempts, radii.size());
}

TEST(RsaPacking, PaperMixturePacksInBox) {
  const auto radii = paperRadii();
  const RsaResult res = rsaPack(radii, kBox, {7, 100000});
  expectValidPacking(radii, res, kBox);
}

TEST(RsaPacking, DeterministicForSeedAndSeedMatters) {
  const auto radii = paperRadii();
  const RsaResult a = rsaPack(radii, kCylinder, {123, 100000});
  const RsaResult b = rsaPack(radii, kCylinder, {123, 100000});
  const RsaResult c = rsaPack(radii, kCylinder, {124, 100000});
  ASSERT_EQ(a.centres.size(), b.centres.size());
  for (std::size_t i = 0; i < a.centres.size(); ++i) EXPECT_EQ(a.centres[i], b.centres[i]);
  EXPECT_EQ(a.attempts, b.attempts);
  EXPECT_NE(a.centres[0], c.centres[0]);
}

TEST(RsaPacking, CentresFollowInputOrderAndPolydisperseFits) {
  // Mixed order in the input: the result still lists centres by input index.
  const std::vector<double> radii{0.05, 0.2, 0.05, 0.2, 0.1};
  const RsaResult res = rsaPack(radii, kCylinder, {1, 1000});
  expectValidPacking(radii, res, kCylinder);
}

TEST(RsaPacking, DenseMonodisperseInSmallBox) {
  // 60 spheres of radius 0.1 in a 1 x 1 x 1 box: volume fraction 0.25, well below RSA jamming.
  const std::vector<double> radii(60, 0.1);
  const PackingRegion box = PackingRegion::box({0.0, 0.0, 0.0}, {1.0, 1.0, 1.0});
  const RsaResult res = rsaPack(radii, box, {5, 1000000});
  expectValidPacking(radii, res, box);
  EXPECT_NEAR(res.volumeFraction, 60 * (4.0 / 3.0) * 3.14159265358979 * 1e-3, 1e-9);
}

TEST(RsaPacking, EmptyListGivesEmptyResult) {
  const RsaResult res = rsaPack({}, kCylinder);
  EXPECT_TRUE(res.centres.empty());
  EXPECT_EQ(res.volumeFraction, 0.0);
}

TEST(RsaPacking, ImpossibleRequestThrowsWithContext) {
  // 9 unit-diameter spheres cannot fit a 2 x 2 x 1 box (at most 4 do).
  const std::vector<double> radii(9, 0.5);
  const PackingRegion box = PackingRegion::box({0.0, 0.0, 0.0}, {2.0, 2.0, 1.0});
  try {
    rsaPack(radii, box, {3, 2000});
    FAIL() << "expected InvalidArgument";
  } catch (const InvalidArgument& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("after 2000 attempts"), std::string::npos) << msg;
    EXPECT_NE(msg.find("volume fraction reached"), std::string::npos) << msg;
    EXPECT_NE(msg.find("no free position for sphere"), std::string::npos) << msg;
  }
}

TEST(RsaPacking, RejectsBadInput) {
  EXPECT_THROW(rsaPack(std::vector<double>{0.1, -0.1}, kCylinder), InvalidArgument);
  EXPECT_THROW(rsaPack(std::vector<double>{0.0}, kCylinder), InvalidArgument);
  EXPECT_THROW(rsaPack(std::vector<double>{NAN}, kCylinder), InvalidArgument);
  // Larger than the cylinder's cross-section.
  EXPECT_THROW(rsaPack(std::vector<double>{1.5}, kCylinder), InvalidArgument);
  const std::vector<double> ok{0.1};
  EXPECT_THROW(rsaPack(ok, PackingRegion::cylinderX({0, 0, 0}, 0.0, 8.0)), InvalidArgument);
  EXPECT_THROW(rsaPack(ok, PackingRegion::cylinderX({0, 0, 0}, 1.0, -1.0)), InvalidArgument);
  EXPECT_THROW(rsaPack(ok, PackingRegion::box({0, 0, 0}, {1.0, 0.0, 1.0})), InvalidArgument);
  EXPECT_THROW(rsaPack(ok, kCylinder, {1, 0}), InvalidArgument);
}

// The packing's work is bounded in all, not only per sphere: a dense packing stops with a
// message at maxTotalAttempts instead of trying up to n x maxAttemptsPerSphere positions.
TEST(RsaPacking, TotalAttemptBoundStopsWithContext) {
  const std::vector<double> radii(30000, 0.04);
  const PackingRegion box = PackingRegion::box({1.5, 1.5, 1.5}, {3.0, 3.0, 3.0});
  try {
    (void)rsaPack(radii, box, RsaParams{.seed = 1, .maxTotalAttempts = 20000});
    FAIL() << "expected InvalidArgument";
  } catch (const InvalidArgument& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("stopped after 20000 attempts in all"), std::string::npos) << msg;
    EXPECT_NE(msg.find("of 30000 spheres placed"), std::string::npos) << msg;
  }
}
