#pragma once
/// @file What a notebook needs besides the library: where its outputs go, and a record of its
/// results for the report.
///
/// A notebook is a C++ program whose `//!` comments are its text (Markdown) and whose code calls
/// brachio::core. Running it writes its figures (SVG and PNG, through gnuplot), animations and
/// data into the output directory, and `<id>.json`: every number, table and figure it
/// produced, under a key. `brachio-report` then reads the notebook's source for its text,
/// replaces `{{key}}` (a number with its unit, or words), `{{key:bare}}` (the number alone),
/// `{{table:key}}` and `{{figure:key}}` with what the run recorded, and writes the report. So
/// the text never carries a number typed by hand: every figure in it comes from a run.

#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "brachio/io/csv.h"

namespace brachio::notebook {

struct Options {
  std::string out_dir = "report";
  bool fast = false;  ///< smaller grids and fewer seeds, for CI
};

/// `--out DIR` and `--fast`; anything else prints one error line and exits 2.
Options ParseArguments(int argc, char** argv);

class Notebook {
 public:
  /// `id` names the outputs (`<id>.json`, `<id>-<key>.svg`, ...); the directory is created.
  Notebook(std::string id, const Options& options);

  bool fast() const noexcept { return options_.fast; }
  /// A path in the output directory for `<id>-<name>`.
  std::string Path(const std::string& name) const;

  /// A number for the text: `{{key}}` prints it with `decimals` decimals and its unit.
  double Number(const std::string& key, double value, const std::string& unit, int decimals);
  /// Words for the text (a verdict, a list of names): `{{key}}`.
  void Words(const std::string& key, const std::string& text);
  /// A Markdown table for `{{table:key}}`: a header row and rows of cells.
  void Table(const std::string& key, const std::vector<std::string>& header,
             const std::vector<std::vector<std::string>>& rows);
  /// Writes `table` as `<id>-<key>.csv` and returns it as a gnuplot datablock named `$key`.
  std::string Data(const std::string& key, const io::Table& table);

  /// A figure for `{{figure:key}}`: `draw` is called with a .svg and then a .png path.
  /// `headline` (e.g. "ladder-swing.png") also copies the PNG to docs/images under that name
  /// when the report is built with --docs.
  void Figure(const std::string& key, const std::string& caption, const std::function<void(const std::string&)>& draw,
              const std::string& headline = "");
  /// A figure from a gnuplot script whose first line is `@TERMINAL@` (replaced by the terminal
  /// for the path) and which sets `set output '@OUTPUT@'`.
  void GnuplotFigure(const std::string& key, const std::string& caption, const std::string& script, int width,
                     int height, const std::string& headline = "");
  /// An animation (a GIF written by `draw` at the path it is given) for `{{figure:key}}`.
  void Animation(const std::string& key, const std::string& caption, const std::function<void(const std::string&)>& draw,
                 const std::string& headline = "");

  /// A row of the report's table of our numbers beside the paper's: `ours_key` is a recorded
  /// number or words; `explanation` is Markdown and may use `{{key}}` too.
  void Compare(const std::string& quantity, const std::string& ours_key, const std::string& paper,
               const std::string& explanation);

  /// Writes `<id>.json` (a notebook that stops early leaves none, so no report is built from it).
  void Finish();

 private:
  std::string id_;
  Options options_;
  nlohmann::json record_;
  bool finished_ = false;
};

/// Runs a notebook's body: bad input → one `error:` line and 2, any other failure → 1.
int Main(int argc, char** argv, const std::function<void(const Options&)>& body);

/// Formats a value with a fixed number of decimals ("3.3588").
std::string Fixed(double value, int decimals);

}  // namespace brachio::notebook
