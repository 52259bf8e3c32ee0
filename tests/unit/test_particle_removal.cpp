// Particle bookkeeping: persistent ids and image counts in the store, removing
// particles from a System (the store compacted in order, the contact history re-keyed, the
// integrators' caches compacted), a removal that gives the same bits as a run that never had
// the particle, snapshots after a removal restored into a fresh System, and ids in outputs.
#include "electrodem/core/error.hpp"
#include "electrodem/integrate/implicit_staggered.hpp"
#include "electrodem/integrate/velocity_verlet.hpp"
#include "electrodem/io/output.hpp"
#include "electrodem/sim/diagnose.hpp"
#include "electrodem/sim/run.hpp"
#include "electrodem/sim/snapshot.hpp"
#include "electrodem/system/system.hpp"

#include <gtest/gtest.h>

#include <bit>
#include <limits>
#include <memory>
#include <string>
#include <vector>

using namespace electrodem;

namespace {

bool sameBits(double a, double b) {
  return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b);
}
bool sameBits(const Vec3& a, const Vec3& b) {
  return sameBits(a.x, b.x) && sameBits(a.y, b.y) && sameBits(a.z, b.z);
}

/// Particles a and b overlap enough to bond, c presses into the wall z = 0 and slides;
/// Cundall-Strack friction keeps springs. With `far`, a particle far from all of them comes
/// first (index 0), so the others' indices shift when it goes.
System makeSystem(bool far) {
  SpeciesTable sp;
  sp.add(Species{});
  ParticleStore ps;
  if (far) ps.add({{5.0, 4.0, 3.0}, {0.5, 0.0, 0.0}, {0.0, 0.0, 2.0}, 0.05, 0}, sp);
  ps.add({{0.1, 1.0 / 3.0, 1.0}, {0.01, -0.02, 0.0}, {0.0, 3.0, -1.0 / 7.0}, 0.05, 0}, sp);
  ps.add({{0.1 + 0.088, 1.0 / 3.0, 1.0}, {}, {1.0, 0.0, 0.0}, 0.05, 0}, sp);
  ps.add({{3.0, 2.0, 0.045}, {0.3, 0.2, -0.1}, {}, 0.05, 0}, sp);
  ForceModel m;
  m.gravity.g = {}; // none (the core default is the paper's -9.81 m/s^2)
  m.friction = CundallStrack{};
  m.walls.push_back(Wall{.plane = Plane{.point = {0.0, 0.0, 0.0}, .normal = {0.0, 0.0, 1.0}}});
  return System(std::move(ps), sp, m);
}

void expectSameBits(const System& a, const System& b) {
  ASSERT_EQ(a.particles().size(), b.particles().size());
  EXPECT_TRUE(sameBits(a.time(), b.time()));
  for (std::size_t i = 0; i < a.particles().size(); ++i) {
    EXPECT_TRUE(sameBits(a.particles().position(i), b.particles().position(i))) << i;
    EXPECT_TRUE(sameBits(a.particles().velocity(i), b.particles().velocity(i))) << i;
    EXPECT_TRUE(sameBits(a.particles().angularVelocity(i), b.particles().angularVelocity(i))) << i;
  }
  ASSERT_EQ(a.history().pairCount(), b.history().pairCount());
  ASSERT_EQ(a.history().wallCount(), b.history().wallCount());
  for (const auto& [key, h] : a.history().pairEntries()) {
    const ContactHistory* other = b.history().find(false, key);
    ASSERT_NE(other, nullptr) << key;
    EXPECT_EQ(h.bonded, other->bonded);
    EXPECT_TRUE(sameBits(h.spring, other->spring));
  }
  for (const auto& [key, h] : a.history().walls()) {
    const auto it = b.history().walls().find(key);
    ASSERT_NE(it, b.history().walls().end()) << key;
    EXPECT_TRUE(sameBits(h.spring, it->second.spring));
  }
}

} // namespace

// ------------------------------------------------------------ the store

TEST(ParticleIds, DefaultToTheIndexAndFollowRemoval) {
  System sys = makeSystem(true);
  ParticleStore& s = sys.particles();
  ASSERT_EQ(s.size(), 4u);
  for (std::size_t i = 0; i < s.size(); ++i) {
    EXPECT_EQ(s.id(i), i);
    EXPECT_EQ(s.image(i), (ImageCount{0, 0, 0}));
  }
  EXPECT_TRUE(s.idsAreIndices());
  s.image(2) = ImageCount{1, -2, 3};
  const double r3 = s.position(3).x;
  s.remove(std::vector<std::size_t>{0, 1});
  ASSERT_EQ(s.size(), 2u);
  EXPECT_EQ(s.id(0), 2u);
  EXPECT_EQ(s.id(1), 3u);
  EXPECT_EQ(s.image(0), (ImageCount{1, -2, 3})); // went with its particle
  EXPECT_EQ(s.position(1).x, r3);
  EXPECT_EQ(s.radii().size(), 2u);
  EXPECT_EQ(s.masses().size(), 2u);
  EXPECT_FALSE(s.idsAreIndices());
  // A particle added later gets the next id after the last.
  SpeciesTable sp;
  sp.add(Species{});
  EXPECT_EQ(s.add({{9.0, 9.0, 9.0}, {}, {}, 0.05, 0}, sp), 2u);
  EXPECT_EQ(s.id(2), 4u);
}

TEST(ParticleIds, RemovingTheLastParticlesKeepsIdsIndices) {
  System sys = makeSystem(true);
  sys.particles().remove(std::vector<std::size_t>{3});
  EXPECT_TRUE(sys.particles().idsAreIndices());
}

TEST(ParticleIds, RemoveRefusesBadIndices) {
  System sys = makeSystem(true);
  EXPECT_THROW(sys.particles().remove(std::vector<std::size_t>{4}), InvalidArgument);
  EXPECT_THROW(sys.particles().remove(std::vector<std::size_t>{2, 1}), InvalidArgument);
  EXPECT_THROW(sys.removeParticles(std::vector<std::size_t>{1, 1}), InvalidArgument);
  EXPECT_THROW(sys.removeParticles(std::vector<std::size_t>{7}), InvalidArgument);
  EXPECT_EQ(sys.particles().size(), 4u);
  EXPECT_EQ(sys.particleGeneration(), 0u);
}

// ------------------------------------------------------------ the System

// A bonded pair above a removed particle stays bonded (its key is re-made with the new
// indices); a wall entry moves with its particle; the removed particle's entries go.
TEST(RemoveParticles, RemapsTheContactHistory) {
  System sys = makeSystem(true);
  VelocityVerlet vv(1e-5);
  advanceTo(sys, vv, 2e-4);
  ASSERT_NE(sys.history().findPair(1, 2), nullptr);
  ASSERT_TRUE(sys.history().findPair(1, 2)->bonded);
  ASSERT_NE(sys.history().findWall(3, 0), nullptr);
  const Vec3 spring = sys.history().findWall(3, 0)->spring;
  // Far particle 0 and the bond history of nothing else: 0 goes.
  const std::vector<std::size_t> removed = removeParticles(sys, vv, std::vector<std::size_t>{0});
  EXPECT_EQ(removed, std::vector<std::size_t>{0});
  EXPECT_EQ(sys.particleGeneration(), 1u);
  ASSERT_EQ(sys.particles().size(), 3u);
  ASSERT_NE(sys.history().findPair(0, 1), nullptr);
  EXPECT_TRUE(sys.history().findPair(0, 1)->bonded);
  EXPECT_EQ(sys.history().findPair(1, 2), nullptr);
  ASSERT_NE(sys.history().findWall(2, 0), nullptr);
  EXPECT_TRUE(sameBits(sys.history().findWall(2, 0)->spring, spring));
  EXPECT_EQ(sys.history().findWall(3, 0), nullptr);
  // The lists were rebuilt for the three: the bonded pair is in them.
  ASSERT_EQ(sys.interactions().contacts().neighbors(0).size(), 1u);
  EXPECT_EQ(sys.interactions().contacts().neighbors(0)[0], 1u);
  // Now a bonded particle goes, given out of order with another: its bond goes with it.
  removeParticles(sys, vv, std::vector<std::size_t>{2, 0});
  ASSERT_EQ(sys.particles().size(), 1u);
  EXPECT_EQ(sys.particles().id(0), 2u);
  EXPECT_EQ(sys.history().pairCount(), 0u);
  EXPECT_TRUE(sys.history().walls().empty());
  advanceTo(sys, vv, 3e-4); // and the run goes on
}

// Removing a particle that acts on no other gives, with velocity Verlet, the same bits as a
// run that never had it: the cached forces of the others are kept (compacted), not
// recomputed (which would see v(n+1) and the committed history instead of v(n+1/2)).
TEST(RemoveParticles, VerletMatchesARunWithoutTheParticleBitForBit) {
  System a = makeSystem(true);
  System b = makeSystem(false);
  VelocityVerlet va(1e-5), vb(1e-5);
  advanceTo(a, va, 3e-4);
  advanceTo(b, vb, 3e-4);
  va.step(a, 1.0); // a step not shortened to a limit: the cached forces are used next
  vb.step(b, 1.0);
  removeParticles(a, va, std::vector<std::size_t>{0});
  expectSameBits(a, b);
  advanceTo(a, va, 9e-4);
  advanceTo(b, vb, 9e-4);
  expectSameBits(a, b);
  EXPECT_EQ(a.particles().id(0), 1u);
  EXPECT_EQ(b.particles().id(0), 0u);

  // The control: without the cached forces (a fresh integrator) the bits differ, so the
  // comparison above does see what the hook keeps.
  System c = makeSystem(true);
  VelocityVerlet vc(1e-5);
  advanceTo(c, vc, 3e-4);
  vc.step(c, 1.0);
  c.removeParticles(std::vector<std::size_t>{0});
  VelocityVerlet fresh(1e-5);
  advanceTo(c, fresh, 9e-4);
  bool differs = false;
  for (std::size_t i = 0; i < c.particles().size(); ++i)
    differs = differs || !sameBits(c.particles().velocity(i), a.particles().velocity(i));
  EXPECT_TRUE(differs);
}

TEST(RemoveParticles, ImplicitContinuesWithCompactedPredictor) {
  ImplicitParams p;
  p.control.dtInitial = 1e-6;
  p.control.dtMax = 2e-5;
  for (const SweepOrdering o :
       {SweepOrdering::Jacobi, SweepOrdering::GaussSeidel, SweepOrdering::Coloured}) {
    p.ordering = o;
    System sys = makeSystem(true);
    ImplicitStaggered integ(p);
    advanceTo(sys, integ, 2e-4);
    ASSERT_EQ(integ.state().force.size(), 4u); // the extrapolated predictor's forces
    removeParticles(sys, integ, std::vector<std::size_t>{0});
    EXPECT_EQ(integ.state().force.size(), 3u);
    advanceTo(sys, integ, 6e-4);
    ASSERT_NE(sys.history().findPair(0, 1), nullptr);
    EXPECT_TRUE(sys.history().findPair(0, 1)->bonded);
  }
}

// ------------------------------------------------------------ snapshots

// A snapshot taken after a removal, restored into a System built afresh from the same
// particles (a resumed run), removes what the snapshot lacks and continues bit for bit.
template <class MakeIntegrator>
void expectResumeAfterRemoval(MakeIntegrator make) {
  System a = makeSystem(true);
  std::unique_ptr<Integrator> ia = make();
  advanceTo(a, *ia, 2e-4);
  removeParticles(a, *ia, std::vector<std::size_t>{0});
  a.particles().image(1) = ImageCount{0, 2, -1};
  advanceTo(a, *ia, 3e-4);
  ia->step(a, 1.0);
  const Snapshot snap = capture(a, *ia);
  EXPECT_EQ(snap.ids, (std::vector<std::uint64_t>{1, 2, 3}));
  System b = makeSystem(true);
  std::unique_ptr<Integrator> ib = make();
  restore(snap, b, *ib);
  expectSameBits(a, b);
  EXPECT_EQ(b.particles().id(0), 1u);
  EXPECT_EQ(b.particles().image(1), (ImageCount{0, 2, -1}));
  advanceTo(a, *ia, 8e-4);
  advanceTo(b, *ib, 8e-4);
  expectSameBits(a, b);
}

TEST(RemoveParticles, VerletResumesAfterRemovalBitForBit) {
  expectResumeAfterRemoval([] { return std::make_unique<VelocityVerlet>(1e-5); });
}

TEST(RemoveParticles, ImplicitResumesAfterRemovalBitForBit) {
  expectResumeAfterRemoval([] {
    ImplicitParams p;
    p.control.dtInitial = 1e-6;
    p.control.dtMax = 2e-5;
    return std::make_unique<ImplicitStaggered>(p);
  });
}

TEST(RemoveParticles, RestoreRefusesIdsTheSystemDoesNotHold) {
  System a = makeSystem(true);
  VelocityVerlet va(1e-5);
  Snapshot snap = capture(a, va);
  snap.ids = {0, 1, 2, 9};
  System b = makeSystem(true);
  VelocityVerlet vb(1e-5);
  EXPECT_THROW(restore(snap, b, vb), InvalidArgument);
  snap.ids = {2, 1, 2, 3}; // an id twice
  EXPECT_THROW(restore(snap, b, vb), InvalidArgument);
  // Another order of the same ids is a store sorted by cell: restored in that order.
  snap.ids = {2, 1, 0, 3};
  restore(snap, b, vb);
  EXPECT_EQ(b.particles().id(0), 2u);
  EXPECT_TRUE(sameBits(b.particles().position(0), a.particles().position(0)));
}

// ------------------------------------------------------------ outputs

TEST(RemoveParticles, OutputsReportIds) {
  System sys = makeSystem(true);
  VelocityVerlet vv(1e-5);
  const std::string before = finalCsv(sys.particles());
  EXPECT_NE(before.find("\n0,0,0.05,5,4,3,"), std::string::npos) << before;
  removeParticles(sys, vv, std::vector<std::size_t>{0, 2});
  const std::string csv = finalCsv(sys.particles());
  EXPECT_EQ(csv.substr(0, csv.find('\n')), "id,species,radius,x,y,z,vx,vy,vz,wx,wy,wz");
  EXPECT_NE(csv.find("\n1,0,0.05,0.1,"), std::string::npos) << csv;
  EXPECT_NE(csv.find("\n3,0,0.05,3,"), std::string::npos) << csv;
  EXPECT_EQ(csv.find("\n0,"), std::string::npos) << csv;
  EXPECT_EQ(csv.find("\n2,"), std::string::npos) << csv;
  // Image columns at the end, only when asked (a periodic domain).
  sys.particles().image(1) = ImageCount{-1, 0, 7};
  const std::string withImages = finalCsv(sys.particles(), true);
  EXPECT_EQ(withImages.substr(0, withImages.find('\n')),
            "id,species,radius,x,y,z,vx,vy,vz,wx,wy,wz,ix,iy,iz");
  EXPECT_NE(withImages.find(",0,0,0\n3,"), std::string::npos) << withImages;
  EXPECT_EQ(withImages.substr(withImages.size() - 8), ",-1,0,7\n");
  // Frames: the standard arrays alone by default; id and image when asked.
  const std::string plain = vtpFrame(sys);
  EXPECT_EQ(plain.find("Name=\"id\""), std::string::npos);
  EXPECT_EQ(plain.find("Name=\"image\""), std::string::npos);
  const std::string vtp = vtpFrame(sys, FrameFields{.ids = true, .images = true});
  EXPECT_NE(vtp.find("Name=\"id\" NumberOfComponents=\"1\" format=\"ascii\">\n1 3\n"),
            std::string::npos)
      << vtp;
  EXPECT_NE(vtp.find("Name=\"image\" NumberOfComponents=\"3\" format=\"ascii\">\n0 0 0 -1 0 7\n"),
            std::string::npos)
      << vtp;
}

TEST(RemoveParticles, TimeSeriesLostColumnAndRunJson) {
  EXPECT_EQ(TimeSeriesWriter::header().find("lost"), std::string::npos);
  const std::string h = TimeSeriesWriter::header(true);
  EXPECT_TRUE(h.ends_with(",clusters_ge20,lost"));
  StepRecord rec;
  const Observables obs;
  EXPECT_TRUE(TimeSeriesWriter::row(3, rec, obs, 5).ends_with(",5"));
  EXPECT_EQ(TimeSeriesWriter::row(3, rec, obs).size() + 2,
            TimeSeriesWriter::row(3, rec, obs, 5).size());
  RunInfo info;
  EXPECT_EQ(runJson(info).find("lost"), std::string::npos); // no removal: as before
  info.removal = true;
  info.lost = 3;
  info.lostIds = {7, 2, 11};
  const std::string json = runJson(info);
  EXPECT_NE(json.find("  \"lost\": 3,\n  \"lost_ids\": [7, 2, 11],\n"), std::string::npos) << json;
}

// Failure reports name ids: after particle 0 went, index 0 is particle 1.
TEST(RemoveParticles, DiagnosisNamesIds) {
  System sys = makeSystem(true);
  VelocityVerlet vv(1e-5);
  removeParticles(sys, vv, std::vector<std::size_t>{0});
  sys.particles().velocity(2) = {0.0, 0.0, std::numeric_limits<double>::quiet_NaN()};
  const Diagnosis d = diagnose(sys, FailureKind::NonFinite);
  ASSERT_EQ(d.nonFinite.size(), 1u);
  EXPECT_EQ(d.nonFinite[0].id, 2u); // the index
  EXPECT_NE(d.findings.find("particle 3 (velocity) is not finite"), std::string::npos)
      << d.findings;
  EXPECT_NE(d.findings.find("particles 1 and 2 overlap by"), std::string::npos) << d.findings;
  sys.particles().velocity(2) = {};
  DomainBox box{{-1.0, -1.0, -1.0}, {2.0, 2.0, 2.0}};
  try {
    checkDomain(sys, box); // index 2 (id 3) is at x = 3
    ADD_FAILURE() << "no SolverError";
  } catch (const SolverError& e) {
    EXPECT_NE(std::string(e.what()).find("particle 3 left the domain"), std::string::npos)
        << e.what();
  }
  // Along a periodic axis nothing leaves; with x periodic, id 3 is inside.
  box.periodic = {true, false, false};
  EXPECT_NO_THROW(checkDomain(sys, box));
  EXPECT_TRUE(allOutside(sys.particles(), box).empty());
  box.periodic = {false, false, false};
  EXPECT_EQ(allOutside(sys.particles(), box), std::vector<std::size_t>{2});
}
