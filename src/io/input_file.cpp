// Input files as they are read: regular files only, bounded, digested (input_file.hpp).
#include "electrodem/io/input_file.hpp"
#include "electrodem/io/checkpoint.hpp"

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <utility>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

namespace electrodem::io {

namespace {

/// "16777216 bytes (16 MiB)".
std::string bytesText(std::uint64_t n) {
  std::string s = std::to_string(n) + " bytes";
  if (n >= (1ull << 30) && n % (1ull << 30) == 0)
    s += " (" + std::to_string(n >> 30) + " GiB)";
  else if (n >= (1ull << 20) && n % (1ull << 20) == 0)
    s += " (" + std::to_string(n >> 20) + " MiB)";
  return s;
}

/// What a file that is not a regular file is.
std::string kindOf(mode_t mode) {
  if (S_ISDIR(mode)) return "is a directory";
  if (S_ISFIFO(mode)) return "is a FIFO (named pipe)";
  if (S_ISCHR(mode)) return "is a character device";
  if (S_ISBLK(mode)) return "is a block device";
  if (S_ISSOCK(mode)) return "is a socket";
  return "is not a regular file";
}

class Fd {
public:
  explicit Fd(int fd) : fd_(fd) {}
  Fd(const Fd&) = delete;
  Fd& operator=(const Fd&) = delete;
  ~Fd() {
    if (fd_ >= 0) ::close(fd_);
  }
  int get() const { return fd_; }

private:
  int fd_;
};

/// readInputFile, or with head set its first at most *head bytes (*head is then set to the
/// file's size).
std::string readBounded(const std::filesystem::path& path, std::string_view what,
                        std::uint64_t maxBytes, std::uint64_t* head) {
  const std::string name = path.string();
  const std::string accepted =
      "; accepted: a readable regular file of at most " + bytesText(maxBytes);
  auto fail = [&](const std::string& problem) {
    throw ScenarioError(std::string(what) + ": " + name + ": " + problem + accepted);
  };
  auto check = [&](const struct stat& st) {
    if (!S_ISREG(st.st_mode)) fail(kindOf(st.st_mode));
    if (static_cast<std::uint64_t>(st.st_size) > maxBytes)
      fail("is " + bytesText(static_cast<std::uint64_t>(st.st_size)) + ", more than the limit of " +
           bytesText(maxBytes));
  };
  // stat first: opening a FIFO would wait for a writer, and a device has no end.
  struct stat st {};
  if (::stat(name.c_str(), &st) != 0) fail(std::string("cannot open: ") + std::strerror(errno));
  check(st);
  // O_NONBLOCK: should the path have become a FIFO since the stat, open does not wait.
  const Fd fd(::open(name.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC));
  if (fd.get() < 0) fail(std::string("cannot open: ") + std::strerror(errno));
  if (::fstat(fd.get(), &st) != 0) fail(std::string("cannot read: ") + std::strerror(errno));
  check(st); // the file opened, not the one the path named a moment ago
  if (head) {
    std::string out(static_cast<std::size_t>(std::min<std::uint64_t>(*head, st.st_size)), '\0');
    std::size_t got = 0;
    while (got < out.size()) {
      const ssize_t n = ::read(fd.get(), out.data() + got, out.size() - got);
      if (n < 0 && errno == EINTR) continue;
      if (n < 0) fail(std::string("cannot read: ") + std::strerror(errno));
      if (n == 0) break;
      got += static_cast<std::size_t>(n);
    }
    out.resize(got);
    *head = static_cast<std::uint64_t>(st.st_size);
    return out;
  }

  // The size stat gives, then on to the end: a file may grow while it is read, and some
  // regular files (/proc) say 0 and have content.
  // One byte more than stat says, so the read that finds the end needs no reallocation
  // (which would hold the text twice).
  std::string out(static_cast<std::size_t>(st.st_size) + 1, '\0');
  std::size_t got = 0;
  for (;;) {
    if (got == out.size()) {
      if (out.size() > maxBytes) break;
      out.resize(std::min<std::uint64_t>(maxBytes + 1, out.size() + (64u << 10)));
    }
    const ssize_t n = ::read(fd.get(), out.data() + got, out.size() - got);
    if (n < 0) {
      if (errno == EINTR) continue;
      fail(std::string("cannot read: ") + std::strerror(errno));
    }
    if (n == 0) break;
    got += static_cast<std::size_t>(n);
  }
  out.resize(got);
  if (got > maxBytes)
    fail("grew to more than the limit of " + bytesText(maxBytes) + " while it was read");
  return out;
}

} // namespace

std::string readInputFile(const std::filesystem::path& path, std::string_view what,
                          std::uint64_t maxBytes) {
  return readBounded(path, what, maxBytes, nullptr);
}

std::string readInputFileHead(const std::filesystem::path& path, std::string_view what,
                              std::uint64_t maxBytes, std::size_t headBytes,
                              std::uint64_t& fileBytes) {
  std::uint64_t head = headBytes;
  std::string text = readBounded(path, what, maxBytes, &head);
  fileBytes = head;
  return text;
}

InputFileDigest digestOf(std::string role, std::string path, std::string_view bytes) {
  return {.role = std::move(role),
          .path = std::move(path),
          .bytes = bytes.size(),
          .fnv1a64 = fnv1a64(bytes)};
}

std::string_view withoutBom(std::string_view text) {
  constexpr std::string_view kBom = "\xEF\xBB\xBF";
  if (text.substr(0, kBom.size()) == kBom) text.remove_prefix(kBom.size());
  return text;
}

namespace {
/// The length of text cut at most at maxChars bytes, backed off to a UTF-8 lead byte.
std::size_t cutAt(std::string_view text, std::size_t maxChars) {
  std::size_t n = maxChars;
  while (n > 0 && (static_cast<unsigned char>(text[n]) & 0xC0) == 0x80) --n;
  return n;
}
std::string tail(std::size_t length) {
  return "... (" + std::to_string(length) + " bytes in all)";
}
} // namespace

std::string echoed(std::string_view text, std::size_t maxChars) {
  std::string out;
  std::size_t k = 0;
  for (; k < text.size() && out.size() < maxChars; ++k) {
    const char c = text[k];
    const auto u = static_cast<unsigned char>(c);
    if (c == '\t')
      out += "\\t";
    else if (c == '\n')
      out += "\\n";
    else if (c == '\r')
      out += "\\r";
    else if (u < 0x20 || u == 0x7F) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\x%02X", u);
      out += buf;
    } else {
      out += c;
    }
  }
  if (k == text.size()) return out;
  // Cut: back to the start of a UTF-8 character, so the message stays valid UTF-8.
  while (k > 0 && (static_cast<unsigned char>(text[k]) & 0xC0) == 0x80) {
    --k;
    out.pop_back();
  }
  return out + tail(text.size());
}

std::string cutForMessage(std::string text, std::size_t maxChars) {
  if (text.size() <= maxChars) return text;
  const std::size_t length = text.size();
  text.resize(cutAt(text, maxChars));
  return text + tail(length);
}

} // namespace electrodem::io
