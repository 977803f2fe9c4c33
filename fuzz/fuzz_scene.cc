// Fuzz target: the CSV readers behind `brachio animate` and `brachio stroboscope`: io::ReadCsvText
// and io::ReadCsv, then viz::LoadScene, which tells a `brachio run` log from a `brachio
// simulate` trajectory by its columns (checked against table1's links). The input is written to
// an in-memory file. Accepted tables are rectangular; accepted scenes have finite poses in
// increasing time.

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>

#include "brachio/io/csv.h"
#include "brachio/model/model_io.h"
#include "brachio/viz/robot_figure.h"
#include "fuzz_util.h"

namespace {

using namespace brachio;

void RequireFiniteVector(const viz::Vector2& v, const char* what) {
  fuzz::RequireFinite(v.x(), what);
  fuzz::RequireFinite(v.y(), what);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static fuzz::InputFile file;
  static const model::RobotModel table1 = model::LoadModel("table1");
  const std::string& path = file.Write(data, size);

  std::optional<io::TextTable> text;
  if (fuzz::ParsesOrRefuses([&] { text = io::ReadCsvText(path); }, "io::ReadCsvText")) {
    fuzz::Require(!text->columns.empty(), "an accepted CSV has a header");
    fuzz::Require(text->line_numbers.size() == text->rows.size(), "one line number per row");
    for (std::size_t r = 0; r < text->rows.size(); ++r) {
      fuzz::Require(text->rows[r].size() == text->columns.size(), "every row as wide as the header");
      fuzz::Require(r == 0 || text->line_numbers[r] > text->line_numbers[r - 1], "line numbers increase");
    }
  }
  std::optional<io::Table> numbers;
  if (fuzz::ParsesOrRefuses([&] { numbers = io::ReadCsv(path); }, "io::ReadCsv")) {
    for (const auto& row : numbers->rows) fuzz::Require(row.size() == numbers->columns.size(), "ReadCsv rows as wide as the header");
  }

  std::optional<viz::RobotScene> scene;
  if (!fuzz::ParsesOrRefuses([&] { scene = viz::LoadScene(path, table1.parameters, {}); }, "viz::LoadScene")) return 0;
  fuzz::Require(!scene->poses.empty(), "an accepted scene has poses");
  fuzz::Require(!scene->bars.empty(), "an accepted scene has the pivot's bar");
  for (const auto& b : scene->bars) RequireFiniteVector(b, "bar");
  for (std::size_t i = 0; i < scene->poses.size(); ++i) {
    const viz::RobotPose& pose = scene->poses[i];
    fuzz::RequireFinite(pose.t, "pose.t");
    fuzz::RequireFinite(pose.theta1, "pose.theta1");
    fuzz::RequireFinite(pose.theta2, "pose.theta2");
    RequireFiniteVector(pose.pivot, "pose.pivot");
    fuzz::Require(pose.pivot_arm == 0 || pose.pivot_arm == 1, "pivot arm is A or B");
    fuzz::Require(i == 0 || pose.t >= scene->poses[i - 1].t, "poses in increasing time");
  }
  return 0;
}
