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
/// A value that is not a finite number (a design with no answer, a capture that did not
/// happen) is an empty cell: no output ever holds "nan" or "inf".
std::string ToCsv(const Table& table);

/// Appends one row of `count` values to `out` as ToCsv writes it, newline included.
void AppendCsvRow(std::string& out, const double* values, std::size_t count);

/// Writes the table to `path` atomically.
void WriteCsv(const std::string& path, const Table& table);

/// A CSV file's cells as text: for logs that mix numbers and words (phase names, events).
struct TextTable {
  std::vector<std::string> columns;
  std::vector<std::vector<std::string>> rows;  ///< each as wide as `columns`; empty cells kept
  std::vector<int> line_numbers;               ///< the file line of each row, for messages
  /// Index of the named column, or −1.
  int Column(const std::string& name) const noexcept;
};

/// Reads a CSV file with a header line; every row must have the header's width. Throws
/// InputError naming the file and line.
TextTable ReadCsvText(const std::string& path);

/// The number in one cell; throws InputError naming the file, line and column when it is not
/// one (an empty cell included), or, with `finite`, when it is NaN or infinite.
double ParseCsvNumber(const TextTable& table, std::size_t row, std::size_t column, const std::string& path,
                      bool finite = false);

/// Reads a CSV file with a header line of column names and numeric rows. Throws InputError.
Table ReadCsv(const std::string& path);

}  // namespace brachio::io
