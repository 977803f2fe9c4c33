#pragma once
// Internal to the library: reading brachio's YAML files (yaml-cpp stays out of the public
// headers). Every error is an InputError naming the file and the field.

#include <yaml-cpp/yaml.h>

#include <nlohmann/json.hpp>

#include <string>
#include <string_view>
#include <vector>

#include "brachio/common/error.h"
#include "brachio/common/fields.h"
#include "brachio/common/quantity.h"

namespace brachio::yaml {

/// Parses YAML text, reporting a syntax error as InputError(source, "line L, column C", ...).
YAML::Node Parse(std::string_view text, const std::string& source);

/// Rejects keys of a YAML map not in `allowed` and keys given twice; `where` prefixes the field.
void RejectUnknownKeys(const YAML::Node& node, const std::vector<std::string>& allowed, const std::string& source,
                       const std::string& where);

/// Reads `key` of `map` as a quantity in `unit` (SI value). Throws InputError if missing or wrong.
double ReadQuantity(const YAML::Node& map, const char* key, Unit unit, const std::string& source,
                    const std::string& where);

/// The offset of the first byte of `text` that is not part of UTF-8 text a YAML file can hold
/// and give back when brachio writes it, or npos. Refused: malformed, truncated and overlong
/// sequences, surrogates, code points past U+10FFFF and the noncharacters (U+FDD0 to U+FDEF,
/// U+xFFFE, U+xFFFF), which yaml-cpp's writer replaces with U+FFFD.
std::size_t FirstNonUtf8(std::string_view text) noexcept;

/// Throws InputError(source, field) when `text` is not such UTF-8 text.
void RequireUtf8(std::string_view text, const std::string& source, const std::string& field);

/// Reads `key` of `map` as a string (UTF-8 text, RequireUtf8); "" when absent and not required.
std::string ReadText(const YAML::Node& map, const char* key, const std::string& source, const std::string& where,
                     bool required);

/// The map under `key`; throws naming where+key if it is missing or not a map.
YAML::Node RequireMap(const YAML::Node& parent, const char* key, const std::string& source, const std::string& where);

/// Reads a file as text: only a regular file (a directory, FIFO or device is refused, naming it).
std::string ReadFileText(const std::string& path, const std::string& what);

/// Reads the fields a type describes (common/fields.h) from a YAML map. Unknown and repeated
/// keys are rejected at each level before a missing field is reported (a typo is named as
/// such); every value is read with its unit. Bounds are not checked here (FieldChecker).
class FieldReader {
 public:
  FieldReader(const YAML::Node& map, std::string source, std::string where);

  void Quantity(const char* name, double& value, Unit unit, const Bounds&, const char*, bool optional = false);
  template <class E>
  void Choice(const char* name, E& value, typename NameList<E>::Self names, const char*, bool optional = false) {
    Known(name);
    const YAML::Node node = Current()[name];
    if (!node) {
      if (!optional) Missing(name, "one of " + List(names));
      return;
    }
    if (!node.IsScalar()) throw InputError(source_, Where() + name, "expected one of " + List(names));
    for (const auto& n : names) {
      if (node.Scalar() == n.name) {
        value = n.value;
        return;
      }
    }
    throw InputError(source_, Where() + name, "'" + node.Scalar() + "': expected " + List(names));
  }
  void Text(const char* name, std::string& value, const char*, bool optional = false);
  template <class F>
  void Group(const char* name, const char*, F&& fields) {
    Known(name);
    const YAML::Node node = Current()[name];
    if (!node) return Missing(name, "a map");
    if (!node.IsMap()) throw InputError(source_, Where() + name, "expected a map");
    levels_.push_back({node, Where() + name + ".", {}, {}, {}});
    fields();
    EndLevel();
  }
  /// Marks a key of the current level as known (read by other means).
  void Allow(const char* name) { Known(name); }
  /// Checks the top level's keys and reports the first missing field, if any.
  void Finish();

 private:
  struct Level {
    YAML::Node node;
    std::string where;
    std::vector<std::string> known;
    std::string missing_field, missing_expected;
  };
  const YAML::Node& Current() const { return levels_.back().node; }
  const std::string& Where() const { return levels_.back().where; }
  void Known(const char* name) { levels_.back().known.emplace_back(name); }
  void Missing(const char* name, const std::string& expected);
  void EndLevel();
  template <class E>
  static std::string List(NameList<E> names) {
    std::string out;
    for (const auto& n : names) out += (out.empty() ? "" : " or ") + std::string(n.name);
    return out;
  }

  std::string source_;
  std::vector<Level> levels_;
};

/// Checks every quantity against its bounds: InputError(source, where+name, "X is out of
/// range (expected ...)").
class FieldChecker {
 public:
  FieldChecker(std::string source, std::string where) : source_(std::move(source)), where_{std::move(where)} {}
  void Quantity(const char* name, double value, Unit unit, const Bounds& bounds, const char*, bool = false) const;
  template <class E>
  void Choice(const char*, const E&, typename NameList<E>::Self, const char*, bool = false) const {}
  void Text(const char*, const std::string&, const char*, bool = false) const {}
  template <class F>
  void Group(const char* name, const char*, F&& fields) {
    where_.push_back(where_.back() + name + ".");
    fields();
    where_.pop_back();
  }

 private:
  std::string source_;
  std::vector<std::string> where_;
};

/// Writes the fields as YAML lines at an indentation, each number with its unit and each field
/// with its meaning as a comment.
class FieldWriter {
 public:
  explicit FieldWriter(int indent) : pad_(static_cast<std::size_t>(indent), ' ') {}
  void Quantity(const char* name, double value, Unit unit, const Bounds&, const char* meaning, bool = false);
  template <class E>
  void Choice(const char* name, const E& value, typename NameList<E>::Self names, const char* meaning,
              bool = false) {
    for (const auto& n : names) {
      if (n.value == value) return Line(name, n.name, meaning);
    }
  }
  void Text(const char* name, const std::string& value, const char* meaning, bool optional = false);
  template <class F>
  void Group(const char* name, const char* meaning, F&& fields) {
    Line(name, "", meaning);
    pad_ += "  ";
    fields();
    pad_.resize(pad_.size() - 2);
  }
  const std::string& text() const noexcept { return out_; }

 private:
  void Line(const char* name, const std::string& value, const char* meaning);
  std::string pad_;
  std::string out_;
};

/// One line naming every field with its value: "omega 3.36 rad/s, ke 0.47 s/rad^2, kick.voltage 3 V".
class FieldSummary {
 public:
  void Quantity(const char* name, double value, Unit unit, const Bounds&, const char*, bool = false);
  template <class E>
  void Choice(const char* name, const E& value, typename NameList<E>::Self names, const char*, bool = false) {
    for (const auto& n : names) {
      if (n.value == value) Item(name, n.name);
    }
  }
  void Text(const char* name, const std::string& value, const char*, bool = false) { Item(name, value); }
  template <class F>
  void Group(const char* name, const char*, F&& fields) {
    prefix_.push_back(prefix_.empty() ? std::string(name) + "." : prefix_.back() + name + ".");
    fields();
    prefix_.pop_back();
  }
  const std::string& text() const noexcept { return out_; }

 private:
  void Item(const char* name, const std::string& value);
  std::vector<std::string> prefix_;
  std::string out_;
};

/// The fields as a JSON object, numbers in SI units, choices by name, groups nested.
class FieldJson {
 public:
  void Quantity(const char* name, double value, Unit, const Bounds&, const char*, bool = false) { Top()[name] = value; }
  template <class E>
  void Choice(const char* name, const E& value, typename NameList<E>::Self names, const char*, bool = false) {
    for (const auto& n : names) {
      if (n.value == value) Top()[name] = n.name;
    }
  }
  void Text(const char* name, const std::string& value, const char*, bool = false) { Top()[name] = value; }
  template <class F>
  void Group(const char* name, const char*, F&& fields) {
    path_.push_back(name);
    Top() = nlohmann::json::object();
    fields();
    path_.pop_back();
  }
  const nlohmann::json& json() const noexcept { return root_; }

 private:
  nlohmann::json& Top() {
    nlohmann::json* j = &root_;
    for (const auto& p : path_) j = &(*j)[p];
    return *j;
  }
  nlohmann::json root_ = nlohmann::json::object();
  std::vector<std::string> path_;
};

}  // namespace brachio::yaml
