#pragma once
// Internal to the library: reading brachio's YAML files (yaml-cpp stays out of the public
// headers). Every error is an InputError naming the file and the field.

#include <yaml-cpp/yaml.h>

#include <nlohmann/json.hpp>

#include <cstdint>

#include <optional>
#include <string>
#include <string_view>
#include <utility>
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

/// The largest YAML file brachio reads (64 MiB): a larger one is refused before it is read.
inline constexpr std::uint64_t kMaxFileBytes = std::uint64_t{64} << 20;

/// A YAML scalar, double-quoted and escaped (as brachio writes every text).
std::string Quoted(const std::string& text);

/// Reads a file as text: only a regular file of at most kMaxFileBytes (a directory, FIFO or
/// device, or a larger file, is refused, naming it).
std::string ReadFileText(const std::string& path, const std::string& what);

/// The name of `value` in `names`, or nullptr.
template <class E>
const char* NameIn(NameList<E> names, const E& value) noexcept {
  for (const auto& n : names) {
    if (n.value == value) return n.name;
  }
  return nullptr;
}

/// The names as code for the reference ("`a` or `b` or `c`").
template <class E>
std::string CodeNames(NameList<E> names) {
  std::string out;
  for (const auto& n : names) out += (out.empty() ? "`" : "` or `") + std::string(n.name);
  return out + "`";
}

/// A list field's elements are structs that describe themselves (T::VisitFields); every visitor
/// below handles v.List(name, items, least, most, doc) through it.
using TextPairs = std::vector<std::pair<std::string, std::string>>;

/// The names of the fields at the top level of a description, for messages ("{spacing, omega}").
class FieldNames {
 public:
  void Quantity(const char* name, double, Unit, const Bounds&, Doc, bool = false) { Add(name); }
  template <class E>
  void Choice(const char* name, const E&, typename NameList<E>::Self, Doc, bool = false) {
    Add(name);
  }
  void Text(const char* name, const std::string&, Doc, bool = false) { Add(name); }
  void TextMap(const char* name, const TextPairs&, Doc) { Add(name); }
  void Custom(const char* name, const char*, Doc, bool = false) { Add(name); }
  template <class F>
  void Group(const char* name, Doc, F&&, bool = false) {
    Add(name);
  }
  template <class T>
  void OptionalGroup(const char* name, Doc, const std::optional<T>&) {
    Add(name);
  }
  template <class T>
  void List(const char* name, const std::vector<T>&, std::size_t, std::size_t, Doc) {
    Add(name);
  }
  /// "{a, b, c}".
  std::string Braced() const { return "{" + out_ + "}"; }

 private:
  void Add(const char* name) { out_ += (out_.empty() ? "" : ", ") + std::string(name); }
  std::string out_;
};

/// "{a, b}": the top-level field names of T's description.
template <class T>
std::string BracedFieldNames() {
  const T element{};
  FieldNames names;
  T::VisitFields(element, names);
  return names.Braced();
}

/// Reads the fields a type describes (common/fields.h) from a YAML map. Unknown and repeated
/// keys are rejected at each level before a missing field is reported (a typo is named as
/// such); every value is read with its unit. Bounds are not checked here (FieldChecker).
class FieldReader {
 public:
  FieldReader(const YAML::Node& map, std::string source, std::string where);

  void Quantity(const char* name, double& value, Unit unit, const Bounds&, Doc, bool optional = false);
  template <class E>
  void Choice(const char* name, E& value, typename NameList<E>::Self names, Doc, bool optional = false) {
    Known(name);
    const YAML::Node node = Current()[name];
    if (!node) {
      if (!optional) Missing(name, "one of " + ChoiceList(names));
      return;
    }
    if (!node.IsScalar()) throw InputError(source_, Where() + name, "expected one of " + ChoiceList(names));
    for (const auto& n : names) {
      if (node.Scalar() == n.name) {
        value = n.value;
        return;
      }
    }
    throw InputError(source_, Where() + name,
                     "'" + node.Scalar() + "': expected " + ChoiceList(names) + DidYouMean(node.Scalar(), NamesOf(names)));
  }
  void Text(const char* name, std::string& value, Doc, bool optional = false);
  /// An optional map of free texts (key: text), in file order; keys unique, all UTF-8.
  void TextMap(const char* name, TextPairs& value, Doc);
  /// A map of fields; an optional group that is absent keeps its fields' values.
  template <class F>
  void Group(const char* name, Doc, F&& fields, bool optional = false) {
    Known(name);
    const YAML::Node node = Current()[name];
    if (!node) {
      if (!optional) Missing(name, "a map");
      return;
    }
    if (!node.IsMap()) throw InputError(source_, Where() + name, "expected a map");
    levels_.push_back({node, Where() + name + ".", {}, {}, {}});
    fields();
    EndLevel();
  }
  /// A map of T's fields that a file may leave out (then `value` is empty).
  template <class T>
  void OptionalGroup(const char* name, Doc, std::optional<T>& value) {
    Known(name);
    const YAML::Node node = Current()[name];
    if (!node) {
      value.reset();
      return;
    }
    if (!node.IsMap()) throw InputError(source_, Where() + name, "expected a map " + BracedFieldNames<T>());
    T element{};
    levels_.push_back({node, Where() + name + ".", {}, {}, {}});
    T::VisitFields(element, *this);
    EndLevel();
    value = element;
  }
  /// A list of at most `most` maps, each read into a default-constructed T (the least count is
  /// FieldChecker's).
  template <class T>
  void List(const char* name, std::vector<T>& items, std::size_t, std::size_t most, Doc) {
    Known(name);
    const YAML::Node node = Current()[name];
    const std::string of = BracedFieldNames<T>();
    if (!node) return Missing(name, "a list of " + of);
    const std::string field = Where() + name;
    CheckListNode(node, field, name, of, most);
    items.clear();
    for (std::size_t i = 0; i < node.size(); ++i) {
      const std::string at = field + "[" + std::to_string(i) + "]";
      if (!node[i].IsMap()) throw InputError(source_, at, "expected a map " + of);
      T item{};
      levels_.push_back({node[i], at + ".", {}, {}, {}});
      T::VisitFields(item, *this);
      EndLevel();
      items.push_back(std::move(item));
    }
  }
  /// A field with several forms, or a list of plain values, read by its owner's code beside the
  /// description (`form` says what it may be): the key is known here.
  void Custom(const char* name, const char*, Doc, bool = false) { Known(name); }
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
  void CheckListNode(const YAML::Node& node, const std::string& field, const char* name, const std::string& of,
                     std::size_t most) const;
  void EndLevel();

  std::string source_;
  std::vector<Level> levels_;
};

/// Checks every quantity against its bounds: InputError(source, where+name, "X is out of
/// range (expected ...)"), or "X kg is implausible (expected at most ...)" above the plausible
/// value; and every list's length.
class FieldChecker {
 public:
  FieldChecker(std::string source, std::string where) : source_(std::move(source)), where_{std::move(where)} {}
  void Quantity(const char* name, double value, Unit unit, const Bounds& bounds, Doc, bool = false) const;
  template <class E>
  void Choice(const char*, const E&, typename NameList<E>::Self, Doc, bool = false) const {}
  void Text(const char*, const std::string&, Doc, bool = false) const {}
  void TextMap(const char*, const TextPairs&, Doc) const {}
  void Custom(const char*, const char*, Doc, bool = false) const {}
  template <class F>
  void Group(const char* name, Doc, F&& fields, bool = false) {
    where_.push_back(where_.back() + name + ".");
    fields();
    where_.pop_back();
  }
  template <class T>
  void OptionalGroup(const char* name, Doc doc, const std::optional<T>& value) {
    if (value) Group(name, doc, [&] { T::VisitFields(*value, *this); });
  }
  template <class T>
  void List(const char* name, const std::vector<T>& items, std::size_t least, std::size_t most, Doc) {
    CheckCount(name, items.size(), least, most, BracedFieldNames<T>());
    for (std::size_t i = 0; i < items.size(); ++i) {
      where_.push_back(where_.back() + name + "[" + std::to_string(i) + "].");
      T::VisitFields(items[i], *this);
      where_.pop_back();
    }
  }

 private:
  void CheckCount(const char* name, std::size_t count, std::size_t least, std::size_t most, const std::string& of) const;
  std::string source_;
  std::vector<std::string> where_;
};

/// Writes the fields as YAML lines at an indentation, each number with its unit and each field
/// with its doc line as a comment.
class FieldWriter {
 public:
  static constexpr bool kOmitsZeroOptional = true;
  explicit FieldWriter(int indent) : pad_(static_cast<std::size_t>(indent), ' ') {}
  void Quantity(const char* name, double value, Unit unit, const Bounds&, Doc meaning, bool = false);
  template <class E>
  void Choice(const char* name, const E& value, typename NameList<E>::Self names, Doc meaning, bool = false) {
    if (const char* spelled = NameIn(names, value)) Line(name, spelled, meaning);
  }
  void Text(const char* name, const std::string& value, Doc meaning, bool optional = false);
  /// Written only when not empty, keys and texts quoted.
  void TextMap(const char* name, const TextPairs& value, Doc meaning);
  /// Written by its owner's code.
  void Custom(const char*, const char*, Doc, bool = false) {}
  template <class F>
  void Group(const char* name, Doc meaning, F&& fields, bool = false) {
    Line(name, "", meaning);
    pad_ += "  ";
    fields();
    pad_.resize(pad_.size() - 2);
  }
  /// Written only when present.
  template <class T>
  void OptionalGroup(const char* name, Doc meaning, const std::optional<T>& value) {
    if (value) Group(name, meaning, [&] { T::VisitFields(*value, *this); });
  }
  /// "name:  # meaning", then each element as "  - first: ...", "    second: ...".
  template <class T>
  void List(const char* name, const std::vector<T>& items, std::size_t, std::size_t, Doc meaning) {
    Line(name, "", meaning);
    for (const T& item : items) {
      FieldWriter element(static_cast<int>(pad_.size() + 4));
      T::VisitFields(item, element);
      out_ += ListItem(element.text());
    }
  }
  const std::string& text() const noexcept { return out_; }

 private:
  void Line(const char* name, const std::string& value, Doc meaning);
  // An element's lines with the first one's "  " before its key turned into "- ".
  std::string ListItem(std::string lines) const;
  std::string pad_;
  std::string out_;
};

/// One line naming every field with its value: "omega 3.36 rad/s, ke 0.47 s/rad^2, kick.voltage 3 V".
class FieldSummary {
 public:
  static constexpr bool kOmitsZeroOptional = true;
  void Quantity(const char* name, double value, Unit unit, const Bounds&, Doc, bool = false);
  template <class E>
  void Choice(const char* name, const E& value, typename NameList<E>::Self names, Doc, bool = false) {
    if (const char* spelled = NameIn(names, value)) Item(name, spelled);
  }
  void Text(const char* name, const std::string& value, Doc, bool = false) { Item(name, value); }
  void TextMap(const char*, const TextPairs&, Doc) {}
  void Custom(const char*, const char*, Doc, bool = false) {}
  template <class F>
  void Group(const char* name, Doc, F&& fields, bool = false) {
    prefix_.push_back(Prefix() + name + ".");
    fields();
    prefix_.pop_back();
  }
  template <class T>
  void OptionalGroup(const char* name, Doc doc, const std::optional<T>& value) {
    if (value) Group(name, doc, [&] { T::VisitFields(*value, *this); });
  }
  template <class T>
  void List(const char* name, const std::vector<T>& items, std::size_t, std::size_t, Doc) {
    for (std::size_t i = 0; i < items.size(); ++i) {
      prefix_.push_back(Prefix() + name + "[" + std::to_string(i) + "].");
      T::VisitFields(items[i], *this);
      prefix_.pop_back();
    }
  }
  const std::string& text() const noexcept { return out_; }

 private:
  std::string Prefix() const { return prefix_.empty() ? std::string() : prefix_.back(); }
  void Item(const char* name, const std::string& value);
  std::vector<std::string> prefix_;
  std::string out_;
};

/// The fields as a JSON object, numbers in SI units, choices by name, groups nested, lists as
/// arrays of objects.
class FieldJson {
 public:
  void Quantity(const char* name, double value, Unit, const Bounds&, Doc, bool = false) { Top()[name] = value; }
  template <class E>
  void Choice(const char* name, const E& value, typename NameList<E>::Self names, Doc, bool = false) {
    if (const char* spelled = NameIn(names, value)) Top()[name] = spelled;
  }
  void Text(const char* name, const std::string& value, Doc, bool = false) { Top()[name] = value; }
  void TextMap(const char* name, const TextPairs& value, Doc);
  void Custom(const char*, const char*, Doc, bool = false) {}
  template <class F>
  void Group(const char* name, Doc, F&& fields, bool = false) {
    nlohmann::json& group = Top()[name] = nlohmann::json::object();
    stack_.push_back(&group);
    fields();
    stack_.pop_back();
  }
  template <class T>
  void OptionalGroup(const char* name, Doc doc, const std::optional<T>& value) {
    if (value) Group(name, doc, [&] { T::VisitFields(*value, *this); });
  }
  template <class T>
  void List(const char* name, const std::vector<T>& items, std::size_t, std::size_t, Doc) {
    nlohmann::json list = nlohmann::json::array();
    for (const T& item : items) {
      FieldJson element;
      T::VisitFields(item, element);
      list.push_back(element.json());
    }
    Top()[name] = std::move(list);
  }
  const nlohmann::json& json() const noexcept { return root_; }

 private:
  nlohmann::json& Top() { return stack_.empty() ? root_ : *stack_.back(); }
  nlohmann::json root_ = nlohmann::json::object();
  std::vector<nlohmann::json*> stack_;
};

/// The format reference: one Markdown table row per field (its path in the file, unit, range,
/// default or "required", doc line), described from a default-constructed object so that an
/// optional field's default is the value a file that omits it gets.
class FieldDoc {
 public:
  explicit FieldDoc(std::string where = "") : prefix_{std::move(where)} {}
  void Quantity(const char* name, double value, Unit unit, const Bounds& bounds, Doc meaning,
                bool optional = false);
  template <class E>
  void Choice(const char* name, const E& value, typename NameList<E>::Self names, Doc meaning, bool optional = false) {
    const char* spelled = NameIn(names, value);
    Row(name, "", CodeNames(names), optional ? Code(spelled ? spelled : "") : "required", meaning);
  }
  void Text(const char* name, const std::string& value, Doc meaning, bool optional = false);
  void TextMap(const char* name, const TextPairs&, Doc meaning);
  void Custom(const char* name, const char* form, Doc meaning, bool optional = false) {
    Row(name, "", form, optional ? "optional" : "required", meaning);
  }
  template <class F>
  void Group(const char* name, Doc meaning, F&& fields, bool optional = false) {
    Row(name, "", "a map", optional ? "optional" : "required", meaning);
    prefix_.push_back(prefix_.back() + name + ".");
    fields();
    prefix_.pop_back();
  }
  /// Its fields as a default-constructed T's.
  template <class T>
  void OptionalGroup(const char* name, Doc meaning, const std::optional<T>&) {
    const T element{};
    Group(name, meaning, [&] { T::VisitFields(element, *this); }, true);
  }
  template <class T>
  void List(const char* name, const std::vector<T>&, std::size_t least, std::size_t most, Doc meaning) {
    Row(name, "", ListRange(least, most), "required", meaning);
    prefix_.push_back(prefix_.back() + name + "[].");
    const T element{};
    T::VisitFields(element, *this);
    prefix_.pop_back();
  }
  /// The rows so far (ReferenceTable adds the header).
  const std::string& Rows() const noexcept { return rows_; }

 private:
  static std::string Code(const std::string& text);
  static std::string ListRange(std::size_t least, std::size_t most);
  void Row(const char* name, const std::string& unit, const std::string& range, const std::string& fallback,
           Doc meaning);
  std::vector<std::string> prefix_;
  std::string rows_;
};

// --- One call for each use of a description -----------------------------------------------------
// `describe(object, visitor)` is T::VisitFields by default, or any generic callable that visits
// part of an object (a section of a larger file).

/// Reads `object`'s fields from `map` (FieldReader, then Finish).
template <class T, class Describe>
void ReadFields(const YAML::Node& map, T& object, Describe&& describe, const std::string& source,
                const std::string& where) {
  FieldReader reader(map, source, where);
  describe(object, reader);
  reader.Finish();
}
template <class T>
void ReadFields(const YAML::Node& map, T& object, const std::string& source, const std::string& where) {
  ReadFields(map, object, [](auto& o, auto& v) { T::VisitFields(o, v); }, source, where);
}

/// Checks `object`'s fields against their bounds (FieldChecker).
template <class T, class Describe>
void CheckFields(const T& object, Describe&& describe, const std::string& source, const std::string& where) {
  FieldChecker checker(source, where);
  describe(object, checker);
}
template <class T>
void CheckFields(const T& object, const std::string& source, const std::string& where) {
  CheckFields(object, [](auto& o, auto& v) { T::VisitFields(o, v); }, source, where);
}

/// `object`'s fields as YAML lines at `indent` (FieldWriter).
template <class T, class Describe>
std::string WriteFields(const T& object, Describe&& describe, int indent) {
  FieldWriter writer(indent);
  describe(object, writer);
  return writer.text();
}
template <class T>
std::string WriteFields(const T& object, int indent) {
  return WriteFields(object, [](auto& o, auto& v) { T::VisitFields(o, v); }, indent);
}

/// `object`'s fields as a JSON object (FieldJson).
template <class T>
nlohmann::json FieldsToJson(const T& object) {
  FieldJson json;
  T::VisitFields(object, json);
  return json.json();
}

/// A Markdown table of reference rows (FieldsReference) under the header field | unit | range |
/// default | meaning.
std::string ReferenceTable(const std::string& rows);

/// The reference rows of T's fields as a default T has them (FieldDoc), paths prefixed by `where`.
template <class T, class Describe>
std::string FieldsReference(Describe&& describe, const std::string& where = "") {
  const T object{};
  FieldDoc doc(where);
  describe(object, doc);
  return doc.Rows();
}
/// The reference rows of T::VisitFields.
template <class T>
std::string SelfReference(const std::string& where = "") {
  return FieldsReference<T>([](auto& o, auto& v) { T::VisitFields(o, v); }, where);
}

}  // namespace brachio::yaml
