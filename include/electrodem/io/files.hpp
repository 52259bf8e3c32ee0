#pragma once
// Atomic file writes and the number and string formats every output shares: all a layer that
// writes a file needs of io (render writes its pictures with it).
#include <filesystem>
#include <string>
#include <string_view>

namespace electrodem {

/// Writes content to path atomically: a temporary file in the same directory is written,
/// flushed to disk (fsync) and renamed over path, so a reader or a crash sees either the old
/// file or the complete new one, never a half-written one. The file gets mode 0644.
/// Throws OutputError (electrodem/core/error.hpp) naming the path and the system error text
/// (ENOSPC, EFBIG, EACCES, ... on create, write, fsync, close or rename); the temporary file
/// is removed on failure and the target is left untouched. The directory must exist.
void writeFileAtomically(const std::filesystem::path& path, std::string_view content);

/// Shortest decimal that reads back to the same double (std::to_chars); "nan"/"inf" as is.
std::string formatNumber(double v);

/// v to `digits` significant digits for a person (messages, summaries): 0.3656 for
/// 0.36562500000000003; the shortest form of the rounded value (std::to_chars general).
std::string roundedNumber(double v, int digits = 4);

/// s in double quotes with ", \ and control characters escaped: valid as a JSON string and
/// as a TOML basic string alike (run.json, scenario.resolved.toml).
std::string quotedString(std::string_view s);

} // namespace electrodem
