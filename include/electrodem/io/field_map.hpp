#pragma once
// Field map files (docs/fields.md): VTK ImageData XML (.vti) and CSV
// readers giving a FieldMap (force/models/field_map.hpp). Readers of our own on the bytes the
// checkpoint's digest is of (input_file.hpp), with messages that name the file, the line and
// what is accepted.
#include "electrodem/force/models/field_map.hpp"
#include "electrodem/io/input_file.hpp" // ScenarioError

#include <cstdint>
#include <string>
#include <string_view>

namespace electrodem::io {

/// The largest field map file read (a 256^3 grid in ASCII is about 1 GB).
inline constexpr std::uint64_t kMaxFieldMapBytes = 1ull << 30;

/// A .vti file: <VTKFile type="ImageData"> with one <Piece>, WholeExtent, Origin, Spacing
/// (Direction, if given, the identity), and a PointData <DataArray> of NumberOfComponents="3",
/// type Float32 or Float64, format "ascii" or "binary" (inline base64, uncompressed, with a
/// UInt32 or UInt64 header_type, little endian). `array` chooses the array by Name (empty:
/// the only 3-component one). Throws ScenarioError "<file>: .vti: <problem>; accepted: ...".
FieldMap parseVti(std::string_view text, const std::string& file, const std::string& array = {});

/// A CSV file: the header x,y,z,Ex,Ey,Ez (any names for the last three: the header must have
/// six columns, the first three x, y, z), then one row per grid point in any order; the
/// points must form a complete regular grid (each coordinate from a set of equally spaced
/// values, every combination once). Throws ScenarioError "<file>:<line>: CSV: <problem>".
FieldMap parseFieldCsv(std::string_view text, const std::string& file);

/// By the file name's extension: ".vti" or ".csv" (any case); else ScenarioError.
FieldMap parseFieldMap(std::string_view text, const std::string& file,
                       const std::string& array = {});

} // namespace electrodem::io
