#pragma once
// "Did you mean": the known name closest to a misspelt one, by edit distance.

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

namespace shakearray {

/// Levenshtein distance: the fewest single-character insertions, deletions and
/// substitutions that turn a into b.
[[nodiscard]] std::size_t edit_distance(std::string_view a, std::string_view b);

/// The candidate closest to `name` if it is fewer than `max_distance` edits away, else "".
[[nodiscard]] std::string closest_name(std::string_view name, const std::vector<std::string>& candidates,
                                       std::size_t max_distance = 4);

/// ", did you mean 'x'?" for the closest candidate, or "" if none is close.
[[nodiscard]] std::string did_you_mean(std::string_view name, const std::vector<std::string>& candidates);

}  // namespace shakearray
