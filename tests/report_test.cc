// The results report (built by the `notebooks` fixture, as the `report` target builds it): its
// numbers are the library's. Each row of the table of our numbers beside the paper's is recomputed here through
// the library, independently of the notebooks, and must read exactly as the report prints it;
// the report keeps no placeholder and names only figures that exist; and brachio-report refuses
// a text whose placeholder no run recorded.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include <unistd.h>

#include "brachio/config/controller_config.h"
#include "brachio/design/ladder.h"
#include "brachio/design/swingup.h"
#include "brachio/model/model_io.h"
#include "brachio/runtime/run.h"

namespace {

namespace fs = std::filesystem;
using namespace brachio;

const fs::path kReport = BRACHIO_REPORT_DIR;

std::string Read(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string Fixed(double v, int decimals) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.*f", decimals, v);
  return buffer;
}

// quantity → the "brachio" cell of the comparison table.
std::map<std::string, std::string> ComparisonTable() {
  std::map<std::string, std::string> rows;
  std::istringstream in(Read(kReport / "index.md"));
  std::string line;
  bool in_table = false;
  while (std::getline(in, line)) {
    if (line.rfind("| quantity | brachio | paper |", 0) == 0) {
      in_table = true;
      continue;
    }
    if (!in_table) continue;
    if (line.empty() || line[0] != '|') break;
    if (line.rfind("|---", 0) == 0) continue;
    std::vector<std::string> cells;
    std::size_t begin = 1;
    for (std::size_t bar = line.find('|', begin); bar != std::string::npos; bar = line.find('|', begin)) {
      std::string c = line.substr(begin, bar - begin);
      c.erase(0, c.find_first_not_of(' '));
      c.erase(c.find_last_not_of(' ') + 1);
      cells.push_back(c);
      begin = bar + 1;
    }
    if (cells.size() >= 2) rows[cells[0]] = cells[1];
  }
  return rows;
}

double Ladder(const std::string& preset, double d) {
  const design::LadderDesign design =
      design::DesignLadder(design::LadderProblemFor(model::LoadModel(preset), d), design::LadderOptions{});
  EXPECT_EQ(design.report.status, design::SolverStatus::kConverged);
  return design.omega;
}

design::SwingUpProblem SwingUp(double ke, double kick_voltage) {
  design::SwingUpProblem p = design::SwingUpProblemFor(model::LoadModel("swingup-tuned"), 0.6, Ladder("swingup-tuned", 0.6));
  p.ke = ke;
  p.energy_ratio = 1.1;
  p.tolerance = 0.02;
  p.horizon = 15.0;
  p.kick.voltage = kick_voltage;
  p.kick.duration = 0.1;
  return p;
}

nlohmann::json Numbers() { return nlohmann::json::parse(Read(kReport / "numbers.json")); }

TEST(Report, IsCompleteAndNamesOnlyFiguresThatExist) {
  ASSERT_TRUE(fs::exists(kReport / "index.md")) << "the notebooks fixture did not build the report";
  ASSERT_TRUE(fs::exists(kReport / "index.html"));
  const std::string md = Read(kReport / "index.md");
  EXPECT_EQ(md.find("{{"), std::string::npos) << "an unfilled placeholder";
  EXPECT_EQ(md.find("fast mode"), std::string::npos) << "the suite checks the full report";
  // Every image the Markdown shows, and every file the HTML names, is in the report directory.
  const std::regex image(R"(!\[[^\]]*\]\(([^)]+)\))");
  int images = 0;
  for (auto it = std::sregex_iterator(md.begin(), md.end(), image); it != std::sregex_iterator(); ++it) {
    EXPECT_TRUE(fs::exists(kReport / (*it)[1].str())) << (*it)[1].str();
    ++images;
  }
  // Figs. 4, 5, 6, 7, 8, 9, the searched swing-up, 10 and 11 (stills and animations), ω(d), the map.
  EXPECT_GE(images, 13);
  const std::string html = Read(kReport / "index.html");
  const std::regex src(R"(src="([^"]+)\")");
  int sources = 0;
  for (auto it = std::sregex_iterator(html.begin(), html.end(), src); it != std::sregex_iterator(); ++it) {
    EXPECT_TRUE(fs::exists(kReport / (*it)[1].str())) << (*it)[1].str();
    ++sources;
  }
  EXPECT_EQ(sources, images);
  EXPECT_EQ(html.find("{{"), std::string::npos);
}

TEST(Report, LadderNumbersAreTheLibrarys) {
  const auto rows = ComparisonTable();
  const double omega = Ladder("table1", 0.6);
  EXPECT_EQ(rows.at("ω, Table 1, d = 0.6 m"), Fixed(omega, 4) + " rad/s");
  EXPECT_EQ(rows.at("π/ω"), Fixed(M_PI / omega, 4) + " s");
  // The paper's value to the printed digits (a regression on the design as well).
  EXPECT_NEAR(omega, 3.36, 0.005);

  // The locomotion time: the runtime controller and the simulated robot, the report's seeds.
  config::ControllerConfig cfg;
  cfg.model = model::LoadModel("table1");
  cfg.ladder = brachio::world::Ladder::Regular(0.6);
  cfg.rungs = {{omega, brachio::config::RungArm::kEither}};
  runtime::SupervisorOptions task;
  task.start = runtime::TaskStart::kCeiling;
  task.rungs = 1;
  const int runs = Numbers()["fig05_06_ladder"]["runs"]["value"].get<int>();
  ASSERT_GE(runs, 1);
  double sum = 0.0;
  int completed = 0;
  for (int seed = 1; seed <= runs; ++seed) {
    const runtime::RunResult r =
        runtime::RunSimulatedTask(cfg, task, cfg.model, runtime::SimulatedRobotOptionsFor(cfg, cfg.model, seed), {});
    ASSERT_EQ(r.outcome, runtime::Outcome::kCompleted) << r.reason;
    ASSERT_FALSE(r.swings.empty());
    sum += r.swings.front().grasped - r.swings.front().start;
    ++completed;
  }
  EXPECT_EQ(rows.at("ladder locomotion time"), Fixed(sum / completed, 3) + " s");
}

TEST(Report, SwingUpNumbersAreTheLibrarys) {
  const auto rows = ComparisonTable();
  // The kicks of the paper's runs: the first two one way, the K_e = 0.9 one the other.
  const design::SwingUpEvaluation slow = design::EvaluateSwingUp(SwingUp(0.03, -3.0));
  ASSERT_TRUE(slow.capture_consistent);
  EXPECT_EQ(rows.at("swing-up time, K_e = 0.03"), "captures at " + Fixed(slow.capture_time, 2) + " s");
  const design::SwingUpEvaluation fast = design::EvaluateSwingUp(SwingUp(0.47, -3.0));
  ASSERT_TRUE(fast.joint_limit_reached);
  EXPECT_EQ(rows.at("swing-up time, K_e = 0.47"), "no capture: elbow stop at " + Fixed(fast.t_end, 2) + " s");
  const design::SwingUpEvaluation faster = design::EvaluateSwingUp(SwingUp(0.9, 3.0));
  ASSERT_TRUE(faster.joint_limit_reached);
  EXPECT_EQ(rows.at("swing-up time, K_e = 0.9"), "no capture: elbow stop at " + Fixed(faster.t_end, 2) + " s");

  const design::SwingUpDesign found = design::SearchSwingUp(SwingUp(0.47, 3.0), design::SwingUpSearchOptions{});
  ASSERT_EQ(found.report.status, design::SolverStatus::kConverged);
  EXPECT_EQ(rows.at("fastest swing-up"), Fixed(found.evaluation.capture_time, 2) + " s, " +
                                             std::to_string(found.evaluation.swings) + " swings (K_e " +
                                             Fixed(found.ke, 3) + ", R " + Fixed(found.energy_ratio, 3) + ")");
}

TEST(Report, LocomotionNumbersAreTheLibrarys) {
  const auto rows = ComparisonTable();
  config::ControllerConfig cfg;
  cfg.model = model::LoadModel("table1");
  cfg.ladder = brachio::world::Ladder::Regular(0.6);
  cfg.rungs = {{Ladder("table1", 0.6), brachio::config::RungArm::kEither}};
  runtime::SupervisorOptions task;
  task.start = runtime::TaskStart::kCeiling;
  task.rungs = 3;
  const runtime::RunResult r =
      runtime::RunSimulatedTask(cfg, task, cfg.model, runtime::SimulatedRobotOptionsFor(cfg, cfg.model, 1), {});
  ASSERT_EQ(r.outcome, runtime::Outcome::kCompleted) << r.reason;
  EXPECT_EQ(rows.at("continuous locomotion from the ceiling"),
            std::to_string(r.rungs_completed) + " rungs in " + Fixed(r.duration, 2) + " s");
}

TEST(Report, HtmlBalancesItsTagsAndKeepsLiteralStars) {
  const std::string html = Read(kReport / "index.html");
  const auto count = [&](const std::string& needle) {
    int n = 0;
    for (std::size_t at = html.find(needle); at != std::string::npos; at = html.find(needle, at + 1)) ++n;
    return n;
  };
  for (const char* tag : {"em", "strong", "code", "table", "ul", "li", "p", "figure", "h2"}) {
    EXPECT_EQ(count(std::string("<") + tag + ">") + count(std::string("<") + tag + " "), count(std::string("</") + tag + ">"))
        << tag;
  }
  // Ē* (the target pseudo-energy) stays a star in captions and text: no emphasis starts there,
  // and no escaping backslash is left over.
  EXPECT_NE(html.find("(Ē* dashed)"), std::string::npos);
  EXPECT_NE(html.find("K_e·Ē* is"), std::string::npos);
  EXPECT_EQ(html.find("Ē\\*"), std::string::npos);
  EXPECT_EQ(html.find("Ē<em>"), std::string::npos);
}

TEST(ReportTool, RefusesAPlaceholderNoRunRecorded) {
  const fs::path dir = fs::temp_directory_path() / ("brachio-report-test-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  {
    std::ofstream(dir / "bogus.cc") << "//! ## A notebook\n//! omega is {{omega}}, and {{typed_by_hand}}.\nint main() {}\n";
    std::ofstream(dir / "bogus.json")
        << R"({"id":"bogus","numbers":{"omega":{"value":3.3588,"unit":"rad/s","decimals":4,"bare":"3.3588","text":"3.3588 rad/s"}},)"
        << R"("tables":{},"figures":{},"comparisons":[]})";
  }
  const std::string command = std::string(BRACHIO_REPORT_TOOL) + " --out " + dir.string() + " " +
                              (dir / "bogus.cc").string() + " 2>" + (dir / "stderr").string();
  EXPECT_EQ(WEXITSTATUS(std::system(command.c_str())), 2);
  EXPECT_FALSE(fs::exists(dir / "index.md")) << "a report with a missing number must not be written";
  EXPECT_NE(Read(dir / "stderr").find("{{typed_by_hand}}: the run recorded no such number"), std::string::npos)
      << Read(dir / "stderr");
  // With the number recorded, the same text builds and prints the recorded value.
  {
    std::ofstream(dir / "bogus.cc") << "//! ## A notebook\n//! omega is {{omega}} ({{omega:bare}}).\nint main() {}\n";
  }
  EXPECT_EQ(WEXITSTATUS(std::system(command.c_str())), 0);
  EXPECT_NE(Read(dir / "index.md").find("omega is 3.3588 rad/s (3.3588)."), std::string::npos);
  fs::remove_all(dir);
}

// The HTML is CommonMark with GFM tables: nested lists and link targets with parentheses render;
// recorded words and captions stay literal text (no emphasis from * or _, no raw HTML).
TEST(ReportTool, RendersCommonMarkAndKeepsRecordedTextLiteral) {
  const fs::path dir = fs::temp_directory_path() / ("brachio-report-markdown-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  {
    std::ofstream(dir / "bogus.cc") << "//! ## A notebook\n"
                                       "//! - outer\n"
                                       "//!   - inner\n"
                                       "//! - [the data](bogus-data_(1).csv)\n"
                                       "//!\n"
                                       "//! Recorded: {{words}}; markup: {{markup}}.\n"
                                       "//!\n"
                                       "//! {{table:cells}}\n"
                                       "//!\n"
                                       "//! {{figure:plot}}\n"
                                       "int main() {}\n";
    std::ofstream(dir / "bogus.json")
        << R"({"id":"bogus","numbers":{"words":{"text":"a *b* c _d_ K_e Ē*","bare":"a *b* c _d_ K_e Ē*"},)"
        << R"("markup":{"text":"<b>x</b> & [y](z) `w`","bare":"<b>x</b> & [y](z) `w`"}},)"
        << R"("tables":{"cells":"| model | ω |\n|---|---|\n| table1 | 3.3588 |\n"},)"
        << R"("figures":{"plot":{"png":"bogus-plot.png","svg":"bogus-plot.svg","caption":"Ē* against _t_","headline":""}},)"
        << R"("comparisons":[]})";
    std::ofstream(dir / "bogus-plot.png") << "png";
    std::ofstream(dir / "bogus-plot.svg") << "<svg/>";
  }
  const std::string command = std::string(BRACHIO_REPORT_TOOL) + " --out " + dir.string() + " " +
                              (dir / "bogus.cc").string() + " >/dev/null 2>" + (dir / "stderr").string();
  ASSERT_EQ(WEXITSTATUS(std::system(command.c_str())), 0) << Read(dir / "stderr");
  const std::string html = Read(dir / "index.html");
  EXPECT_TRUE(std::regex_search(html, std::regex(R"(<li>outer\s*<ul>\s*<li>inner</li>\s*</ul>\s*</li>)"))) << html;
  EXPECT_NE(html.find("<a href=\"bogus-data_(1).csv\">the data</a>"), std::string::npos) << html;
  EXPECT_NE(html.find("Recorded: a *b* c _d_ K_e Ē*; markup: &lt;b&gt;x&lt;/b&gt; &amp; [y](z) `w`."), std::string::npos)
      << html;
  EXPECT_TRUE(std::regex_search(html, std::regex(R"(<th>model</th>\s*<th>ω</th>)"))) << html;
  EXPECT_TRUE(std::regex_search(html, std::regex(R"(<td>table1</td>\s*<td>3\.3588</td>)"))) << html;
  // The figure shows the SVG beside the PNG; its caption keeps the star and the underscores.
  EXPECT_TRUE(std::regex_search(html, std::regex(R"(<figure>\s*<img src="bogus-plot\.svg" alt="Ē\* against _t_")")))
      << html;
  EXPECT_NE(html.find("<em>Ē* against _t_</em>"), std::string::npos) << html;
  for (const char* markup : {"<em>b</em>", "<em>d</em>", "<b>", "<code>w</code>", "href=\"z\""}) {
    EXPECT_EQ(html.find(markup), std::string::npos) << markup;
  }
  fs::remove_all(dir);
}

}  // namespace
