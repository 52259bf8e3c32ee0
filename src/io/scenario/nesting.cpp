// Scenario files (TOML): the nesting guard run before toml++ parses (limits: docs/scenario.md).
#include "scenario_internal.hpp"

#include <algorithm>
#include <string>
#include <vector>

namespace electrodem::io {

using namespace schema;
using namespace internal;

namespace internal {

bool isBareKeyChar(char c) {
  return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_' ||
         c == '-';
}

/// Refuses TOML text whose keys or nesting go deeper than kMaxKeyParts / kMaxNesting,
/// before toml++ sees it: toml++ 3.3 recurses once per level while it parses and frees a
/// table, so a header of 100000 dotted parts (a 200 KB file) overflowed the stack (exit
/// 139). A light lexer: strings and comments are skipped; a key is a run of bare words,
/// quoted strings and dots that ends in '=' (or ']' for a header). A value's run has at most
/// one dot (a float, a time), so only keys can reach the limit. `where` names the text.
void checkNesting(std::string_view t, const std::string& where, bool fromOverride) {
  std::size_t line = 1, lineBegin = 0, dots = 0, runStart = 0, headerParts = 0, open = 0,
              pending = 0;
  bool inRun = false, lineStart = true, inHeader = false;
  std::vector<std::size_t> stack; // what each open '{' or '[' adds to the depth
  auto refuse = [&](const std::string& problem, std::string_view got, const std::string& acc) {
    std::string msg = where;
    if (!fromOverride) msg += ":" + std::to_string(line);
    throw ScenarioError(msg + ": " + problem + "; got " + echoed(got) + "; accepted: " + acc);
  };
  auto depthCheck = [&](std::size_t depth, std::size_t i) {
    if (depth > kMaxNesting)
      refuse("tables and arrays nested " + std::to_string(depth) + " deep",
             t.substr(lineBegin, i + 1 - lineBegin),
             "at most " + std::to_string(kMaxNesting) + " levels (docs/scenario.md)");
  };
  for (std::size_t i = 0; i < t.size(); ++i) {
    const char c = t[i];
    if (c == '\n') {
      ++line;
      lineBegin = i + 1;
      lineStart = true;
      inRun = false;
      pending = 0;
      continue;
    }
    if (c == ' ' || c == '\t' || c == '\r') continue;
    const bool atLineStart = lineStart;
    lineStart = false;
    if (c == '#') { // a comment, to the end of the line
      const auto nl = t.find('\n', i);
      if (nl == std::string_view::npos) break;
      i = nl - 1;
      continue;
    }
    if (c == '"' || c == '\'') {
      const bool basic = c == '"';
      if (t.substr(i, 3) == (basic ? "\"\"\"" : "'''")) { // multi-line: a value, never a key
        std::size_t j = i + 3;
        while (j < t.size() && t.substr(j, 3) != (basic ? "\"\"\"" : "'''")) {
          if (basic && t[j] == '\\' && j + 1 < t.size() && t[j + 1] != '\n') ++j;
          if (t[j] == '\n') {
            ++line;
            lineBegin = j + 1;
          }
          ++j;
        }
        // Up to two more quotes belong to the string ("""a""""" ends in a"").
        for (int extra = 0; extra < 2 && j + 3 < t.size() && t[j + 3] == c; ++extra) ++j;
        i = std::min(j + 2, t.size());
        inRun = false;
        continue;
      }
      if (!inRun) {
        runStart = i;
        dots = 0;
      }
      std::size_t j = i + 1;
      while (j < t.size() && t[j] != c && t[j] != '\n') {
        if (basic && t[j] == '\\' && j + 1 < t.size() && t[j + 1] != '\n') ++j;
        ++j;
      }
      i = j < t.size() && t[j] == '\n' ? j - 1 : j; // the newline is counted above
      inRun = true;
      continue;
    }
    if (isBareKeyChar(c) || c == '.') {
      if (!inRun) {
        runStart = i;
        dots = 0;
      }
      inRun = true;
      if (c == '.') ++dots;
      continue;
    }
    // Anything else ends the run.
    const std::size_t parts = inRun ? dots + 1 : 0;
    const bool closesHeader = inHeader && c == ']';
    if ((c == '=' || closesHeader) && parts > kMaxKeyParts)
      refuse("a key of " + std::to_string(parts) + " dotted parts",
             t.substr(runStart, i - runStart),
             "keys and table headers of at most " + std::to_string(kMaxKeyParts) +
                 " parts (docs/scenario.md)");
    if (c == '=') {
      pending = parts;
      depthCheck(headerParts + open + pending, i);
    } else if (c == '[' && atLineStart && stack.empty() && !inHeader) {
      inHeader = true; // a table header, [a.b] or [[a.b]]
      if (i + 1 < t.size() && t[i + 1] == '[') ++i;
    } else if (closesHeader) {
      inHeader = false;
      headerParts = parts;
      open = 0;
      if (i + 1 < t.size() && t[i + 1] == ']') ++i;
    } else if (c == '{' || c == '[') {
      // "a.b = {": a, then b the inline table; "[" in an array: one level more.
      stack.push_back(std::max<std::size_t>(pending, 1));
      open += stack.back();
      pending = 0;
      depthCheck(headerParts + open, i);
    } else if ((c == '}' || c == ']') && !stack.empty()) {
      open -= stack.back();
      stack.pop_back();
      pending = 0;
    } else if (c == ',') {
      pending = 0;
    }
    inRun = false;
  }
}

} // namespace internal

} // namespace electrodem::io
