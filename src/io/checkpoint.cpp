#include "electrodem/io/checkpoint.hpp"

#include "electrodem/io/output.hpp"

#include <algorithm>
#include <bit>
#include <charconv>
#include <cmath>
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
  /// Fed particles' data (Snapshot::added): radius, species, charge, sign (1: +1), temperature,
  /// mass.
  void added(const std::vector<ParticleSpec>& v) {
    u64(v.size());
    for (const ParticleSpec& a : v) {
      f64(a.radius);
      u32(a.species);
      f64(a.charge);
      u8(a.sign > 0 ? 1 : 0);
      f64(a.temperature);
      f64(a.mass);
    }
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
  std::vector<ParticleSpec> added() {
    std::vector<ParticleSpec> v(count(37));
    for (ParticleSpec& a : v) {
      a.radius = f64();
      a.species = u32();
      a.charge = f64();
      a.sign = flag() ? 1 : -1;
      a.temperature = f64();
      a.mass = f64();
    }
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

constexpr char kPieceMagic[8] = {'E', 'D', 'E', 'M', 'C', 'K', 'P', 'C'};
constexpr std::uint32_t kPieceVersion = 1;

// The header (magic, version, payload length, checksum) and the payload.
std::string framed(const char (&magic)[8], std::uint32_t version, const std::string& payload) {
  Writer h;
  h.bytes().append(magic, sizeof magic);
  h.u32(version);
  h.u64(payload.size());
  h.u64(fnv1a64(payload));
  return h.bytes() + payload;
}

// The payload of framed bytes and their version, checked against `magic` and versions 1 to
// `newest`; throws CheckpointError naming `name`.
std::pair<std::uint32_t, std::string_view> unframed(std::string_view bytes, const std::string& name,
                                                    const char (&magic)[8], const char* what,
                                                    std::uint32_t newest) {
  Reader hr(bytes, name);
  const std::size_t prefix = std::min(bytes.size(), sizeof magic);
  if (prefix > 0 && std::memcmp(bytes.data(), magic, prefix) != 0)
    hr.fail(std::string("not an electrodem ") + what + " (wrong magic number; expected \"" +
            std::string(magic, sizeof magic) + "\")");
  if (bytes.size() < kHeaderBytes)
    hr.fail("truncated: " + std::to_string(bytes.size()) + " bytes, shorter than the " +
            std::to_string(kHeaderBytes) + "-byte header");
  hr.skip(sizeof magic);
  const std::uint32_t version = hr.u32();
  if (version < 1 || version > newest)
    hr.fail("format version " + std::to_string(version) + "; this electrodem reads versions 1 to " +
            std::to_string(newest));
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
  return {version, payload};
}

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
  const bool charges = !s.charges.empty();
  const bool pieces = charges || !c.pieces.empty();
  const bool feeds = pieces || far || !c.feeds.empty() || !s.added.empty();
  if (feeds) { // version 5
    p.u64(s.nextId);
    p.added(s.added);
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
  if (pieces) { // version 7
    p.u8(far ? 1 : 0);
    if (far) p.u64(*r.lostFar);
    p.u64(c.pieces.size());
    for (const CheckpointPiece& q : c.pieces) {
      p.str(q.file);
      p.u64(q.bytes);
      p.u64(q.hash);
    }
  } else if (far) {
    p.u64(*r.lostFar); // version 6
  }
  if (charges) { // version 8
    p.u64(s.charges.size());
    for (const double q : s.charges) p.f64(q);
  }
  return framed(kMagic, charges ? 8u : pieces ? 7u : far ? 6u : feeds ? 5u : 4u, p.bytes());
}

Checkpoint decodeCheckpoint(std::string_view bytes, const std::string& name) {
  const auto [version, payload] = unframed(bytes, name, kMagic, "checkpoint", kCheckpointVersion);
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
    s.added = p.added();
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
  if (version == 6) r.lostFar = p.u64();
  if (version >= 7) {
    if (p.flag()) r.lostFar = p.u64();
    c.pieces.resize(p.count(24));
    for (CheckpointPiece& q : c.pieces) {
      q.file = p.str();
      q.bytes = p.u64();
      q.hash = p.u64();
      // A name, not a path: a piece lies beside its checkpoint.
      if (q.file.empty() || q.file.find('/') != std::string::npos || q.file == "." ||
          q.file == "..")
        p.fail("a piece's file name \"" + q.file + "\" is not a plain file name (corrupt file)");
    }
    if (!c.pieces.empty() && !s.positions.empty())
      p.fail("holds particles besides its " + std::to_string(c.pieces.size()) +
             " pieces (corrupt file)");
  }
  if (version >= 8) {
    s.charges.resize(p.count(8));
    for (double& q : s.charges) q = p.f64();
    if (s.charges.size() != s.positions.size())
      p.fail("holds " + std::to_string(s.charges.size()) + " charges for " +
             std::to_string(s.positions.size()) + " particles (corrupt file)");
    for (const double q : s.charges)
      if (!std::isfinite(q)) p.fail("holds a charge that is not finite (corrupt file)");
  }
  if (!p.atEnd()) p.fail("unexpected bytes after the last field (corrupt file)");
  return c;
}

void writeCheckpoint(const fs::path& path, const Checkpoint& c) {
  writeFileAtomically(path, encodeCheckpoint(c));
}

namespace {

std::string readBytes(const fs::path& path, const char* what) {
  std::ifstream in(path, std::ios::binary);
  if (!in)
    throw CheckpointError(std::string(what) + " " + path.string() + ": cannot open for reading");
  std::ostringstream buf;
  buf << in.rdbuf();
  if (in.bad()) throw CheckpointError(std::string(what) + " " + path.string() + ": read error");
  return buf.str();
}

} // namespace

Checkpoint readCheckpoint(const fs::path& path) {
  Checkpoint c = decodeCheckpoint(readBytes(path, "checkpoint"), path.string());
  if (c.pieces.empty()) return c;
  std::vector<SnapshotPiece> pieces;
  for (const CheckpointPiece& q : c.pieces) {
    const fs::path file = path.parent_path() / q.file;
    const std::string bytes = readBytes(file, "checkpoint piece");
    if (bytes.size() != q.bytes || fnv1a64(bytes) != q.hash)
      throw CheckpointError("checkpoint " + path.string() + ": its piece " + file.string() +
                            " is not the one it was written with (" + std::to_string(bytes.size()) +
                            " bytes, the checkpoint records " + std::to_string(q.bytes) +
                            (bytes.size() == q.bytes ? "; hash differs" : "") + ")");
    pieces.push_back(decodeCheckpointPiece(bytes, file.string()));
  }
  try {
    c.state = mergePieces(std::move(c.state), pieces);
    c.pieces.clear(); // a checkpoint of the whole state now
  } catch (const InvalidArgument& e) {
    throw CheckpointError("checkpoint " + path.string() +
                          ": its pieces do not fit together: " + e.what());
  }
  return c;
}

namespace {
constexpr std::string_view kPieceInfix = ".piece-";
}

std::string checkpointPieceName(const std::string& checkpointName, int rank) {
  return checkpointName + std::string(kPieceInfix) + std::to_string(rank);
}

std::optional<std::size_t> checkpointPieceRank(std::string_view checkpointName,
                                               std::string_view fileName) {
  const std::size_t head = checkpointName.size() + kPieceInfix.size();
  if (!fileName.starts_with(checkpointName) || fileName.size() <= head ||
      fileName.substr(checkpointName.size(), kPieceInfix.size()) != kPieceInfix)
    return std::nullopt;
  std::size_t rank = 0;
  const auto [end, ec] =
      std::from_chars(fileName.data() + head, fileName.data() + fileName.size(), rank);
  if (ec != std::errc() || end != fileName.data() + fileName.size()) return std::nullopt;
  return rank;
}

std::string encodeCheckpointPiece(const SnapshotPiece& q) {
  Writer p;
  p.u64s(q.ids);
  p.vecs(q.positions);
  p.vecs(q.velocities);
  p.vecs(q.angularVelocities);
  p.images(q.images);
  p.vecs(q.contactReferences);
  p.vecs(q.nearReferences);
  p.vecs(q.forces);
  p.vecs(q.moments);
  p.u64s(q.addedIds);
  p.added(q.added); // as a checkpoint's added particles
  p.u64(q.pairs.size());
  for (const SnapshotPiece::Pair& e : q.pairs) {
    p.u64(e.lowId);
    p.u64(e.highId);
    p.u8(e.bonded ? 1 : 0);
    p.vec(e.spring);
  }
  p.u64(q.walls.size());
  for (const SnapshotPiece::WallEntry& w : q.walls) {
    p.u64(w.id);
    p.u32(w.lowKey);
    p.u8(w.bonded ? 1 : 0);
    p.vec(w.spring);
  }
  return framed(kPieceMagic, kPieceVersion, p.bytes());
}

SnapshotPiece decodeCheckpointPiece(std::string_view bytes, const std::string& name) {
  const std::string_view payload =
      unframed(bytes, name, kPieceMagic, "checkpoint piece", kPieceVersion).second;
  Reader p(payload, name);
  SnapshotPiece q;
  q.ids = p.u64s();
  q.positions = p.vecs();
  q.velocities = p.vecs();
  q.angularVelocities = p.vecs();
  q.images = p.images();
  q.contactReferences = p.vecs();
  q.nearReferences = p.vecs();
  q.forces = p.vecs();
  q.moments = p.vecs();
  q.addedIds = p.u64s();
  q.added = p.added();
  q.pairs.resize(p.count(41));
  for (SnapshotPiece::Pair& e : q.pairs) {
    e.lowId = p.u64();
    e.highId = p.u64();
    e.bonded = p.flag();
    e.spring = p.vec();
  }
  q.walls.resize(p.count(37));
  for (SnapshotPiece::WallEntry& w : q.walls) {
    w.id = p.u64();
    w.lowKey = p.u32();
    w.bonded = p.flag();
    w.spring = p.vec();
  }
  if (!p.atEnd()) p.fail("unexpected bytes after the last field (corrupt file)");
  return q;
}

} // namespace electrodem
