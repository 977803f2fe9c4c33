#include "brachio/io/csv.h"

#include <fmt/compile.h>
#include <fmt/format.h>

#include <charconv>
#include <cmath>
#include <sstream>

#include "brachio/common/error.h"
#include "brachio/io/atomic_file.h"
#include "brachio/io/read_file.h"

namespace brachio::io {

std::string ToCsv(const Table& table) {
  std::string out;
  for (std::size_t c = 0; c < table.columns.size(); ++c) {
    out += (c ? "," : "") + table.columns[c];
  }
  out += '\n';
  for (const auto& row : table.rows) AppendCsvRow(out, row.data(), row.size());
  return out;
}

void AppendCsvRow(std::string& out, const double* values, std::size_t count) {
  for (std::size_t c = 0; c < count; ++c) {
    if (c) out += ',';
    if (!std::isfinite(values[c])) continue;
    char cell[32];  // the shortest round-trip form of a double has at most 24 characters
    out.append(cell, fmt::format_to(cell, FMT_COMPILE("{}"), values[c]));
  }
  out += '\n';
}

void WriteCsv(const std::string& path, const Table& table) { WriteFileAtomically(path, ToCsv(table)); }

TextTable ReadCsvText(const std::string& path) {
  std::istringstream in(ReadRegularFile(path, "CSV"));
  TextTable table;
  std::string line;
  int line_number = 0;
  while (std::getline(in, line)) {
    ++line_number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    // Split on every comma, keeping empty cells (a trailing ",," is two empty cells).
    std::vector<std::string> cells;
    std::size_t begin = 0;
    for (std::size_t comma = line.find(','); comma != std::string::npos; comma = line.find(',', begin)) {
      cells.push_back(line.substr(begin, comma - begin));
      begin = comma + 1;
    }
    cells.push_back(line.substr(begin));
    if (table.columns.empty()) {
      table.columns = std::move(cells);
      continue;
    }
    if (cells.size() != table.columns.size()) {
      throw InputError(path, fmt::format("line {}", line_number),
                       fmt::format("expected {} columns, got {}", table.columns.size(), cells.size()));
    }
    table.rows.push_back(std::move(cells));
    table.line_numbers.push_back(line_number);
  }
  if (table.columns.empty()) throw InputError(path, "", "empty CSV file (expected a header line)");
  return table;
}

int TextTable::Column(const std::string& name) const noexcept {
  for (std::size_t c = 0; c < columns.size(); ++c) {
    if (columns[c] == name) return static_cast<int>(c);
  }
  return -1;
}

double ParseCsvNumber(const TextTable& table, std::size_t row, std::size_t column, const std::string& path,
                      bool finite) {
  const std::string& cell = table.rows[row][column];
  double value = 0.0;
  const char* first = cell.data();
  const char* last = first + cell.size();
  const auto [ptr, ec] = std::from_chars(first, last, value);
  if (cell.empty() || ec != std::errc() || ptr != last) {
    throw InputError(path, fmt::format("line {}, column {}", table.line_numbers[row], table.columns[column]),
                     fmt::format("'{}' is not a number", cell));
  }
  if (finite && !std::isfinite(value)) {
    throw InputError(path, fmt::format("line {}, column {}", table.line_numbers[row], table.columns[column]),
                     fmt::format("'{}' is not a finite number", cell));
  }
  return value;
}

Table ReadCsv(const std::string& path) {
  const TextTable text = ReadCsvText(path);
  Table table;
  table.columns = text.columns;
  table.rows.reserve(text.rows.size());
  for (std::size_t r = 0; r < text.rows.size(); ++r) {
    std::vector<double> row(text.columns.size());
    for (std::size_t c = 0; c < row.size(); ++c) row[c] = ParseCsvNumber(text, r, c, path);
    table.rows.push_back(std::move(row));
  }
  return table;
}

}  // namespace brachio::io
