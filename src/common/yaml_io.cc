#include "common/yaml_io.h"

#include "brachio/common/suggest.h"

#include "brachio/io/read_file.h"

#include <fmt/format.h>
#include <sys/stat.h>

#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <set>
#include <sstream>

namespace brachio::yaml {

namespace {

// The line (from 1) where a second YAML document starts, or 0. A document marker ("---" or
// "...", alone or before a space) is only ever at the start of a line, even inside a block or
// quoted scalar, so the lines tell: the first document begins at its first "---" or content,
// and a later "---", or anything but comments after a "...", is a second one. (yaml-cpp's
// LoadAll can loop on some malformed input; the text is scanned instead.)
int SecondDocumentLine(std::string_view text) {
  const auto marker = [](std::string_view line, const char* mark) {
    return line.substr(0, 3) == mark && (line.size() == 3 || line[3] == ' ' || line[3] == '\t');
  };
  bool started = false, ended = false;
  int number = 0;
  for (std::size_t begin = 0; begin <= text.size();) {
    std::size_t end = text.find('\n', begin);
    if (end == std::string_view::npos) end = text.size();
    std::string_view line = text.substr(begin, end - begin);
    begin = end + 1;
    ++number;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    if (marker(line, "---")) {
      if (started || ended) return number;
      started = true;
      continue;
    }
    if (marker(line, "...")) {
      ended = true;
      continue;
    }
    const std::size_t first = line.find_first_not_of(" \t");
    if (first == std::string_view::npos || line[first] == '#') continue;  // blank or a comment
    if (!started && line[0] == '%') continue;                            // a directive
    if (ended) return number;
    started = true;
  }
  return 0;
}

}  // namespace

YAML::Node Parse(std::string_view text, const std::string& source) {
  // A brachio file is one document: a second one (after '---' or '...') would be ignored.
  if (const int line = SecondDocumentLine(text)) {
    throw InputError(source, fmt::format("line {}", line),
                     "a second YAML document (a brachio file holds one; nothing may follow '...' or a second '---')");
  }
  try {
    return YAML::Load(std::string(text));
  } catch (const YAML::Exception& e) {
    throw InputError(source, fmt::format("line {}, column {}", e.mark.line + 1, e.mark.column + 1),
                     fmt::format("YAML syntax error: {}", e.msg));
  }
}

// yaml-cpp would silently keep the first of two equal keys; YAML requires them unique.
void RejectUnknownKeys(const YAML::Node& node, const std::vector<std::string>& allowed_list, const std::string& source,
                       const std::string& where) {
  const std::set<std::string> allowed(allowed_list.begin(), allowed_list.end());
  std::set<std::string> seen;
  for (const auto& kv : node) {
    if (!kv.first.IsScalar()) {
      throw InputError(source, where.empty() ? "key" : where.substr(0, where.size() - 1),
                       fmt::format("line {}: keys must be plain names", kv.first.Mark().line + 1));
    }
    const std::string key = kv.first.Scalar();
    if (!seen.insert(key).second) {
      throw InputError(source, where + key,
                       fmt::format("given twice (line {}); each key may appear once", kv.first.Mark().line + 1));
    }
    if (allowed.count(key) == 0) {
      std::string list;
      for (const auto& a : allowed_list) list += (list.empty() ? "" : ", ") + a;
      // A map built in memory (not read from a file) has no line to point at.
      const std::string line = kv.first.Mark().is_null() || kv.first.Mark().line < 0
                                   ? std::string()
                                   : fmt::format("line {}; ", kv.first.Mark().line + 1);
      throw InputError(source, where + key,
                       fmt::format("unknown key{} ({}expected one of: {})", DidYouMean(key, allowed_list), line, list));
    }
  }
}

double ReadQuantity(const YAML::Node& map, const char* key, Unit unit, const std::string& source,
                    const std::string& where) {
  const YAML::Node node = map[key];
  const std::string field = where + key;
  if (!node) throw InputError(source, field, fmt::format("missing (expected a number with unit '{}')", UnitName(unit)));
  if (!node.IsScalar()) {
    throw InputError(source, field,
                     fmt::format("expected a number with unit '{}' (line {})", UnitName(unit), node.Mark().line + 1));
  }
  return ParseQuantity(node.Scalar(), unit, source, field);
}

std::size_t FirstNonUtf8(std::string_view text) noexcept {
  std::size_t i = 0;
  while (i < text.size()) {
    const auto byte = [&](std::size_t k) { return static_cast<unsigned char>(text[k]); };
    const unsigned char lead = byte(i);
    if (lead < 0x80) {
      ++i;
      continue;
    }
    // The sequence's length and the smallest code point it may encode (longer is overlong).
    std::size_t length = 0;
    std::uint32_t code = 0, smallest = 0;
    if ((lead & 0xE0) == 0xC0) {
      length = 2, code = lead & 0x1Fu, smallest = 0x80;
    } else if ((lead & 0xF0) == 0xE0) {
      length = 3, code = lead & 0x0Fu, smallest = 0x800;
    } else if ((lead & 0xF8) == 0xF0) {
      length = 4, code = lead & 0x07u, smallest = 0x10000;
    } else {
      return i;  // a continuation byte or 0xF8..0xFF where a sequence should start
    }
    if (i + length > text.size()) return i;
    for (std::size_t k = 1; k < length; ++k) {
      if ((byte(i + k) & 0xC0) != 0x80) return i;
      code = (code << 6) | (byte(i + k) & 0x3Fu);
    }
    if (code < smallest || code > 0x10FFFF || (code >= 0xD800 && code <= 0xDFFF)) return i;
    if ((code >= 0xFDD0 && code <= 0xFDEF) || (code & 0xFFFE) == 0xFFFE) return i;
    i += length;
  }
  return std::string_view::npos;
}

void RequireUtf8(std::string_view text, const std::string& source, const std::string& field) {
  const std::size_t bad = FirstNonUtf8(text);
  if (bad == std::string_view::npos) return;
  throw InputError(source, field,
                   fmt::format("not UTF-8 text (byte {} of it, 0x{:02X}); brachio reads and writes UTF-8", bad + 1,
                               static_cast<unsigned char>(text[bad])));
}

std::string ReadText(const YAML::Node& map, const char* key, const std::string& source, const std::string& where,
                     bool required) {
  const YAML::Node node = map[key];
  if (!node) {
    if (required) throw InputError(source, where + key, "missing (expected a string)");
    return "";
  }
  if (!node.IsScalar()) throw InputError(source, where + key, fmt::format("expected a string (line {})", node.Mark().line + 1));
  RequireUtf8(node.Scalar(), source, where + key);
  return node.Scalar();
}

YAML::Node RequireMap(const YAML::Node& parent, const char* key, const std::string& source, const std::string& where) {
  const YAML::Node node = parent[key];
  if (!node) throw InputError(source, where + key, "missing (expected a map)");
  if (!node.IsMap()) throw InputError(source, where + key, fmt::format("expected a map (line {})", node.Mark().line + 1));
  return node;
}

std::string ReadFileText(const std::string& path, const std::string& what) {
  return io::ReadRegularFile(path, what, kMaxFileBytes);
}

// --- FieldReader -------------------------------------------------------------------------------

FieldReader::FieldReader(const YAML::Node& map, std::string source, std::string where) : source_(std::move(source)) {
  levels_.push_back({map, std::move(where), {}, {}, {}});
}

void FieldReader::Quantity(const char* name, double& value, Unit unit, const Bounds&, Doc, bool optional) {
  Known(name);
  const YAML::Node node = Current()[name];
  if (!node) {
    if (!optional) Missing(name, fmt::format("a number with unit '{}'", UnitName(unit)));
    return;
  }
  value = ReadQuantity(Current(), name, unit, source_, Where());
}

void FieldReader::Text(const char* name, std::string& value, Doc, bool optional) {
  Known(name);
  if (!Current()[name]) {
    if (!optional) Missing(name, "a string");
    return;
  }
  value = ReadText(Current(), name, source_, Where(), true);
}

void FieldReader::TextMap(const char* name, TextPairs& value, Doc) {
  Known(name);
  const YAML::Node node = Current()[name];
  if (!node) return;
  const std::string field = Where() + name;
  if (!node.IsMap()) throw InputError(source_, field, "expected a map of texts (key: text)");
  value.clear();
  for (const auto& item : node) {
    const std::string key = item.first.IsScalar() ? item.first.Scalar() : "";
    if (key.empty()) throw InputError(source_, field, "expected text keys");
    RequireUtf8(key, source_, field);
    for (const auto& [seen, text] : value) {
      if (seen == key) throw InputError(source_, field + "." + key, "given twice");
    }
    if (!item.second.IsScalar()) throw InputError(source_, field + "." + key, "expected a text");
    RequireUtf8(item.second.Scalar(), source_, field + "." + key);
    value.emplace_back(key, item.second.Scalar());
  }
}

void FieldReader::CheckListNode(const YAML::Node& node, const std::string& field, const char* name,
                                const std::string& of, std::size_t most) const {
  if (!node.IsSequence()) throw InputError(source_, field, "expected a list of " + of);
  if (node.size() > most) {
    throw InputError(source_, field, fmt::format("{} {}: expected at most {}", node.size(), name, most));
  }
}

void FieldReader::Missing(const char* name, const std::string& expected) {
  Level& level = levels_.back();
  if (level.missing_field.empty()) {
    level.missing_field = level.where + name;
    level.missing_expected = expected;
  }
}

void FieldReader::EndLevel() {
  const Level level = levels_.back();
  levels_.pop_back();
  RejectUnknownKeys(level.node, level.known, source_, level.where);
  if (!level.missing_field.empty()) {
    throw InputError(source_, level.missing_field, fmt::format("missing (expected {})", level.missing_expected));
  }
}

void FieldReader::Finish() {
  while (!levels_.empty()) EndLevel();
}

std::string Quoted(const std::string& text) {
  YAML::Emitter e;
  e << YAML::DoubleQuoted << text;
  return e.c_str();
}

// --- FieldChecker, FieldWriter -------------------------------------------------------------------

void FieldChecker::Quantity(const char* name, double value, Unit unit, const Bounds& bounds, Doc, bool) const {
  if (!std::isfinite(value)) {
    throw InputError(source_, where_.back() + name,
                     fmt::format("{} is not a finite number (expected {})", FormatNumber(value), bounds.Describe(unit)));
  }
  if (!bounds.Contains(value)) {
    throw InputError(source_, where_.back() + name,
                     fmt::format("{} is out of range (expected {})", FormatNumber(value), bounds.Describe(unit)));
  }
  if (!bounds.Plausible(value)) {
    const std::string u = unit == Unit::kDimensionless ? "" : " " + std::string(UnitName(unit));
    const bool small = value != 0.0 && std::fabs(value) < bounds.plausible_least;
    throw InputError(source_, where_.back() + name,
                     small ? fmt::format("{}{} is implausible (expected at least {}{}{})", FormatNumber(value), u,
                                         FormatNumber(bounds.plausible_least), u, bounds.Contains(0.0) ? ", or 0" : "")
                           : fmt::format("{}{} is implausible (expected at most {}{})", FormatNumber(value), u,
                                         FormatNumber(bounds.plausible), u));
  }
}

void FieldChecker::CheckCount(const char* name, std::size_t count, std::size_t least, std::size_t most,
                              const std::string& of) const {
  const std::string field = where_.back() + name;
  if (count == 0 && least > 0) {
    throw InputError(source_, field, fmt::format("empty (expected at least {} {})", least == 1 ? "one" : std::to_string(least), of));
  }
  if (count < least) throw InputError(source_, field, fmt::format("{} {}: expected at least {}", count, name, least));
  if (count > most) throw InputError(source_, field, fmt::format("{} {}: expected at most {}", count, name, most));
}

void FieldWriter::Quantity(const char* name, double value, Unit unit, const Bounds&, Doc meaning, bool) {
  Line(name, FormatQuantity(value, unit), meaning);
}

void FieldWriter::Text(const char* name, const std::string& value, Doc meaning, bool optional) {
  if (optional && value.empty()) return;
  Line(name, Quoted(value), meaning);
}

void FieldWriter::TextMap(const char* name, const TextPairs& value, Doc meaning) {
  if (value.empty()) return;
  Line(name, "", meaning);
  for (const auto& [key, text] : value) out_ += pad_ + "  " + Quoted(key) + ": " + Quoted(text) + "\n";
}

std::string FieldWriter::ListItem(std::string lines) const {
  // The element was written at pad_ + 4 spaces; its first key moves left under "- ".
  lines[pad_.size() + 2] = '-';
  return lines;
}

void FieldWriter::Line(const char* name, const std::string& value, Doc meaning) {
  out_ += pad_ + name + ":";
  if (!value.empty()) out_ += " " + value;
  if (meaning.in_files && *meaning.text) out_ += std::string("  # ") + meaning.text;
  out_ += "\n";
}

void FieldSummary::Quantity(const char* name, double value, Unit unit, const Bounds&, Doc, bool) {
  Item(name, unit == Unit::kDimensionless ? FormatNumber(value)
                                          : FormatNumber(value) + " " + std::string(UnitName(unit)));
}

void FieldSummary::Item(const char* name, const std::string& value) {
  out_ += (out_.empty() ? "" : ", ") + (prefix_.empty() ? std::string() : prefix_.back()) + name + " " + value;
}

void FieldJson::TextMap(const char* name, const TextPairs& value, Doc) {
  nlohmann::json map = nlohmann::json::object();
  for (const auto& [key, text] : value) map[key] = text;
  Top()[name] = std::move(map);
}

// --- FieldDoc ----------------------------------------------------------------------------------

std::string FieldDoc::Code(const std::string& text) { return "`" + text + "`"; }

std::string FieldDoc::ListRange(std::size_t least, std::size_t most) {
  return fmt::format("a list of {} to {} maps", least, most);
}

void FieldDoc::Row(const char* name, const std::string& unit, const std::string& range, const std::string& fallback,
                   Doc meaning) {
  // A '|' inside a cell would end it.
  auto cell = [](std::string text) {
    std::string out;
    for (const char c : text) out += c == '|' ? std::string("\\|") : std::string(1, c);
    return out;
  };
  rows_ += fmt::format("| `{}{}` | {} | {} | {} | {} |\n", prefix_.back(), name, cell(unit), cell(range), cell(fallback),
                       cell(meaning.text));
}

void FieldDoc::Quantity(const char* name, double value, Unit unit, const Bounds& bounds, Doc meaning,
                        bool optional) {
  const std::string u = unit == Unit::kDimensionless ? std::string("") : Code(std::string(UnitName(unit)));
  Row(name, u, bounds.DescribeWithPlausible(unit), optional ? Code(FormatQuantity(value, unit)) : "required", meaning);
}

void FieldDoc::Text(const char* name, const std::string& value, Doc meaning, bool optional) {
  Row(name, "", "text", optional ? (value.empty() ? std::string("none") : Code(value)) : "required", meaning);
}

void FieldDoc::TextMap(const char* name, const TextPairs&, Doc meaning) {
  Row(name, "", "a map of texts", "none", meaning);
}

std::string ReferenceTable(const std::string& rows) {
  return "| field | unit | range | default | meaning |\n|---|---|---|---|---|\n" + rows;
}

}  // namespace brachio::yaml
