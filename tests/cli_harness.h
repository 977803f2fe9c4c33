#pragma once
// What the command-line tests share: running `brachio` in a directory with stdout and stderr
// captured in files outside it (so stderr is never a terminal), under a 120 s timeout, and
// reading files back. BRACHIO_CLI and BRACHIO_SOURCE_DIR come from tests/CMakeLists.txt.

#include <gtest/gtest.h>

#include <sys/wait.h>

#include <chrono>
#include <unistd.h>
#include <sstream>
#include <cmath>
#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <ostream>
#include <string>
#include <vector>

namespace brachio::testing {

using Args = std::vector<std::string>;

inline std::string ReadText(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

inline void WriteText(const std::filesystem::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

/// A shell single-quoted word.
inline std::string Quote(const std::string& s) {
  std::string out = "'";
  for (const char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

/// A fixture under tests/data.
inline std::string Data(const std::string& name) {
  return std::string(BRACHIO_SOURCE_DIR) + "/tests/data/" + name;
}

struct CliResult {
  int exit_code = -1;
  bool signaled = false;  ///< killed by a signal or by the timeout
  std::string out, err, command;
  double seconds = 0.0;   ///< wall time of the command
};

inline std::ostream& operator<<(std::ostream& os, const CliResult& r) {
  return os << "$ " << r.command << "\nexit " << r.exit_code << (r.signaled ? " (signal)" : "") << "\n--- stdout\n"
            << r.out.substr(0, 3000) << "\n--- stderr\n"
            << r.err.substr(0, 3000);
}

/// Runs `program args...` in `dir`; stdout and stderr go to files in `capture`.
inline CliResult RunProgram(const std::string& program, const std::filesystem::path& dir,
                            const std::filesystem::path& capture, const Args& args) {
  CliResult r;
  std::string command = Quote(program);
  for (const auto& a : args) command += " " + Quote(a);
  r.command = command;
  const std::filesystem::path out = capture / "stdout", err = capture / "stderr";
  const std::string shell = "cd " + Quote(dir.string()) + " && timeout 120 " + command + " >" + Quote(out.string()) +
                            " 2>" + Quote(err.string());
  const auto start = std::chrono::steady_clock::now();
  const int status = std::system(shell.c_str());
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (status != -1 && WIFEXITED(status)) {
    r.exit_code = WEXITSTATUS(status);
    // The shell reports a child killed by a signal as 128 + signal; timeout as 124.
    r.signaled = r.exit_code > 128 || r.exit_code == 124;
  } else {
    r.signaled = true;
  }
  r.out = ReadText(out);
  r.err = ReadText(err);
  return r;
}

/// Runs `brachio args...` in `dir`; stdout and stderr go to files in `capture`.
inline CliResult RunBrachio(const std::filesystem::path& dir, const std::filesystem::path& capture, const Args& args) {
  return RunProgram(BRACHIO_CLI, dir, capture, args);
}

/// A CSV file's text as header, cells and numbers (strtod of each cell; "nan" parses as NaN).
struct CsvText {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> cells;
  std::vector<std::vector<double>> rows;  ///< the cells as numbers (NaN where a cell is not one)
  int Column(const std::string& name) const {
    for (std::size_t i = 0; i < header.size(); ++i) {
      if (header[i] == name) return static_cast<int>(i);
    }
    return -1;
  }
  /// The number in `column` of `row`; a failure if the column is missing or the cell not a number.
  double Number(std::size_t row, const std::string& column) const {
    const int c = Column(column);
    EXPECT_GE(c, 0) << column;
    if (c < 0) return std::nan("");
    const std::string& cell = cells.at(row).at(static_cast<std::size_t>(c));
    char* end = nullptr;
    const double v = std::strtod(cell.c_str(), &end);
    EXPECT_EQ(*end, '\0') << "not a number: '" << cell << "'";
    return v;
  }
};

/// Parses CSV text (empty cells kept); every row must be as wide as the header, and with `numeric` every cell must
/// be a number (both checked as test failures).
inline CsvText ParseCsv(const std::string& text, bool numeric = true) {
  CsvText csv;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    // Split at every comma, keeping empty cells (a run log's truth columns are empty over UDP).
    std::vector<std::string> cells(1);
    for (const char c : line) {
      if (c == ',') {
        cells.emplace_back();
      } else {
        cells.back() += c;
      }
    }
    if (csv.header.empty()) {
      csv.header = cells;
      continue;
    }
    EXPECT_EQ(cells.size(), csv.header.size()) << line;
    std::vector<double> row;
    for (const auto& c : cells) {
      char* end = nullptr;
      const double v = std::strtod(c.c_str(), &end);
      const bool is_number = !c.empty() && *end == '\0';
      if (numeric) {
        EXPECT_TRUE(is_number) << "not a number: '" << c << "' in line: " << line;
      }
      row.push_back(is_number ? v : std::nan(""));
    }
    csv.cells.push_back(std::move(cells));
    csv.rows.push_back(std::move(row));
  }
  return csv;
}

/// A fixture for command-line tests: a fresh work directory per test (where the command runs and
/// writes) and a capture directory beside it for stdout and stderr, both removed afterwards.
class CliTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    root_ = std::filesystem::temp_directory_path() / ("brachio_" + std::string(info->test_suite_name()) + "_" +
                                                      info->name() + "_" + std::to_string(::getpid()));
    std::filesystem::remove_all(root_);
    work_ = root_ / "work";
    capture_ = root_ / "capture";
    std::filesystem::create_directories(work_);
    std::filesystem::create_directories(capture_);
  }
  void TearDown() override {
    std::error_code ignored;
    std::filesystem::remove_all(root_, ignored);
  }

  /// Runs `brachio args...` in the work directory.
  CliResult Run(const Args& args) { return RunBrachio(work_, capture_, args); }

  /// Files in the work directory, recursively, relative to it, sorted.
  std::vector<std::string> WorkFiles() const {
    std::vector<std::string> names;
    for (const auto& e : std::filesystem::recursive_directory_iterator(work_)) {
      names.push_back(std::filesystem::relative(e.path(), work_).string());
    }
    std::sort(names.begin(), names.end());
    return names;
  }

  std::filesystem::path root_, work_, capture_;
};

/// What bad input must look like: exit 2, exactly one stderr line "error: ..." naming each of
/// `mentions`, nothing on stdout. (Whether files were written is for the caller to check.)
inline void ExpectBadInputResult(const CliResult& r, const std::vector<std::string>& mentions) {
  EXPECT_FALSE(r.signaled) << r;
  EXPECT_EQ(r.exit_code, 2) << r;
  ASSERT_FALSE(r.err.empty()) << r;
  EXPECT_EQ(r.err.rfind("error: ", 0), 0u) << r;
  EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << "stderr is not exactly one line\n" << r;
  EXPECT_TRUE(r.out.empty()) << "bad input printed on stdout\n" << r;
  for (const auto& m : mentions) EXPECT_NE(r.err.find(m), std::string::npos) << "'" << m << "' not in\n" << r;
}

}  // namespace brachio::testing
