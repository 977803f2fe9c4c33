#pragma once
/// @file A numeric table and its CSV form (a header line, then rows, full double precision).

#include <string>
#include <vector>

namespace brachio::io {

struct Table {
  std::vector<std::string> columns;
  std::vector<std::vector<double>> rows;
};

/// The CSV text of a table: header, then one line per row with round-trip precision.
std::string ToCsv(const Table& table);

/// Writes the table to `path` atomically.
void WriteCsv(const std::string& path, const Table& table);

/// Reads a CSV file with a header line of column names and numeric rows. Throws InputError.
Table ReadCsv(const std::string& path);

}  // namespace brachio::io
