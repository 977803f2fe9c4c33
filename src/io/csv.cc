#include "brachio/io/csv.h"

#include <fmt/format.h>

#include <charconv>
#include <fstream>
#include <sstream>

#include "brachio/common/error.h"
#include "brachio/io/atomic_file.h"

namespace brachio::io {

std::string ToCsv(const Table& table) {
  std::string out;
  for (std::size_t c = 0; c < table.columns.size(); ++c) {
    out += (c ? "," : "") + table.columns[c];
  }
  out += '\n';
  for (const auto& row : table.rows) {
    for (std::size_t c = 0; c < row.size(); ++c) {
      if (c) out += ',';
      out += fmt::format("{}", row[c]);
    }
    out += '\n';
  }
  return out;
}

void WriteCsv(const std::string& path, const Table& table) { WriteFileAtomically(path, ToCsv(table)); }

Table ReadCsv(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError(path, "", "cannot open CSV file (no such file or not readable)");
  Table table;
  std::string line;
  int line_number = 0;
  while (std::getline(in, line)) {
    ++line_number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    std::vector<std::string> cells;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) cells.push_back(cell);
    if (table.columns.empty()) {
      table.columns = cells;
      continue;
    }
    if (cells.size() != table.columns.size()) {
      throw InputError(path, fmt::format("line {}", line_number),
                       fmt::format("expected {} columns, got {}", table.columns.size(), cells.size()));
    }
    std::vector<double> row(cells.size());
    for (std::size_t c = 0; c < cells.size(); ++c) {
      const char* first = cells[c].data();
      const char* last = first + cells[c].size();
      const auto [ptr, ec] = std::from_chars(first, last, row[c]);
      if (ec != std::errc() || ptr != last) {
        throw InputError(path, fmt::format("line {}, column {}", line_number, table.columns[c]),
                         fmt::format("'{}' is not a number", cells[c]));
      }
    }
    table.rows.push_back(std::move(row));
  }
  if (table.columns.empty()) throw InputError(path, "", "empty CSV file (expected a header line)");
  return table;
}

}  // namespace brachio::io
