#pragma once
// Checkpoint files: the snapshot of the core plus the command line's output state,
// in a versioned binary format with a checksum. Format: docs/checkpoint.md.
#include "electrodem/core/error.hpp"
#include "electrodem/sim/feed.hpp"
#include "electrodem/sim/snapshot.hpp"

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace electrodem {

/// A checkpoint that cannot be used (unreadable, truncated, corrupt, another format version,
/// another scenario). The message names the file and what is wrong. Bad input: exit 2.
class CheckpointError : public InvalidArgument {
public:
  using InvalidArgument::InvalidArgument;
};

/// 64-bit FNV-1a of bytes.
std::uint64_t fnv1a64(std::string_view bytes);

/// A file the scenario read (particles.csv), as it was read when the run started: a resume
/// reads the file again and compares (the resolved scenario holds only its path).
struct InputRecord {
  std::string role;        ///< the key that named it, e.g. "particles.csv"
  std::string path;        ///< as used (absolute for particles.csv)
  std::uint64_t bytes = 0; ///< its length
  std::uint64_t hash = 0;  ///< fnv1a64 of its content
  bool operator==(const InputRecord&) const = default;
};

/// The output state of a run (what the command line needs to continue its files).
struct RunProgress {
  std::string scenario;           ///< scenario as given on the first command line
  std::uint64_t scenarioHash = 0; ///< fnv1a64 of scenario.resolved.toml's text
  std::int64_t startUnixSeconds = 0;
  double wallSeconds = 0.0; ///< wall time of the run so far, over all its parts
  std::uint64_t steps = 0, restarts = 0;
  std::uint64_t seriesEvery = 1; ///< --series-every
  std::string checkpointEvery;   ///< --checkpoint-every as given ("" when none)
  bool warnedEps = false;
  std::uint64_t seriesBytes = 0; ///< length of timeseries.csv at the checkpoint
  std::uint64_t seriesRows = 0;
  std::uint64_t seriesHash = 0;                       ///< fnv1a64 of those bytes
  std::vector<std::pair<double, std::string>> frames; ///< (time, file) written so far
  std::vector<InputRecord> inputs; ///< every file the scenario read (format 2 and later)
  bool inputsRecorded = true;      ///< false for a format-1 checkpoint (no input digests)
  /// [domain] on_exit = "remove" (format 4; 0 and none before): particles removed so far and
  /// the ids of the first ones (at most kLostIdsKept of sim/domain.hpp).
  std::uint64_t lost = 0;
  std::vector<std::uint64_t> lostIds;
  /// [domain] far_distance (format 6): of the lost, those removed far from the print; none:
  /// the run removes nothing far (every earlier format).
  std::optional<std::uint64_t> lostFar;
};

/// A piece of a checkpoint that every process of a distributed run wrote (format 7,
/// docs/checkpoint.md "Checkpoints in pieces"): its file, in the checkpoint's folder, with
/// its length and FNV-1a hash.
struct CheckpointPiece {
  std::string file;
  std::uint64_t bytes = 0, hash = 0;
  bool operator==(const CheckpointPiece&) const = default;
};

struct Checkpoint {
  RunProgress run;
  Snapshot state;
  std::vector<FeedState> feeds; ///< one per [[feed]] (format 5)
  /// Format 7: the state's particles are in these pieces, one per process in rank order;
  /// readCheckpoint() merges them into state and leaves this empty (decodeCheckpoint()
  /// leaves state without them).
  std::vector<CheckpointPiece> pieces;
};

/// The format written. Version 2 adds the input files' digests after the frames;
/// version 3 the step controller's memory; version 4 the particle ids and image
/// counts and the lost count and ids. Versions 1 to 3 are still read (inputsRecorded false
/// for 1; ids = indices, images 0, nothing lost for 1 to 3). Version 5 adds the
/// next particle id, the added particles' data (Snapshot::added) and the feeds' states; it
/// is written only for a run with [[feed]] (or added particles), every other run still
/// writes version 4, byte for byte as before. Version 6 is version
/// 5 and the far-removed count after it, written only when RunProgress::lostFar is set.
/// Version 7 is version 5, the far-removed count when there is one, and the pieces
/// (Checkpoint::pieces), written only for a checkpoint in pieces. Version 8 is version 7 (no
/// piece) and every particle's charge (Snapshot::charges), written only for a run whose
/// charges evolve.
inline constexpr std::uint32_t kCheckpointVersion = 8;

/// The file content: header (magic, version, payload length, checksum) and payload.
std::string encodeCheckpoint(const Checkpoint& c);
/// Decodes file content; throws CheckpointError naming `name` and the problem.
Checkpoint decodeCheckpoint(std::string_view bytes, const std::string& name);

/// Writes atomically (writeFileAtomically).
void writeCheckpoint(const std::filesystem::path& path, const Checkpoint& c);
/// Reads and decodes; with pieces, reads each from the checkpoint's folder, checks its length
/// and hash against the checkpoint's record and merges them into state (mergePieces). Throws
/// CheckpointError naming the file and the problem (a piece missing, changed or corrupt).
Checkpoint readCheckpoint(const std::filesystem::path& path);

/// The file name of process `rank`'s piece of the checkpoint file `checkpointName`:
/// "<checkpointName>.piece-<rank>".
std::string checkpointPieceName(const std::string& checkpointName, int rank);
/// The rank R of a file named "<checkpointName>.piece-<R>" (checkpointPieceName()); nothing
/// for any other name.
std::optional<std::size_t> checkpointPieceRank(std::string_view checkpointName,
                                               std::string_view fileName);
/// A piece's file content: header (magic "EDEMCKPC", version 1, payload length, checksum)
/// and the piece (little-endian, as the checkpoint).
std::string encodeCheckpointPiece(const SnapshotPiece& piece);
/// Decodes a piece's file content; throws CheckpointError naming `name` and the problem.
SnapshotPiece decodeCheckpointPiece(std::string_view bytes, const std::string& name);

} // namespace electrodem
