// Bad arguments raise electrodem::InvalidArgument whose message names the quantity and the bad
// value.
#include "electrodem/core/error.hpp"
#include "electrodem/force/force_field.hpp"
#include "electrodem/integrate/implicit_staggered.hpp"
#include "electrodem/state/particles.hpp"
#include "electrodem/state/species.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

using namespace electrodem;

namespace {

/// Runs f, which must throw InvalidArgument; returns its message ("" and a failure otherwise).
template <class F>
std::string messageOf(F&& f) {
  try {
    f();
  } catch (const InvalidArgument& e) {
    return e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "threw something other than InvalidArgument: " << e.what();
    return {};
  }
  ADD_FAILURE() << "did not throw";
  return {};
}

#define EXPECT_CONTAINS(haystack, needle)                                                          \
  EXPECT_NE(std::string(haystack).find(needle), std::string::npos)                                 \
      << "message \"" << (haystack) << "\" lacks \"" << (needle) << "\""

SpeciesTable oneSpecies() {
  SpeciesTable t;
  t.add(Species{});
  return t;
}

ParticleSpec goodParticle() {
  ParticleSpec p;
  p.radius = 0.05;
  return p;
}

} // namespace

TEST(Validation, InvalidArgumentIsAStdInvalidArgument) {
  // Callers may catch the standard type.
  EXPECT_THROW(require(false, "x", 1, "y"), std::invalid_argument);
  const std::string m = messageOf([] { require(false, "the thing", -0.3, "> 0"); });
  EXPECT_EQ(m, "the thing must be > 0, got -0.3");
}

TEST(Validation, NegativeRadius) {
  const SpeciesTable t = oneSpecies();
  ParticleStore s;
  ParticleSpec p = goodParticle();
  p.radius = -0.3;
  const std::string m = messageOf([&] { s.add(p, t); });
  EXPECT_CONTAINS(m, "radius");
  EXPECT_CONTAINS(m, "-0.3");
  EXPECT_EQ(s.size(), 0u); // nothing was appended
}

TEST(Validation, ZeroRadius) {
  const SpeciesTable t = oneSpecies();
  ParticleStore s;
  ParticleSpec p = goodParticle();
  p.radius = 0.0;
  const std::string m = messageOf([&] { s.add(p, t); });
  EXPECT_CONTAINS(m, "radius");
  EXPECT_CONTAINS(m, "got 0");
}

TEST(Validation, NaNPosition) {
  const SpeciesTable t = oneSpecies();
  ParticleStore s;
  s.add(goodParticle(), t);
  ParticleSpec p = goodParticle();
  p.position = {1.0, std::numeric_limits<double>::quiet_NaN(), 0.0};
  const std::string m = messageOf([&] { s.add(p, t); });
  EXPECT_CONTAINS(m, "position");
  EXPECT_CONTAINS(m, "nan");
  EXPECT_CONTAINS(m, "particle 1"); // names the particle being added
  EXPECT_EQ(s.size(), 1u);
}

TEST(Validation, NegativeMass) {
  const SpeciesTable t = oneSpecies();
  ParticleStore s;
  ParticleSpec p = goodParticle();
  p.mass = -2.5;
  const std::string m = messageOf([&] { s.add(p, t); });
  EXPECT_CONTAINS(m, "mass");
  EXPECT_CONTAINS(m, "-2.5");
}

TEST(Validation, UnknownSpecies) {
  const SpeciesTable t = oneSpecies();
  ParticleStore s;
  ParticleSpec p = goodParticle();
  p.species = 3;
  const std::string m = messageOf([&] { s.add(p, t); });
  EXPECT_CONTAINS(m, "species");
  EXPECT_CONTAINS(m, "got 3");
}

TEST(Validation, SignMustBePlusOrMinusOne) {
  const SpeciesTable t = oneSpecies();
  ParticleStore s;
  for (int sign : {0, 2, -3}) {
    ParticleSpec p = goodParticle();
    p.sign = sign;
    const std::string m = messageOf([&] { s.add(p, t); });
    EXPECT_CONTAINS(m, "sign");
    EXPECT_CONTAINS(m, "got " + std::to_string(sign));
  }
  ParticleSpec ok = goodParticle();
  ok.sign = -1;
  EXPECT_NO_THROW(s.add(ok, t));
}

TEST(Validation, PhiOutsideUnitInterval) {
  for (double phi : {1.5, -0.25}) {
    ImplicitParams p;
    p.phi = phi;
    const std::string m = messageOf([&] { ImplicitStaggered integ(p); });
    EXPECT_CONTAINS(m, "phi");
    EXPECT_CONTAINS(m, phi > 1 ? "1.5" : "-0.25");
  }
  for (double phi : {0.0, 0.5, 1.0}) { // the closed interval's ends are allowed
    ImplicitParams p;
    p.phi = phi;
    EXPECT_NO_THROW(ImplicitStaggered integ(p));
  }
}

TEST(Validation, DtMaxBelowDtInitial) {
  ImplicitParams p;
  p.control.dtInitial = 2.5e-6;
  p.control.dtMax = 1e-6;
  const std::string m = messageOf([&] { ImplicitStaggered integ(p); });
  EXPECT_CONTAINS(m, "dt_max");
  EXPECT_CONTAINS(m, "1e-06");
  EXPECT_CONTAINS(m, "2.5e-06"); // and the dt_0 it must not be below
}

TEST(Validation, TolNotPositive) {
  for (double tol : {0.0, -1e-5}) {
    ImplicitParams p;
    p.control.tol = tol;
    const std::string m = messageOf([&] { ImplicitStaggered integ(p); });
    EXPECT_CONTAINS(m, "TOL");
    EXPECT_CONTAINS(m, tol == 0.0 ? "got 0" : "-1e-05");
  }
}

TEST(Validation, NonUnitWallNormal) {
  ForceModel model;
  model.gravity.g = {}; // none (the core default is the paper's -9.81 m/s^2)
  model.walls.push_back(Wall{.plane = Plane{.point = {-2, 0, 0}, .normal = {2, 0, 0}}});
  const std::string m = messageOf([&] { ForceField f(model, oneSpecies()); });
  EXPECT_CONTAINS(m, "wall 0");
  EXPECT_CONTAINS(m, "normal");
  EXPECT_CONTAINS(m, "got 2");
  model.walls[0].plane.normal = {0.6, 0.8, 0};
  EXPECT_NO_THROW(ForceField(model, oneSpecies()));
}

TEST(Validation, NegativeSpeciesDensity) {
  SpeciesTable t;
  Species s;
  s.name = "binder";
  s.density = -5.0;
  const std::string m = messageOf([&] { t.add(s); });
  EXPECT_CONTAINS(m, "density");
  EXPECT_CONTAINS(m, "-5");
  EXPECT_CONTAINS(m, "binder"); // names the species
  EXPECT_EQ(t.size(), 0u);
}
