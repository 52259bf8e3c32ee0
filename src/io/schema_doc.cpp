// docs/scenario.md's key tables, generated from the schema.
#include "electrodem/core/error.hpp"
#include "electrodem/io/schema.hpp"

#include <string>

namespace electrodem::io {

namespace {

/// A table cell: '|' escaped, so a meaning may hold one.
std::string cell(const std::string& text) {
  std::string out;
  for (std::size_t i = 0; i < text.size(); ++i) {
    if (text[i] == '|' && (i == 0 || text[i - 1] != '\\')) out += '\\';
    out += text[i];
  }
  return out;
}

std::string code(const std::string& text) {
  return text.empty() ? text : "`" + text + "`";
}

constexpr std::string_view kBegin = "<!-- schema: ";
constexpr std::string_view kEnd = "<!-- end schema -->";

} // namespace

std::string keyTable(const SectionDoc& s) {
  std::string out = "| key | meaning | unit | default | accepted |\n|---|---|---|---|---|\n";
  for (const KeyDoc& k : s.keys) {
    std::string meaning = k.meaning;
    if (!k.when.empty()) meaning = "only when " + code(k.when) + ": " + meaning;
    out += "| " + code(k.key) + " | " + cell(meaning) + " | " + cell(k.unit) + " | " +
           cell(k.defaultValue) + " | " + cell(k.accepted) + " |\n";
  }
  return out;
}

std::string withGeneratedKeyTables(std::string_view doc) {
  const std::vector<SectionDoc> sections = scenarioSchema();
  std::string out;
  std::size_t pos = 0;
  for (;;) {
    const std::size_t b = doc.find(kBegin, pos);
    if (b == std::string_view::npos) break;
    const std::size_t close = doc.find("-->", b + kBegin.size());
    if (close == std::string_view::npos)
      throw InvalidArgument("docs: a schema marker without its closing \"-->\"");
    std::string header(doc.substr(b + kBegin.size(), close - b - kBegin.size()));
    while (!header.empty() && header.back() == ' ') header.pop_back();
    const SectionDoc* sec = nullptr;
    for (const SectionDoc& s : sections)
      if (s.header == header) sec = &s;
    if (!sec) throw InvalidArgument("docs: a schema marker names no section: " + header);
    const std::size_t e = doc.find(kEnd, close);
    if (e == std::string_view::npos)
      throw InvalidArgument("docs: the schema block of " + header + " has no \"" +
                            std::string(kEnd) + "\"");
    const std::size_t afterMarker = doc.find('\n', close);
    out += doc.substr(pos, afterMarker + 1 - pos);
    out += keyTable(*sec);
    pos = e;
  }
  out += doc.substr(pos);
  return out;
}

} // namespace electrodem::io
