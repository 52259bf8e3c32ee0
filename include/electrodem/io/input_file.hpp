#pragma once
// Input files as they are read: only regular files, never more than a stated
// number of bytes, and a digest of exactly the bytes that were read, so that a resumed run
// can tell whether an input changed under it. Also the text helpers every input message
// uses (a leading byte order mark, values cut to a readable length).
#include "electrodem/core/error.hpp"

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

namespace electrodem::io {

/// A bad scenario: "<file>:<line>: <key>: <problem>; got <value>; accepted: <range>".
/// (Declared here so the file reader can throw it; scenario.hpp includes this header.)
class ScenarioError : public InvalidArgument {
public:
  using InvalidArgument::InvalidArgument;
};

/// A file a scenario read, as it was read: the resume identity compares these.
struct InputFileDigest {
  std::string role; ///< what the file is to the scenario ("particles.csv")
  std::string path; ///< as opened (particles.csv: absolute, see docs/scenario.md)
  std::uint64_t bytes = 0;
  std::uint64_t fnv1a64 = 0; ///< of those bytes (electrodem::fnv1a64)
  bool operator==(const InputFileDigest&) const = default;
};

/// The largest scenario file read (docs/scenario.md). Shipped scenarios are a few KB.
inline constexpr std::uint64_t kMaxScenarioBytes = 16ull << 20;
/// The largest particles.csv read (docs/scenario.md): about 10 million particles.
inline constexpr std::uint64_t kMaxCsvBytes = 1ull << 30;
/// The most characters of a value, a CSV cell or a --set text a message echoes
/// (docs/scenario.md); longer ones are cut and their full length said.
inline constexpr std::size_t kMaxEchoChars = 200;

/// Reads a whole input file. Throws ScenarioError "<what>: <path>: <problem>; accepted: ..."
/// when the path is not a regular file (a directory, a FIFO, a device such as /dev/zero, a
/// socket: the message says which; a FIFO is never opened), cannot be opened or read (the
/// system's reason), or is larger than maxBytes (its size and the limit). A symbolic link to
/// a regular file is followed. `what` is e.g. "scenario file" or "particles.csv".
std::string readInputFile(const std::filesystem::path& path, std::string_view what,
                          std::uint64_t maxBytes);

/// The first at most headBytes bytes of an input file, with readInputFile's checks (a regular
/// file of at most maxBytes), and the file's size in fileBytes: what a reader needs to check a
/// size the file declares against the size it has before it reads (and allocates) the rest.
std::string readInputFileHead(const std::filesystem::path& path, std::string_view what,
                              std::uint64_t maxBytes, std::size_t headBytes,
                              std::uint64_t& fileBytes);

/// The digest of bytes read from path.
InputFileDigest digestOf(std::string role, std::string path, std::string_view bytes);

/// text without a leading UTF-8 byte order mark (EF BB BF), which some editors write.
std::string_view withoutBom(std::string_view text);

/// text as a message shows it: control characters escaped (\t, \n, \r, \xNN) and, beyond
/// maxChars bytes, cut (at a UTF-8 character boundary) with "... (N bytes in all)" added.
std::string echoed(std::string_view text, std::size_t maxChars = kMaxEchoChars);

/// Cuts an already printable text (a rendered TOML value) as echoed() does, unescaped.
std::string cutForMessage(std::string text, std::size_t maxChars = kMaxEchoChars);

} // namespace electrodem::io
