#pragma once
// "Did you mean": the nearest of the names a reader knows to a name it does not (an unknown
// key, section or enum value), by edit distance.
#include <optional>
#include <span>
#include <string>
#include <string_view>

namespace electrodem::io {

/// The optimal-string-alignment distance: insertions, deletions, substitutions and
/// transpositions of neighbours each cost 1 ("durration" -> "duration": 1, "E_regoin" ->
/// "E_region": 1); letters compare without case.
std::size_t editDistance(std::string_view a, std::string_view b);

/// The name nearest to `given` when it is close enough to be a typing slip (a distance of at
/// most a quarter of its length, at least 1, at most 3); the first of equals in `names`'
/// order; nullopt when none is.
std::optional<std::string> nearestName(std::string_view given, std::span<const std::string> names);

} // namespace electrodem::io
