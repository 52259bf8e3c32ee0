#include "electrodem/io/checkpoint.hpp"

#include "electrodem/io/output.hpp"

#include <algorithm>
#include <bit>
#include <cstring>
#include <fstream>
#include <sstream>

namespace electrodem {

namespace fs = std::filesystem;

namespace {

constexpr char kMagic[8] = {'E', 'D', 'E', 'M', 'C', 'K', 'P', 'T'};
constexpr std::size_t kHeaderBytes = 8 + 4 + 8 + 8; // magic, version, payload length, checksum

// Little-endian encoding, whatever the host.
class Writer {
public:
  void u8(std::uint8_t v) { out_ += static_cast<char>(v); }
  void u32(std::uint32_t v) {
    for (int b = 0; b < 4; ++b) out_ += static_cast<char>((v >> (8 * b)) & 0xffu);
  }
  void u64(std::uint64_t v) {
    for (int b = 0; b < 8; ++b) out_ += static_cast<char>((v >> (8 * b)) & 0xffu);
  }
  void i64(std::int64_t v) { u64(static_cast<std::uint64_t>(v)); }
  void f64(double v) { u64(std::bit_cast<std::uint64_t>(v)); }
  void vec(const Vec3& v) {
    f64(v.x);
    f64(v.y);
    f64(v.z);
  }
  void str(std::string_view s) {
    u64(s.size());
    out_.append(s);
  }
  void vecs(const std::vector<Vec3>& v) {
    u64(v.size());
    for (const Vec3& x : v) vec(x);
  }
  void history(const std::vector<HistoryEntry>& h) {
    u64(h.size());
    for (const HistoryEntry& e : h) {
      u64(e.key);
      u8(e.bonded ? 1 : 0);
      vec(e.spring);
    }
  }
  void list(const NeighborListState& l) {
    f64(l.skin);
    vecs(l.reference);
  }
  void u64s(const std::vector<std::uint64_t>& v) {
    u64(v.size());
    for (const std::uint64_t x : v) u64(x);
  }
  void images(const std::vector<ImageCount>& v) {
    u64(v.size());
    for (const ImageCount& c : v)
      for (const std::int32_t x : c) u32(static_cast<std::uint32_t>(x));
  }
  std::string& bytes() { return out_; }

private:
  std::string out_;
};

class Reader {
public:
  Reader(std::string_view in, const std::string& name) : in_(in), name_(name) {}
  std::uint8_t u8() { return static_cast<std::uint8_t>(take(1)[0]); }
  std::uint32_t u32() {
    const std::string_view b = take(4);
    std::uint32_t v = 0;
    for (int i = 3; i >= 0; --i)
      v = (v << 8) | static_cast<std::uint8_t>(b[static_cast<std::size_t>(i)]);
    return v;
  }
  std::uint64_t u64() {
    const std::string_view b = take(8);
    std::uint64_t v = 0;
    for (int i = 7; i >= 0; --i)
      v = (v << 8) | static_cast<std::uint8_t>(b[static_cast<std::size_t>(i)]);
    return v;
  }
  std::int64_t i64() { return static_cast<std::int64_t>(u64()); }
  double f64() { return std::bit_cast<double>(u64()); }
  bool flag() {
    const std::uint8_t v = u8();
    if (v > 1) fail("a flag byte is " + std::to_string(v) + ", not 0 or 1");
    return v == 1;
  }
  Vec3 vec() {
    const double x = f64(), y = f64(), z = f64();
    return {x, y, z};
  }
  std::size_t count(std::size_t bytesEach) {
    const std::uint64_t n = u64();
    if (n > (in_.size() - pos_) / bytesEach)
      fail("a count of " + std::to_string(n) + " entries runs past the end of the payload");
    return static_cast<std::size_t>(n);
  }
  std::string str() { return std::string(take(count(1))); }
  std::vector<Vec3> vecs() {
    std::vector<Vec3> v(count(24));
    for (Vec3& x : v) x = vec();
    return v;
  }
  std::vector<HistoryEntry> history() {
    std::vector<HistoryEntry> h(count(33));
    for (HistoryEntry& e : h) {
      e.key = u64();
      e.bonded = flag();
      e.spring = vec();
    }
    return h;
  }
  NeighborListState list() {
    NeighborListState l;
    l.skin = f64();
    l.reference = vecs();
    return l;
  }
  std::vector<std::uint64_t> u64s() {
    std::vector<std::uint64_t> v(count(8));
    for (std::uint64_t& x : v) x = u64();
    return v;
  }
  std::vector<ImageCount> images() {
    std::vector<ImageCount> v(count(12));
    for (ImageCount& c : v)
      for (std::int32_t& x : c) x = static_cast<std::int32_t>(u32());
    return v;
  }
  void skip(std::size_t n) { take(n); }
  bool atEnd() const { return pos_ == in_.size(); }
  [[noreturn]] void fail(const std::string& what) const {
    throw CheckpointError("checkpoint " + name_ + ": " + what);
  }

private:
  std::string_view take(std::size_t n) {
    if (n > in_.size() - pos_) fail("payload ends early (corrupt file)");
    const std::string_view b = in_.substr(pos_, n);
    pos_ += n;
    return b;
  }
  std::string_view in_;
  std::size_t pos_ = 0;
  const std::string& name_;
};

} // namespace

std::uint64_t fnv1a64(std::string_view bytes) {
  std::uint64_t h = 0xcbf29ce484222325ull;
  for (const char c : bytes) {
    h ^= static_cast<std::uint8_t>(c);
    h *= 0x100000001b3ull;
  }
  return h;
}

std::string encodeCheckpoint(const Checkpoint& c) {
  Writer p;
  const RunProgress& r = c.run;
  p.str(r.scenario);
  p.u64(r.scenarioHash);
  p.i64(r.startUnixSeconds);
  p.f64(r.wallSeconds);
  p.u64(r.steps);
  p.u64(r.restarts);
  p.u64(r.seriesEvery);
  p.str(r.checkpointEvery);
  p.u8(r.warnedEps ? 1 : 0);
  p.u64(r.seriesBytes);
  p.u64(r.seriesRows);
  p.u64(r.seriesHash);
  p.u64(r.frames.size());
  for (const auto& [t, file] : r.frames) {
    p.f64(t);
    p.str(file);
  }
  p.u64(r.inputs.size());
  for (const InputRecord& in : r.inputs) {
    p.str(in.role);
    p.str(in.path);
    p.u64(in.bytes);
    p.u64(in.hash);
  }
  const Snapshot& s = c.state;
  p.f64(s.time);
  p.vecs(s.positions);
  p.vecs(s.velocities);
  p.vecs(s.angularVelocities);
  p.history(s.pairs);
  p.history(s.walls);
  p.list(s.contacts);
  p.list(s.nearField);
  p.f64(s.integrator.dt);
  p.f64(s.integrator.forceDt);
  p.vecs(s.integrator.force);
  p.vecs(s.integrator.moment);
  p.f64(s.integrator.controllerMemory); // version 3
  p.u64s(s.ids);                        // version 4
  p.images(s.images);
  p.u64(r.lost);
  p.u64s(r.lostIds);
  const bool far = r.lostFar.has_value();
  const bool feeds = far || !c.feeds.empty() || !s.added.empty();
  if (feeds) { // version 5
    p.u64(s.nextId);
    p.u64(s.added.size());
    for (const ParticleSpec& a : s.added) {
      p.f64(a.radius);
      p.u32(a.species);
      p.f64(a.charge);
      p.u8(a.sign > 0 ? 1 : 0);
      p.f64(a.temperature);
      p.f64(a.mass);
    }
    p.u64(c.feeds.size());
    for (const FeedState& f : c.feeds) {
      p.u64(f.rng);
      p.u64(f.remainder.size());
      for (const double x : f.remainder) p.f64(x);
      p.u64(f.requested);
      p.u64(f.inserted);
      p.u64(f.shortfall);
      p.u64s(f.insertedBy);
    }
  }
  if (far) p.u64(*r.lostFar); // version 6

  Writer h;
  h.bytes().append(kMagic, sizeof kMagic);
  h.u32(far ? 6u : feeds ? 5u : 4u);
  h.u64(p.bytes().size());
  h.u64(fnv1a64(p.bytes()));
  return h.bytes() + p.bytes();
}

Checkpoint decodeCheckpoint(std::string_view bytes, const std::string& name) {
  Reader hr(bytes, name);
  const std::size_t prefix = std::min(bytes.size(), sizeof kMagic);
  if (prefix > 0 && std::memcmp(bytes.data(), kMagic, prefix) != 0)
    hr.fail("not an electrodem checkpoint (wrong magic number; expected \"EDEMCKPT\")");
  if (bytes.size() < kHeaderBytes)
    hr.fail("truncated: " + std::to_string(bytes.size()) + " bytes, shorter than the " +
            std::to_string(kHeaderBytes) + "-byte header");
  hr.skip(sizeof kMagic);
  const std::uint32_t version = hr.u32();
  if (version < 1 || version > kCheckpointVersion)
    hr.fail("format version " + std::to_string(version) + "; this electrodem reads versions 1 to " +
            std::to_string(kCheckpointVersion));
  const std::uint64_t length = hr.u64();
  const std::uint64_t checksum = hr.u64();
  const std::uint64_t have = bytes.size() - kHeaderBytes;
  if (have < length)
    hr.fail("truncated: the header announces " + std::to_string(length) +
            " payload bytes, the file holds " + std::to_string(have));
  if (have > length)
    hr.fail(std::to_string(have - length) + " unexpected bytes after the payload (corrupt file)");
  const std::string_view payload = bytes.substr(kHeaderBytes);
  if (fnv1a64(payload) != checksum) hr.fail("checksum mismatch (corrupt file)");

  Reader p(payload, name);
  Checkpoint c;
  RunProgress& r = c.run;
  r.scenario = p.str();
  r.scenarioHash = p.u64();
  r.startUnixSeconds = p.i64();
  r.wallSeconds = p.f64();
  r.steps = p.u64();
  r.restarts = p.u64();
  r.seriesEvery = p.u64();
  r.checkpointEvery = p.str();
  r.warnedEps = p.flag();
  r.seriesBytes = p.u64();
  r.seriesRows = p.u64();
  r.seriesHash = p.u64();
  r.frames.resize(p.count(16));
  for (auto& [t, file] : r.frames) {
    t = p.f64();
    file = p.str();
  }
  r.inputsRecorded = version >= 2;
  if (r.inputsRecorded) {
    r.inputs.resize(p.count(32)); // two string lengths and two u64 at least
    for (InputRecord& in : r.inputs) {
      in.role = p.str();
      in.path = p.str();
      in.bytes = p.u64();
      in.hash = p.u64();
    }
  }
  Snapshot& s = c.state;
  s.time = p.f64();
  s.positions = p.vecs();
  s.velocities = p.vecs();
  s.angularVelocities = p.vecs();
  s.pairs = p.history();
  s.walls = p.history();
  s.contacts = p.list();
  s.nearField = p.list();
  s.integrator.dt = p.f64();
  s.integrator.forceDt = p.f64();
  s.integrator.force = p.vecs();
  s.integrator.moment = p.vecs();
  // Version 3 adds the step controller's memory (the PI rule's last error estimate); older
  // checkpoints come from runs with (C.5), which keeps none.
  if (version >= 3) s.integrator.controllerMemory = p.f64();
  // Version 4 adds the particle ids and image counts (before: every particle of the scenario,
  // ids = indices, images 0: restore() takes idsRecorded = false so) and the lost particles.
  s.idsRecorded = version >= 4;
  if (version >= 4) {
    s.ids = p.u64s();
    s.images = p.images();
    if (s.images.size() != s.ids.size() || s.ids.size() != s.positions.size())
      p.fail("holds " + std::to_string(s.ids.size()) + " particle ids and " +
             std::to_string(s.images.size()) + " image counts for " +
             std::to_string(s.positions.size()) + " particles (corrupt file)");
    r.lost = p.u64();
    r.lostIds = p.u64s();
  }
  if (version >= 5) {
    s.nextId = p.u64();
    s.added.resize(p.count(37));
    for (ParticleSpec& a : s.added) {
      a.radius = p.f64();
      a.species = p.u32();
      a.charge = p.f64();
      a.sign = p.flag() ? 1 : -1;
      a.temperature = p.f64();
      a.mass = p.f64();
    }
    c.feeds.resize(p.count(48));
    for (FeedState& f : c.feeds) {
      f.rng = p.u64();
      f.remainder.resize(p.count(8));
      for (double& x : f.remainder) x = p.f64();
      f.requested = p.u64();
      f.inserted = p.u64();
      f.shortfall = p.u64();
      f.insertedBy = p.u64s();
    }
    if (s.added.size() > s.ids.size())
      p.fail("holds " + std::to_string(s.added.size()) + " added particles for " +
             std::to_string(s.ids.size()) + " particles (corrupt file)");
  }
  if (version >= 6) r.lostFar = p.u64();
  if (!p.atEnd()) p.fail("unexpected bytes after the last field (corrupt file)");
  return c;
}

void writeCheckpoint(const fs::path& path, const Checkpoint& c) {
  writeFileAtomically(path, encodeCheckpoint(c));
}

Checkpoint readCheckpoint(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw CheckpointError("checkpoint " + path.string() + ": cannot open for reading");
  std::ostringstream buf;
  buf << in.rdbuf();
  if (in.bad()) throw CheckpointError("checkpoint " + path.string() + ": read error");
  return decodeCheckpoint(buf.str(), path.string());
}

} // namespace electrodem
