// Unit tests of checkpoints: the core snapshot continues a run bit for bit, and
// the file format round-trips and refuses truncated, corrupt and foreign files.
#include "electrodem/integrate/implicit_staggered.hpp"
#include "electrodem/integrate/velocity_verlet.hpp"
#include "electrodem/io/checkpoint.hpp"
#include "electrodem/sim/run.hpp"
#include "electrodem/sim/snapshot.hpp"
#include "electrodem/system/system.hpp"

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <unistd.h>

using namespace electrodem;
namespace fs = std::filesystem;

namespace {

/// Three particles: 0 and 1 overlap enough to bond, 2 presses into the wall z = 0 and
/// slides; Cundall-Strack friction keeps springs in the history.
System sampleSystem() {
  SpeciesTable sp;
  sp.add(Species{});
  ParticleStore ps;
  ps.add({{0.1, 1.0 / 3.0, 1.0}, {0.01, -0.02, 0.0}, {0.0, 3.0, -1.0 / 7.0}, 0.05, 0}, sp);
  ps.add({{0.1 + 0.088, 1.0 / 3.0, 1.0}, {}, {1.0, 0.0, 0.0}, 0.05, 0}, sp);
  ps.add({{3.0, 2.0, 0.045}, {0.3, 0.2, -0.1}, {}, 0.05, 0}, sp);
  ForceModel m;
  m.gravity.g = {}; // none (the core default is the paper's -9.81 m/s^2)
  m.friction = CundallStrack{};
  m.walls.push_back(Wall{.plane = Plane{.point = {0.0, 0.0, 0.0}, .normal = {0.0, 0.0, 1.0}}});
  return System(std::move(ps), sp, m);
}

bool sameBits(double a, double b) {
  return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b);
}

void expectSameState(const System& a, const System& b) {
  ASSERT_EQ(a.particles().size(), b.particles().size());
  EXPECT_TRUE(sameBits(a.time(), b.time()));
  for (std::size_t i = 0; i < a.particles().size(); ++i) {
    const Vec3 ra = a.particles().position(i), rb = b.particles().position(i);
    const Vec3 va = a.particles().velocity(i), vb = b.particles().velocity(i);
    const Vec3 wa = a.particles().angularVelocity(i), wb = b.particles().angularVelocity(i);
    for (auto [x, y] : {std::pair{ra.x, rb.x},
                        {ra.y, rb.y},
                        {ra.z, rb.z},
                        {va.x, vb.x},
                        {va.y, vb.y},
                        {va.z, vb.z},
                        {wa.x, wb.x},
                        {wa.y, wb.y},
                        {wa.z, wb.z}})
      EXPECT_TRUE(sameBits(x, y)) << "particle " << i << ": " << x << " vs " << y;
  }
  EXPECT_EQ(a.history().pairCount(), b.history().pairCount());
  EXPECT_EQ(a.history().wallCount(), b.history().wallCount());
}

Checkpoint sampleCheckpoint() {
  System sys = sampleSystem();
  VelocityVerlet vv(1e-5);
  advanceTo(sys, vv, 2e-4);
  Checkpoint c;
  c.run.scenario = "scenarios/quickstart.toml";
  c.run.scenarioHash = fnv1a64("[scenario]\n");
  c.run.startUnixSeconds = 1'800'000'000;
  c.run.wallSeconds = 12.5;
  c.run.steps = 20;
  c.run.restarts = 3;
  c.run.seriesEvery = 2;
  c.run.checkpointEvery = "10min";
  c.run.warnedEps = true;
  c.run.seriesBytes = 1234;
  c.run.seriesRows = 10;
  c.run.seriesHash = 42;
  c.run.frames = {{0.0, "frames/frame_0000.vtp"}, {1e-4, "frames/frame_0001.vtp"}};
  c.run.inputs = {{"particles.csv", "/data/particles.csv", 52, fnv1a64("x,y,z\n")}};
  c.state = capture(sys, vv);
  return c;
}

/// Bytes of the fields format 4 appends (ids, image counts, lost count, lost ids).
std::size_t formatFourBytes(const Checkpoint& c) {
  return 8 + 8 * c.state.ids.size() + 8 + 12 * c.state.images.size() + 8 + 8 +
         8 * c.run.lostIds.size();
}

/// A file of format `version` with payload `payload`.
std::string withHeader(std::uint32_t version, const std::string& payload) {
  std::string out = "EDEMCKPT";
  for (int b = 0; b < 4; ++b) out += static_cast<char>((version >> (8 * b)) & 0xffu);
  for (std::uint64_t v : {std::uint64_t{payload.size()}, fnv1a64(payload)})
    for (int b = 0; b < 8; ++b) out += static_cast<char>((v >> (8 * b)) & 0xffu);
  return out + payload;
}

void expectSameVecs(const std::vector<Vec3>& a, const std::vector<Vec3>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_TRUE(sameBits(a[i].x, b[i].x) && sameBits(a[i].y, b[i].y) && sameBits(a[i].z, b[i].z));
  }
}

/// Decoding must throw CheckpointError whose message contains every part.
void expectRefused(std::string_view bytes, std::initializer_list<std::string> parts) {
  try {
    decodeCheckpoint(bytes, "ck.edc");
    ADD_FAILURE() << "accepted";
  } catch (const CheckpointError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("ck.edc"), std::string::npos) << msg;
    for (const auto& p : parts) EXPECT_NE(msg.find(p), std::string::npos) << msg;
  }
}

} // namespace

// ------------------------------------------------------------ core snapshot

template <class MakeIntegrator>
void expectBitwiseContinuation(MakeIntegrator make) {
  System a = sampleSystem();
  std::unique_ptr<Integrator> ia = make();
  advanceTo(a, *ia, 3e-4);
  // One step not shortened to a time limit: velocity Verlet then holds cached forces that
  // a recomputation would not reproduce (it would see v(n+1) instead of v(n+1/2)).
  ia->step(a, 1.0);
  ASSERT_GT(a.history().pairCount() + a.history().wallCount(), 0u) << "no contact history";
  const Snapshot snap = capture(a, *ia);
  System b = sampleSystem(); // as a resumed run: built afresh, then restored
  std::unique_ptr<Integrator> ib = make();
  restore(snap, b, *ib);
  expectSameState(a, b);
  EXPECT_TRUE(sameBits(ia->currentDt(), ib->currentDt()));
  advanceTo(a, *ia, 8e-4);
  advanceTo(b, *ib, 8e-4);
  expectSameState(a, b);
}

TEST(Snapshot, VelocityVerletContinuesBitForBit) {
  expectBitwiseContinuation([] { return std::make_unique<VelocityVerlet>(1e-5); });
}

TEST(Snapshot, ImplicitContinuesBitForBit) {
  expectBitwiseContinuation([] {
    ImplicitParams p;
    p.control.dtInitial = 1e-6;
    p.control.dtMax = 2e-5;
    return std::make_unique<ImplicitStaggered>(p);
  });
}

// The solver options carry state too: the PI rule remembers e_{n-1} and the extrapolated
// predictor the last step's start forces (both in the checkpoint); the Anderson window is
// rebuilt within each step (no state to carry).
TEST(Snapshot, ImplicitPIAndersonContinuesBitForBit) {
  expectBitwiseContinuation([] {
    ImplicitParams p;
    p.control.dtInitial = 1e-6;
    p.control.dtMax = 2e-5;
    p.control.rule = StepRule::PI;
    p.acceleration = Acceleration::Anderson;
    p.predictor = Predictor::Extrapolated; // carries the last step's start forces
    return std::make_unique<ImplicitStaggered>(p);
  });
}

TEST(Snapshot, CaptureSortsHistoryAndRecordsLists) {
  const Checkpoint c = sampleCheckpoint();
  for (std::size_t k = 1; k < c.state.pairs.size(); ++k)
    EXPECT_LT(c.state.pairs[k - 1].key, c.state.pairs[k].key);
  EXPECT_EQ(c.state.contacts.reference.size(), 3u);
  EXPECT_GT(c.state.contacts.skin, 0.0);
  EXPECT_EQ(c.state.integrator.force.size(), 3u); // velocity Verlet caches its forces
}

TEST(Snapshot, RefusesAnotherParticleCount) {
  Snapshot snap = sampleCheckpoint().state;
  snap.positions.pop_back();
  System sys = sampleSystem();
  VelocityVerlet vv(1e-5);
  EXPECT_THROW(restore(snap, sys, vv), InvalidArgument);
}

// ------------------------------------------------------------ file format

TEST(CheckpointFile, Fnv1a64KnownValues) {
  EXPECT_EQ(fnv1a64(""), 0xcbf29ce484222325ull);
  EXPECT_EQ(fnv1a64("a"), 0xaf63dc4c8601ec8cull);
  EXPECT_EQ(fnv1a64("foobar"), 0x85944171f73967e8ull);
}

TEST(CheckpointFile, RoundTrip) {
  Checkpoint c = sampleCheckpoint();
  c.state.integrator.controllerMemory = 0.37;        // format 3: the PI rule's e_{n-1}
  c.state.images[1] = ImageCount{-3, 0, 2147483647}; // format 4: ids, images, lost
  c.run.lost = 4;
  c.run.lostIds = {9, 3, 5, 1};
  const std::string bytes = encodeCheckpoint(c);
  EXPECT_EQ(bytes.substr(0, 8), "EDEMCKPT");
  const Checkpoint d = decodeCheckpoint(bytes, "ck.edc");
  EXPECT_EQ(d.run.scenario, c.run.scenario);
  EXPECT_EQ(d.run.scenarioHash, c.run.scenarioHash);
  EXPECT_EQ(d.run.startUnixSeconds, c.run.startUnixSeconds);
  EXPECT_TRUE(sameBits(d.run.wallSeconds, c.run.wallSeconds));
  EXPECT_EQ(d.run.steps, c.run.steps);
  EXPECT_EQ(d.run.restarts, c.run.restarts);
  EXPECT_EQ(d.run.seriesEvery, c.run.seriesEvery);
  EXPECT_EQ(d.run.checkpointEvery, c.run.checkpointEvery);
  EXPECT_EQ(d.run.warnedEps, c.run.warnedEps);
  EXPECT_EQ(d.run.seriesBytes, c.run.seriesBytes);
  EXPECT_EQ(d.run.seriesRows, c.run.seriesRows);
  EXPECT_EQ(d.run.seriesHash, c.run.seriesHash);
  EXPECT_EQ(d.run.frames, c.run.frames);
  EXPECT_EQ(d.run.inputs, c.run.inputs);
  EXPECT_TRUE(d.run.inputsRecorded);
  EXPECT_TRUE(sameBits(d.state.time, c.state.time));
  expectSameVecs(d.state.positions, c.state.positions);
  expectSameVecs(d.state.velocities, c.state.velocities);
  expectSameVecs(d.state.angularVelocities, c.state.angularVelocities);
  EXPECT_TRUE(sameBits(d.state.integrator.controllerMemory, c.state.integrator.controllerMemory));
  EXPECT_EQ(d.state.ids, (std::vector<std::uint64_t>{0, 1, 2}));
  EXPECT_EQ(d.state.images, c.state.images);
  EXPECT_EQ(d.run.lost, 4u);
  EXPECT_EQ(d.run.lostIds, c.run.lostIds);
  ASSERT_EQ(d.state.pairs.size(), c.state.pairs.size());
  ASSERT_EQ(d.state.walls.size(), c.state.walls.size());
  ASSERT_GT(c.state.pairs.size() + c.state.walls.size(), 0u);
  for (std::size_t k = 0; k < c.state.pairs.size(); ++k) {
    EXPECT_EQ(d.state.pairs[k].key, c.state.pairs[k].key);
    EXPECT_EQ(d.state.pairs[k].bonded, c.state.pairs[k].bonded);
    expectSameVecs({d.state.pairs[k].spring}, {c.state.pairs[k].spring});
  }
  for (std::size_t k = 0; k < c.state.walls.size(); ++k) {
    EXPECT_EQ(d.state.walls[k].key, c.state.walls[k].key);
    expectSameVecs({d.state.walls[k].spring}, {c.state.walls[k].spring});
  }
  EXPECT_TRUE(sameBits(d.state.contacts.skin, c.state.contacts.skin));
  expectSameVecs(d.state.contacts.reference, c.state.contacts.reference);
  expectSameVecs(d.state.nearField.reference, c.state.nearField.reference);
  EXPECT_TRUE(sameBits(d.state.integrator.dt, c.state.integrator.dt));
  EXPECT_TRUE(sameBits(d.state.integrator.forceDt, c.state.integrator.forceDt));
  expectSameVecs(d.state.integrator.force, c.state.integrator.force);
  expectSameVecs(d.state.integrator.moment, c.state.integrator.moment);
  EXPECT_EQ(encodeCheckpoint(d), bytes); // and encoding is deterministic
}

TEST(CheckpointFile, TruncatedFileIsRefused) {
  const std::string bytes = encodeCheckpoint(sampleCheckpoint());
  expectRefused(bytes.substr(0, bytes.size() - 1), {"truncated"});
  expectRefused(bytes.substr(0, 20), {"truncated"});
  expectRefused(bytes.substr(0, 5), {"truncated"});
  expectRefused("", {"truncated"});
}

TEST(CheckpointFile, FlippedByteIsRefused) {
  const std::string good = encodeCheckpoint(sampleCheckpoint());
  // Every byte of the payload, and of the checksum, is covered by the checksum.
  for (std::size_t at : {std::size_t{20}, std::size_t{28}, good.size() / 2, good.size() - 1}) {
    std::string bad = good;
    bad[at] = static_cast<char>(bad[at] ^ 0x10);
    expectRefused(bad, {"checksum"});
  }
}

TEST(CheckpointFile, WrongMagicIsRefused) {
  std::string bad = encodeCheckpoint(sampleCheckpoint());
  bad[2] = 'X';
  expectRefused(bad, {"magic"});
  expectRefused("# Resolved scenario\n[scenario]\nname = \"x\"\n", {"magic"});
}

TEST(CheckpointFile, WrongVersionIsRefused) {
  std::string bad = encodeCheckpoint(sampleCheckpoint());
  bad[8] = static_cast<char>(kCheckpointVersion + 1); // little-endian u32 after the magic
  expectRefused(bad, {"version " + std::to_string(kCheckpointVersion + 1),
                      "versions 1 to " + std::to_string(kCheckpointVersion)});
}

// Format 1 (before the input digests) had no input digests: it is still read, and says so, so that
// a resume can warn that the input files' content is not checked.
TEST(CheckpointFile, FormatOneIsReadWithoutInputDigests) {
  Checkpoint c = sampleCheckpoint();
  c.run.inputs.clear();
  const std::string v2 = encodeCheckpoint(c);
  // The payload of format 1 is that of format 2 without the input count (8 zero bytes) after
  // the frame list. Its offset: the header, then the run fields in their order.
  std::size_t at =
      28 + (8 + c.run.scenario.size()) + 6 * 8 + (8 + c.run.checkpointEvery.size()) + 1 + 3 * 8 + 8;
  for (const auto& [t, file] : c.run.frames) at += 8 + 8 + file.size();
  ASSERT_EQ(v2.substr(at, 8), std::string(8, '\0'));
  std::string payload = v2.substr(28);
  payload.erase(at - 28, 8);
  // Format 4's fields and format 3's last one, the step controller's memory.
  payload.resize(payload.size() - formatFourBytes(c) - 8);
  const std::string v1 = withHeader(1, payload);
  const Checkpoint d = decodeCheckpoint(v1, "old.edc");
  EXPECT_FALSE(d.run.inputsRecorded);
  EXPECT_TRUE(d.run.inputs.empty());
  EXPECT_EQ(d.run.frames, c.run.frames);
  EXPECT_TRUE(sameBits(d.state.time, c.state.time));
  expectSameVecs(d.state.positions, c.state.positions);
}

// Format 3 (before removal and periodic axes) had no ids or image counts: read with none, and
// restored as every particle of the scenario with ids = indices and images 0.
TEST(CheckpointFile, FormatThreeIsReadWithIdsAsIndices) {
  const Checkpoint c = sampleCheckpoint();
  const std::string v4 = encodeCheckpoint(c);
  std::string payload = v4.substr(28);
  payload.resize(payload.size() - formatFourBytes(c));
  const Checkpoint d = decodeCheckpoint(withHeader(3, payload), "v3.edc");
  EXPECT_TRUE(d.state.ids.empty());
  EXPECT_TRUE(d.state.images.empty());
  EXPECT_EQ(d.run.lost, 0u);
  EXPECT_TRUE(d.run.lostIds.empty());
  EXPECT_TRUE(d.run.inputsRecorded);
  System sys = sampleSystem();
  sys.particles().image(0) = ImageCount{1, 1, 1}; // restore() sets them to 0
  VelocityVerlet vv(1e-5);
  restore(d.state, sys, vv);
  ASSERT_EQ(sys.particles().size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(sys.particles().id(i), i);
    EXPECT_EQ(sys.particles().image(i), (ImageCount{0, 0, 0}));
  }
  expectSameVecs({sys.particles().positions().begin(), sys.particles().positions().end()},
                 c.state.positions);
}

// Format 4 with fewer ids than positions is corrupt.
TEST(CheckpointFile, FormatFourIdCountMustMatch) {
  Checkpoint c = sampleCheckpoint();
  c.state.ids.pop_back();
  c.state.images.pop_back();
  expectRefused(encodeCheckpoint(c), {"2 particle ids", "for 3 particles"});
}

TEST(CheckpointFile, WriteAndReadBackNameTheFile) {
  std::string tmpl = (fs::temp_directory_path() / "electrodem_ckpt_XXXXXX").string();
  ASSERT_NE(::mkdtemp(tmpl.data()), nullptr);
  const fs::path dir = tmpl;
  const fs::path file = dir / "checkpoint_000000000020.edc";
  const Checkpoint c = sampleCheckpoint();
  writeCheckpoint(file, c);
  EXPECT_EQ(readCheckpoint(file).run.steps, c.run.steps);
  fs::resize_file(file, fs::file_size(file) - 10);
  try {
    readCheckpoint(file);
    ADD_FAILURE() << "accepted a truncated file";
  } catch (const CheckpointError& e) {
    EXPECT_NE(std::string(e.what()).find(file.string()), std::string::npos) << e.what();
  }
  EXPECT_THROW(readCheckpoint(dir / "missing.edc"), CheckpointError);
  fs::remove_all(dir);
}

// Format 5: only a run with a feed writes it (the others stay at 4, byte for byte);
// the next id, the added particles' data and the feeds' states come back.
TEST(CheckpointFile, FormatFiveCarriesFeedsAndAddedParticles) {
  Checkpoint c = sampleCheckpoint();
  EXPECT_EQ(static_cast<unsigned char>(encodeCheckpoint(c)[8]), 4u);
  ParticleSpec a;
  a.radius = 0.03;
  a.species = 0;
  a.charge = -1.5e-3;
  a.sign = -1;
  a.temperature = 310.0;
  a.mass = 0.25;
  c.state.added = {a};
  c.state.nextId = 7;
  c.feeds = {FeedState{.rng = 0x123456789abcdefull,
                       .remainder = {0.25, 0.75},
                       .requested = 11,
                       .inserted = 9,
                       .shortfall = 2,
                       .insertedBy = {5, 4}}};
  const std::string bytes = encodeCheckpoint(c);
  EXPECT_EQ(static_cast<unsigned char>(bytes[8]), 5u);
  const Checkpoint d = decodeCheckpoint(bytes, "ck.edc");
  EXPECT_EQ(d.state.nextId, 7u);
  ASSERT_EQ(d.state.added.size(), 1u);
  EXPECT_EQ(d.state.added[0].radius, 0.03);
  EXPECT_EQ(d.state.added[0].charge, -1.5e-3);
  EXPECT_EQ(d.state.added[0].sign, -1);
  EXPECT_EQ(d.state.added[0].temperature, 310.0);
  EXPECT_EQ(d.state.added[0].mass, 0.25);
  ASSERT_EQ(d.feeds.size(), 1u);
  EXPECT_EQ(d.feeds[0].rng, c.feeds[0].rng);
  EXPECT_EQ(d.feeds[0].remainder, c.feeds[0].remainder);
  EXPECT_EQ(d.feeds[0].requested, 11u);
  EXPECT_EQ(d.feeds[0].inserted, 9u);
  EXPECT_EQ(d.feeds[0].shortfall, 2u);
  EXPECT_EQ(d.feeds[0].insertedBy, c.feeds[0].insertedBy);
}

// Format 6: format 5 and the far-removed count, written only when
// the run removes far particles; without it the bytes stay those of format 5.
TEST(CheckpointFile, FormatSixCarriesTheFarRemovedCount) {
  Checkpoint c = sampleCheckpoint();
  c.feeds = {FeedState{.rng = 3, .remainder = {0.5}, .insertedBy = {0}}};
  const std::string five = encodeCheckpoint(c);
  EXPECT_EQ(static_cast<unsigned char>(five[8]), 5u);
  EXPECT_FALSE(decodeCheckpoint(five, "ck.edc").run.lostFar.has_value());
  c.run.lost = 9;
  c.run.lostFar = 4;
  const std::string six = encodeCheckpoint(c);
  EXPECT_EQ(static_cast<unsigned char>(six[8]), 6u);
  EXPECT_EQ(six.size(), five.size() + 8); // the count, one u64 after format 5's fields
  const Checkpoint d = decodeCheckpoint(six, "ck.edc");
  ASSERT_TRUE(d.run.lostFar.has_value());
  EXPECT_EQ(*d.run.lostFar, 4u);
  EXPECT_EQ(d.run.lost, 9u);
  ASSERT_EQ(d.feeds.size(), 1u);
  EXPECT_EQ(d.feeds[0].rng, 3u);
}

// Format 8 is format 7 without pieces and every particle's charge after it, written only when
// the state carries charges (a run whose charges evolve); a charge count that is not the
// particle count, or a charge that is not finite, is a corrupt file.
TEST(CheckpointFile, FormatEightCarriesTheCharges) {
  Checkpoint c = sampleCheckpoint();
  const std::size_t n = c.state.positions.size();
  ASSERT_GT(n, 0u);
  EXPECT_NE(static_cast<unsigned char>(encodeCheckpoint(c)[8]), 8u);
  for (std::size_t i = 0; i < n; ++i)
    c.state.charges.push_back(-1e-15 * static_cast<double>(i + 1));
  const std::string eight = encodeCheckpoint(c);
  EXPECT_EQ(static_cast<unsigned char>(eight[8]), 8u);
  const Checkpoint d = decodeCheckpoint(eight, "ck.edc");
  EXPECT_EQ(d.state.charges, c.state.charges);
  EXPECT_EQ(encodeCheckpoint(d), eight); // what was read is written back bit for bit
  const auto refusal = [&](const Checkpoint& bad) {
    try {
      decodeCheckpoint(encodeCheckpoint(bad), "ck.edc");
    } catch (const CheckpointError& e) {
      return std::string(e.what());
    }
    return std::string("no CheckpointError");
  };
  Checkpoint shorter = c;
  shorter.state.charges.pop_back();
  EXPECT_NE(refusal(shorter).find("charges for " + std::to_string(n) + " particles"),
            std::string::npos)
      << refusal(shorter);
  Checkpoint nan = c;
  nan.state.charges[0] = std::nan("");
  EXPECT_NE(refusal(nan).find("not finite"), std::string::npos) << refusal(nan);
}

// ------------------------------------------------------------ checkpoints in pieces

namespace {

/// The pieces of `s` with particle i in piece owner[i] (each pair in its lower particle's
/// piece), as the processes of a distributed run write them; `firstAdded`: the id from which
/// particles are a feed's (their data is Snapshot::added, in id order).
std::vector<SnapshotPiece> splitIntoPieces(const Snapshot& s, const std::vector<int>& owner,
                                           std::size_t count, std::uint64_t firstAdded) {
  std::vector<SnapshotPiece> out(count);
  const std::size_t n = s.ids.size();
  const std::size_t addedFrom = n - s.added.size();
  for (std::size_t i = 0; i < n; ++i) {
    SnapshotPiece& q = out[static_cast<std::size_t>(owner[i])];
    q.ids.push_back(s.ids[i]);
    q.positions.push_back(s.positions[i]);
    q.velocities.push_back(s.velocities[i]);
    q.angularVelocities.push_back(s.angularVelocities[i]);
    q.images.push_back(s.images[i]);
    q.contactReferences.push_back(s.contacts.reference[i]);
    if (s.nearField.reference.size() == n) q.nearReferences.push_back(s.nearField.reference[i]);
    if (s.integrator.force.size() == n) {
      q.forces.push_back(s.integrator.force[i]);
      q.moments.push_back(s.integrator.moment[i]);
    }
    if (s.ids[i] >= firstAdded) {
      q.addedIds.push_back(s.ids[i]);
      q.added.push_back(s.added[i - addedFrom]);
    }
  }
  for (const HistoryEntry& e : s.pairs) {
    const auto a = static_cast<std::size_t>(e.key >> 32), b = e.key & 0xffffffffu;
    out[static_cast<std::size_t>(owner[a])].pairs.push_back(
        {s.ids[a], s.ids[b], e.bonded, e.spring});
  }
  for (const HistoryEntry& e : s.walls) {
    const auto i = static_cast<std::size_t>(e.key >> 32);
    out[static_cast<std::size_t>(owner[i])].walls.push_back(
        {s.ids[i], static_cast<std::uint32_t>(e.key & 0xffffffffu), e.bonded, e.spring});
  }
  return out;
}

/// Writes c's state as pieces (owner as splitIntoPieces) and the checkpoint listing them into
/// dir; returns the checkpoint's file.
fs::path writeInPieces(const fs::path& dir, const Checkpoint& c, const std::vector<int>& owner,
                       std::size_t count, std::uint64_t firstAdded) {
  const std::string name = "checkpoint_000000000020.edc";
  Checkpoint head = c;
  head.state.positions.clear();
  head.state.velocities.clear();
  head.state.angularVelocities.clear();
  head.state.ids.clear();
  head.state.images.clear();
  head.state.added.clear();
  head.state.pairs.clear();
  head.state.walls.clear();
  head.state.contacts.reference.clear();
  head.state.nearField.reference.clear();
  head.state.integrator.force.clear();
  head.state.integrator.moment.clear();
  const std::vector<SnapshotPiece> pieces = splitIntoPieces(c.state, owner, count, firstAdded);
  for (std::size_t r = 0; r < count; ++r) {
    const std::string bytes = encodeCheckpointPiece(pieces[r]);
    const std::string file = checkpointPieceName(name, static_cast<int>(r));
    std::ofstream(dir / file, std::ios::binary) << bytes;
    head.pieces.push_back({file, bytes.size(), fnv1a64(bytes)});
  }
  writeCheckpoint(dir / name, head);
  return dir / name;
}

fs::path freshDir() {
  std::string tmpl = (fs::temp_directory_path() / "electrodem_pieces_XXXXXX").string();
  EXPECT_NE(::mkdtemp(tmpl.data()), nullptr);
  return tmpl;
}

void expectRefusedFile(const fs::path& file, std::initializer_list<std::string> parts) {
  try {
    readCheckpoint(file);
    ADD_FAILURE() << "accepted";
  } catch (const CheckpointError& e) {
    for (const auto& p : parts)
      EXPECT_NE(std::string(e.what()).find(p), std::string::npos) << e.what();
  }
}

} // namespace

// A checkpoint in pieces (each process's particles in its own file) reads back as the state
// one file holds: the same bytes once encoded, whichever particles each piece holds, with
// empty pieces, a bond, a wall contact, the integrator's caches and a fed particle. A piece
// changed, missing or held twice is refused, naming the file.
TEST(CheckpointFile, PiecesMergeIntoTheWholeState) {
  Checkpoint c = sampleCheckpoint();
  ASSERT_GT(c.state.pairs.size(), 0u);
  ASSERT_GT(c.state.walls.size(), 0u);
  ASSERT_EQ(c.state.integrator.force.size(), 3u);
  ParticleSpec fed; // particle 2 as if a feed had added it
  fed.radius = 0.05;
  fed.mass = 0.5;
  fed.charge = 2e-3;
  c.state.added = {fed};
  c.state.nextId = 3;
  c.feeds = {FeedState{.rng = 5, .remainder = {0.5}, .insertedBy = {1}}};
  const std::string whole = encodeCheckpoint(c);
  const fs::path dir = freshDir();
  for (const auto& [owner, count] : {std::pair{std::vector<int>{0, 1, 0}, std::size_t{2}},
                                     std::pair{std::vector<int>{1, 0, 1}, std::size_t{2}},
                                     std::pair{std::vector<int>{2, 2, 2}, std::size_t{3}},
                                     std::pair{std::vector<int>{0, 1, 2}, std::size_t{4}}}) {
    const fs::path file = writeInPieces(dir, c, owner, count, 2);
    const Checkpoint d = readCheckpoint(file);
    EXPECT_TRUE(d.pieces.empty()); // merged into the state
    EXPECT_TRUE(encodeCheckpoint(d) == whole) << count << " pieces: another state";
  }
  const fs::path file = writeInPieces(dir, c, {0, 1, 0}, 2, 2);
  EXPECT_EQ(static_cast<unsigned char>(encodeCheckpoint(readCheckpoint(file))[8]), 5u);
  const fs::path piece = dir / checkpointPieceName(file.filename().string(), 1);
  {
    std::fstream f(piece, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(40);
    f.put('\x7f');
  }
  expectRefusedFile(file, {piece.string(), "is not the one it was written with"});
  fs::remove(piece);
  expectRefusedFile(file, {piece.string(), "cannot open"});
  // Both pieces list piece 0: its particles twice.
  Checkpoint twice = decodeCheckpoint(
      [&] {
        std::ifstream in(file, std::ios::binary);
        return std::string(std::istreambuf_iterator<char>(in), {});
      }(),
      "main");
  twice.pieces[1] = twice.pieces[0];
  writeCheckpoint(file, twice);
  expectRefusedFile(file, {file.string(), "do not fit together", "held by one piece once"});
  fs::remove_all(dir);
}

TEST(CheckpointFile, APieceRefusesCorruptBytes) {
  SnapshotPiece q;
  q.ids = {4};
  q.positions = q.velocities = q.angularVelocities = q.contactReferences = {Vec3{1.0, 2.0, 3.0}};
  q.images = {ImageCount{}};
  const std::string bytes = encodeCheckpointPiece(q);
  EXPECT_EQ(decodeCheckpointPiece(bytes, "p").ids, q.ids);
  std::string bad = bytes;
  bad.back() = static_cast<char>(bad.back() ^ 1);
  EXPECT_THROW(decodeCheckpointPiece(bad, "p"), CheckpointError);
  EXPECT_THROW(decodeCheckpointPiece(encodeCheckpoint(sampleCheckpoint()), "p"), CheckpointError);
  EXPECT_THROW(decodeCheckpoint(bytes, "p"), CheckpointError); // a piece is no checkpoint
}
