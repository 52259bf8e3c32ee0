#pragma once
// A run's saved outputs read back (`electrodem analyze`, docs/analysis.md): final.csv, the VTP
// frames, frames.pvd and run.json, each exactly as `electrodem run` writes it (io/output.hpp).
// A file that is cut, padded, or whose declared sizes and counts disagree with what it holds
// (or with the run's record) is refused with InvalidArgument naming the file, the line or the
// array, and what is wrong. No size a file declares is allocated before it is checked against
// the size the file has.
#include "electrodem/state/particles.hpp"
#include "electrodem/state/species.hpp"

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace electrodem::io {

/// A saved state read back: the particles (ids from 0 in file order, image counts 0) and the
/// time the file states, if it states one.
struct SavedState {
  ParticleStore particles;
  std::optional<double> time;
};

/// What run.json records that the run's other files are checked against.
struct RunRecord {
  double simulatedTime = 0.0; ///< "simulated_time_s"
  /// The particles of the final state (final.csv's rows): the "deposit" object's deposited +
  /// in_flight. None when run.json has no "deposit" (a run that stopped on an output error).
  std::optional<std::uint64_t> particles;
};

/// run.json's text (runJson): a whole object (from '{' to its closing '}') with a finite
/// "simulated_time_s" >= 0 and, if it has a "deposit" object, its "deposited" and "in_flight"
/// counts.
RunRecord parseRunRecord(std::string_view text, std::string_view fileName);

/// The most bytes finalCsv writes for n particles (every cell at its longest): a larger file
/// is not that final.csv, and is refused before it is read.
std::uint64_t maxFinalCsvBytes(std::uint64_t n);

/// final.csv's text (finalCsv): its header (id,species,radius,x,y,z,vx,vy,vz,wx,wy,wz, with
/// ix,iy,iz or without, then with charge or without), then one row per particle of one cell per
/// column, each row ending in a newline (a file cut inside a row is refused), ids strictly
/// increasing, the species an index below species.size(), every number finite; exactly expectedRows
/// rows when given (the run's particle count). The particles get `temperature` and the charge
/// column's charges (0 without it); the image counts are not kept (analysis finds pairs across
/// periodic faces by minimum image).
ParticleStore parseFinalCsv(std::string_view text, std::string_view fileName,
                            const SpeciesTable& species, double temperature,
                            std::optional<std::uint64_t> expectedRows);

/// A frame's first bytes hold its Piece tag (vtpFrame writes it after the field data: a few
/// hundred bytes and some 4 per character of the species' names).
inline constexpr std::size_t kVtpHeadBytes = 1 << 20;

/// The NumberOfPoints a frame declares in its Piece tag (within the first kVtpHeadBytes of
/// head), equal to its NumberOfVerts, checked against the file's size fileBytes: every
/// point takes at least 32 bytes of a frame (17 numbers and their separators) and at most
/// 640 (21 numbers of at most 24 characters, the optional id and image included; appended
/// binary takes 120 to 187) beyond 8 KiB of tags and what precedes the Piece tag. A declared
/// 1e12 or a frame padded to 200 MB is refused here, before the rest is read.
std::uint64_t vtpDeclaredPoints(std::string_view head, std::uint64_t fileBytes,
                                std::string_view fileName);

/// A frame's text (vtpFrame, any FrameFields::format): the Piece tag as vtpDeclaredPoints
/// takes it; every DataArray named once, with NumberOfComponents values per point
/// (TimeValue: one), all finite, either ascii or appended (a self-closed tag with a type
/// and an offset into <AppendedData encoding="raw"|"base64">, whose block's UInt64 header
/// must be the size the counts give, checked against the appended data's size before it is
/// decoded); radius, species (integer indices below species.size()), velocity,
/// angular_velocity and Points present; species_names, when there, the scenario's species
/// in order (a frame of another scenario's run is refused); nothing after </VTKFile> but
/// blanks.
SavedState parseVtpFrame(std::string_view text, std::string_view fileName,
                         const SpeciesTable& species);

/// frames.pvd's text (pvdCollection of the run's FrameSeriesWriter): the (timestep, file) of
/// every frame, in order, frame k's file frames/frame_k.vtp (frameFileName), its timestep
/// finite; the collection closed (</Collection>, then </VTKFile> and nothing but blanks).
std::vector<std::pair<double, std::string>> parsePvd(std::string_view text,
                                                     std::string_view fileName);

/// The files (readInputFile: regular files, bounded), then as the parse functions above.
/// readFinalCsv refuses a file larger than maxFinalCsvBytes(*expectedRows) before reading it;
/// readVtpFrame reads the head first and the rest only when vtpDeclaredPoints accepts it.
RunRecord readRunRecord(const std::filesystem::path& path);
ParticleStore readFinalCsv(const std::filesystem::path& path, const SpeciesTable& species,
                           double temperature, std::optional<std::uint64_t> expectedRows);
SavedState readVtpFrame(const std::filesystem::path& path, const SpeciesTable& species);
std::vector<std::pair<double, std::string>> readPvd(const std::filesystem::path& path);

} // namespace electrodem::io
