// "Did you mean" by edit distance (io/suggest.hpp).
#include "electrodem/io/suggest.hpp"

#include <algorithm>
#include <cctype>
#include <vector>

namespace electrodem::io {

std::size_t editDistance(std::string_view a, std::string_view b) {
  const auto same = [](char x, char y) {
    return std::tolower(static_cast<unsigned char>(x)) ==
           std::tolower(static_cast<unsigned char>(y));
  };
  const std::size_t n = a.size(), m = b.size();
  // d[i][j]: the distance of a's first i and b's first j characters, three rows kept.
  std::vector<std::size_t> prev2(m + 1), prev(m + 1), cur(m + 1);
  for (std::size_t j = 0; j <= m; ++j) prev[j] = j;
  for (std::size_t i = 1; i <= n; ++i) {
    cur[0] = i;
    for (std::size_t j = 1; j <= m; ++j) {
      const std::size_t cost = same(a[i - 1], b[j - 1]) ? 0 : 1;
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + cost});
      if (i > 1 && j > 1 && same(a[i - 1], b[j - 2]) && same(a[i - 2], b[j - 1]))
        cur[j] = std::min(cur[j], prev2[j - 2] + 1);
    }
    std::swap(prev2, prev);
    std::swap(prev, cur);
  }
  return prev[m];
}

std::optional<std::string> nearestName(std::string_view given, std::span<const std::string> names) {
  const std::size_t limit = std::clamp<std::size_t>(given.size() / 4, 1, 3);
  std::optional<std::string> best;
  std::size_t bestDistance = limit + 1;
  for (const std::string& name : names) {
    const std::size_t d = editDistance(given, name);
    if (d < bestDistance && name != given) best = name, bestDistance = d;
  }
  return best;
}

} // namespace electrodem::io
