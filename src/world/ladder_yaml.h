#pragma once
// Internal to the library: a ladder (world/ladder.h) in problem files and controller configs, one
// reader and one writer for both. A section holds `spacing` (one spacing with its unit, or a list
// of them) or `bars` (a list of {x, y}, each with its unit); `lines` is reserved for handholds
// along a line (a rope), not yet read.

#include <yaml-cpp/yaml.h>

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "brachio/world/ladder.h"

namespace brachio::world {

/// The keys a ladder takes in its section.
inline const std::vector<std::string>& LadderKeys() {
  static const std::vector<std::string> keys = {"spacing", "bars", "lines"};
  return keys;
}

/// Reads the ladder from `section` (a map; other keys are its owner's). Exactly one of
/// `spacing` and `bars`; throws InputError(source, where + field). Does not check reach.
Ladder ReadLadder(const YAML::Node& section, const std::string& source, const std::string& where);

/// The ladder's lines at `indent`: "spacing: 0.6 m", "spacing: [0.55 m, ...]" when the bars are
/// a spacing list's, else "bars:" and one "- {x: 0 m, y: 0 m}" per bar (full precision).
std::string LadderYaml(const Ladder& ladder, int indent);

/// {"spacing": 0.6} or {"bars": [{"x": 0, "y": 0}, ...]} (SI units).
nlohmann::json LadderJson(const Ladder& ladder);

/// The format reference rows of a ladder section at `where` ("ladder.").
std::string LadderReferenceRows(const std::string& where);
/// The prose the reference puts before a format with a ladder section `key`: the frame, the forms.
std::string LadderReferenceNotes(const std::string& key);

}  // namespace brachio::world
