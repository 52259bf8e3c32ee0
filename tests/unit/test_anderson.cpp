// Anderson acceleration (integrate/anderson.hpp) on maps whose behaviour is known:
// a linear contraction (where Anderson is a truncated GMRES and must beat the plain iteration
// by far) and a contraction on which the unguarded mixing runs away (so the safeguard is
// what makes it converge).
#include "electrodem/core/error.hpp"
#include "electrodem/integrate/anderson.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <random>
#include <vector>

using namespace electrodem;

namespace {

using Map = std::function<void(const std::vector<double>&, std::vector<double>&)>;

/// Iterates x <- mix(x, G(x)) until |G(x) - x| <= tol or `limit` maps; returns the maps used
/// (limit + 1 when it did not get there) and leaves the last iterate in x.
int solve(const Map& G, std::vector<double>& x, const AndersonParams& p, double tol, int limit,
          bool accelerate = true) {
  AndersonMixer mixer(p);
  mixer.reset(x.size());
  std::vector<double> g(x.size());
  for (int k = 1; k <= limit; ++k) {
    G(x, g);
    double r = 0.0;
    for (std::size_t i = 0; i < x.size(); ++i) r += (g[i] - x[i]) * (g[i] - x[i]);
    if (std::sqrt(r) <= tol) return k;
    if (accelerate)
      mixer.next(x, g);
    else
      x = g;
  }
  return limit + 1;
}

/// G(x) = A x + b with A = Q diag(lambda) Q^T, eigenvalues spread over [0.05, 0.95]:
/// a contraction of rate 0.95, so the plain iteration needs log(tol)/log(0.95) maps.
Map linearContraction(std::size_t n) {
  std::mt19937_64 rng(11);
  std::normal_distribution<double> normal;
  // Q from Gram-Schmidt of a random matrix.
  std::vector<std::vector<double>> q(n, std::vector<double>(n));
  for (auto& row : q)
    for (double& v : row) v = normal(rng);
  for (std::size_t a = 0; a < n; ++a) {
    for (std::size_t c = 0; c < a; ++c) {
      double d = 0.0;
      for (std::size_t i = 0; i < n; ++i) d += q[a][i] * q[c][i];
      for (std::size_t i = 0; i < n; ++i) q[a][i] -= d * q[c][i];
    }
    double s = 0.0;
    for (double v : q[a]) s += v * v;
    for (double& v : q[a]) v /= std::sqrt(s);
  }
  std::vector<double> lambda(n), b(n);
  for (std::size_t a = 0; a < n; ++a) lambda[a] = 0.05 + 0.9 * double(a) / double(n - 1);
  for (double& v : b) v = normal(rng);
  return [q, lambda, b, n](const std::vector<double>& x, std::vector<double>& g) {
    for (std::size_t i = 0; i < n; ++i) g[i] = b[i];
    for (std::size_t a = 0; a < n; ++a) {
      double c = 0.0;
      for (std::size_t i = 0; i < n; ++i) c += q[a][i] * x[i];
      for (std::size_t i = 0; i < n; ++i) g[i] += lambda[a] * c * q[a][i];
    }
  };
}

} // namespace

TEST(Anderson, BeatsThePlainIterationOnALinearContraction) {
  const std::size_t n = 30;
  const Map G = linearContraction(n);
  const double tol = 1e-10;
  std::vector<double> plain(n, 0.0), mixed(n, 0.0);
  const int plainMaps = solve(G, plain, {}, tol, 2000, false);
  AndersonParams p;
  p.window = 8;
  const int mixedMaps = solve(G, mixed, p, tol, 2000);
  // Plain: the slowest mode decays as 0.95^k from O(10): about 500 maps. Anderson(8) is
  // GMRES-like on a linear map: a few tens. Both reach the same fixed point.
  EXPECT_GT(plainMaps, 400);
  EXPECT_LT(mixedMaps, plainMaps / 5) << "plain " << plainMaps << ", Anderson " << mixedMaps;
  for (std::size_t i = 0; i < n; ++i) EXPECT_NEAR(mixed[i], plain[i], 1e-8);
}

TEST(Anderson, FirstCallIsThePlainIterate) {
  AndersonMixer mixer;
  mixer.reset(2);
  std::vector<double> x{1.0, 2.0};
  const std::vector<double> g{0.5, 0.25};
  EXPECT_EQ(mixer.next(x, g), AndersonMixer::Outcome::Plain);
  EXPECT_EQ(x, g);
  EXPECT_EQ(mixer.columns(), 0);
}

TEST(Anderson, WindowHoldsAtMostMDifferences) {
  const Map G = linearContraction(10);
  AndersonParams p;
  p.window = 3;
  AndersonMixer mixer(p);
  mixer.reset(10);
  std::vector<double> x(10, 1.0), g(10);
  for (int k = 0; k < 6; ++k) {
    G(x, g);
    mixer.next(x, g);
    EXPECT_LE(mixer.columns(), 3);
  }
  EXPECT_EQ(mixer.columns(), 3);
}

// G(x) = x - 0.1 tanh(x) is a contraction (G' = 1 - 0.1 sech^2 x in [0.9, 1)) with fixed
// point 0, so the plain iteration converges from anywhere. Anderson with one difference is
// the secant method on tanh, which (like Newton's) runs away from |x0| > ~1.1: the residual
// grows after the first mixed step, and the unguarded mixer ends far out where tanh = +-1.
// The safeguard sees the residual grow, goes back to the plain iterate, and converges.
TEST(Anderson, SafeguardRescuesAMixingThatRunsAway) {
  const Map G = [](const std::vector<double>& x, std::vector<double>& g) {
    g[0] = x[0] - 0.1 * std::tanh(x[0]);
  };
  AndersonParams guarded;
  guarded.window = 2;
  std::vector<double> x{1.5};
  const int maps = solve(G, x, guarded, 1e-12, 200);
  EXPECT_LE(maps, 60); // the plain iteration alone needs about 250 (rate 0.9 near 0)
  EXPECT_LT(std::abs(x[0]), 1e-10);

  AndersonParams unguarded = guarded;
  unguarded.safeguard = false;
  std::vector<double> y{1.5};
  solve(G, y, unguarded, 1e-12, 200);
  EXPECT_FALSE(std::abs(y[0]) < 1.0) << "the unguarded mixing converged: x = " << y[0];
}

TEST(Anderson, SafeguardCountsItsFallbacks) {
  const Map G = [](const std::vector<double>& x, std::vector<double>& g) {
    g[0] = x[0] - 0.1 * std::tanh(x[0]);
  };
  AndersonParams p;
  p.window = 2;
  AndersonMixer mixer(p);
  mixer.reset(1);
  std::vector<double> x{1.5}, g(1);
  int fallbacks = 0;
  for (int k = 0; k < 10; ++k) {
    G(x, g);
    fallbacks += mixer.next(x, g) == AndersonMixer::Outcome::Fallback;
  }
  EXPECT_GT(fallbacks, 0);
  EXPECT_EQ(mixer.fallbacks(), fallbacks);
}

TEST(Anderson, RefusesBadParameters) {
  AndersonParams p;
  p.window = 0;
  EXPECT_THROW(validate(p), InvalidArgument);
  p = {};
  p.window = 17;
  EXPECT_THROW(validate(p), InvalidArgument);
  p = {};
  p.regularization = -1.0;
  EXPECT_THROW(validate(p), InvalidArgument);
  p = {};
  p.maxCondition = 1.0;
  EXPECT_THROW(validate(p), InvalidArgument);
}

// The dot products add each block's products in order and the blocks exactly: mixing the
// same vector with its blocks permuted gives the permuted iterates bit for bit (a plain
// running sum over the entries would not), and a block left out of the count (a ghost of a
// distributed run) changes nothing but is mixed with the same weights.
TEST(Anderson, MixesTheSameWhateverTheOrderOfTheBlocks) {
  const std::size_t block = 6, blocks = 10, n = block * blocks;
  const Map G = linearContraction(n);
  std::vector<std::size_t> perm(blocks); // block b of the permuted vector is block perm[b]
  for (std::size_t b = 0; b < blocks; ++b) perm[b] = (7 * b + 3) % blocks;
  auto permute = [&](const std::vector<double>& v) {
    std::vector<double> p(n);
    for (std::size_t b = 0; b < blocks; ++b)
      for (std::size_t c = 0; c < block; ++c) p[b * block + c] = v[perm[b] * block + c];
    return p;
  };
  auto unpermute = [&](const std::vector<double>& p) {
    std::vector<double> v(n);
    for (std::size_t b = 0; b < blocks; ++b)
      for (std::size_t c = 0; c < block; ++c) v[perm[b] * block + c] = p[b * block + c];
    return v;
  };
  AndersonMixer plain, permuted, withGhost;
  plain.reset(n, block);
  permuted.reset(n, block);
  withGhost.reset(n + block, block); // one more block, not counted
  std::vector<std::uint8_t> counted(blocks + 1, 1);
  counted[blocks] = 0;
  std::vector<double> x(n, 0.0), g(n), xp(n, 0.0), xg(n + block, 0.0), gg(n + block);
  for (int k = 0; k < 12; ++k) {
    G(x, g);
    plain.next(x, g);
    std::vector<double> gp(n);
    G(unpermute(xp), gp);
    const std::vector<double> gpp = permute(gp);
    permuted.next(xp, gpp);
    // The ghost block: any values (here huge), and its image the same.
    std::vector<double> head(xg.begin(), xg.begin() + static_cast<std::ptrdiff_t>(n)), gh(n);
    G(head, gh);
    std::copy(gh.begin(), gh.end(), gg.begin());
    for (std::size_t c = 0; c < block; ++c) gg[n + c] = 1e200 * static_cast<double>(k + 1);
    withGhost.next(xg, gg, {counted, {}});
    const std::vector<double> back = unpermute(xp);
    for (std::size_t i = 0; i < n; ++i) {
      ASSERT_EQ(back[i], x[i]) << "iteration " << k << ", entry " << i;
      ASSERT_EQ(xg[i], x[i]) << "iteration " << k << ", entry " << i;
    }
  }
  EXPECT_GT(plain.columns(), 1); // it did mix
}

TEST(Anderson, RefusesBlocksThatDoNotTileTheVector) {
  AndersonMixer m;
  EXPECT_THROW(m.reset(10, 6), InvalidArgument);
  EXPECT_THROW(m.reset(12, 0), InvalidArgument);
  m.reset(12, 6);
  std::vector<double> x(12, 0.0), g(12, 1.0);
  const std::vector<std::uint8_t> wrong(3, 1); // 2 blocks, 3 flags
  EXPECT_THROW(m.next(x, g, {wrong, {}}), InvalidArgument);
}
