#pragma once
/// @file "Did you mean": the known name nearest an unknown one, for messages about a typo
/// (an option, a command, a preset, a choice, a key in a file).

#include <string>
#include <string_view>
#include <vector>

namespace brachio {

/// The number of single-character insertions, deletions, substitutions and transpositions of
/// neighbours that turn `a` into `b` (optimal string alignment distance).
int EditDistance(std::string_view a, std::string_view b);

/// The candidate nearest `text`, when it is near enough to be what was meant: at most a third
/// of `text`'s length in edits (1 to 3). The first of equally near candidates; empty when none.
std::string NearestName(std::string_view text, const std::vector<std::string>& candidates);

/// "; did you mean X?" for the nearest candidate, or "" when none is near.
std::string DidYouMean(std::string_view text, const std::vector<std::string>& candidates);

}  // namespace brachio
