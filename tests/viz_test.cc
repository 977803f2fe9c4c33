// Pictures of the robot at the library level: the stick-figure geometry (PointsOf), resampling
// a scene in time, reading a `brachio simulate` trajectory or a `brachio run` log into a scene
// (LoadScene), and the CSV text reader underneath it (io::ReadCsvText, io::ParseCsvNumber).
//
// Expected values come from hand-derived geometry (a 3-4-5 triangle for the 0.6 m ladder start
// of 0.5 m links), from the task's layout (runtime::TaskBars, the simulated robot's grab radius)
// or from the file the test wrote itself, never from the code under test.

#include <gtest/gtest.h>

#include "test_designs.h"
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "brachio/common/error.h"
#include "brachio/config/controller_config.h"
#include "brachio/control/target_dynamics.h"
#include "brachio/control/voltage_source.h"
#include "brachio/design/ladder.h"
#include "brachio/design/swingup.h"
#include "brachio/io/csv.h"
#include "brachio/model/dynamics.h"
#include "brachio/model/model_io.h"
#include "brachio/runtime/run.h"
#include "brachio/runtime/run_log.h"
#include "brachio/runtime/simulated_robot.h"
#include "brachio/runtime/supervisor.h"
#include "brachio/sim/report.h"
#include "brachio/sim/simulator.h"
#include "brachio/viz/robot_figure.h"

namespace {

namespace fs = std::filesystem;
namespace cfg = brachio::config;
namespace rt = brachio::runtime;
namespace viz = brachio::viz;
namespace io = brachio::io;
using brachio::InputError;
using brachio::model::Parameters;
using brachio::model::State;
using brachio::model::Vector2;

constexpr double kSpacing = 0.6;      // m, the paper's ladder
constexpr double kGrabRadius = 0.03;  // m, SimulatedRobotOptions::grab_radius (default)

Parameters Table1() { return brachio::model::LoadModel("table1").parameters; }

// A scratch directory per test, removed afterwards.
class TempDir {
 public:
  TempDir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    path_ = fs::temp_directory_path() /
            (std::string("brachio_viz_") + info->test_suite_name() + "_" + info->name() + "_" + std::to_string(::getpid()));
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ignored;
    fs::remove_all(path_, ignored);
  }
  std::string File(const std::string& name) const { return (path_ / name).string(); }

 private:
  fs::path path_;
};

void WriteText(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

std::string ReadText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// The test's own CSV reading (independent of io::ReadCsvText): lines split on every comma.
std::vector<std::vector<std::string>> SplitCsv(const std::string& text) {
  std::vector<std::vector<std::string>> out;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    std::vector<std::string> cells(1);
    for (const char c : line) {
      if (c == ',') cells.emplace_back();
      else cells.back() += c;
    }
    out.push_back(std::move(cells));
  }
  return out;
}

std::string JoinCsv(const std::vector<std::vector<std::string>>& lines) {
  std::string out;
  for (const auto& cells : lines) {
    for (std::size_t c = 0; c < cells.size(); ++c) out += (c ? "," : "") + cells[c];
    out += '\n';
  }
  return out;
}

int Index(const std::vector<std::string>& header, const std::string& name) {
  const auto it = std::find(header.begin(), header.end(), name);
  return it == header.end() ? -1 : static_cast<int>(it - header.begin());
}

double Distance(const Vector2& a, const Vector2& b) { return (a - b).norm(); }

// Distance from `p` to the nearest of `bars`.
double NearestBar(const Vector2& p, const std::vector<Vector2>& bars) {
  double best = std::numeric_limits<double>::infinity();
  for (const Vector2& b : bars) best = std::min(best, Distance(p, b));
  return best;
}

// `actual` and `expected` hold the same points (to `tol`), in any order, without extras.
void ExpectSameBars(const std::vector<Vector2>& actual, const std::vector<Vector2>& expected, double tol) {
  EXPECT_EQ(actual.size(), expected.size());
  for (const Vector2& e : expected) {
    EXPECT_LT(NearestBar(e, actual), tol) << "expected bar (" << e.x() << ", " << e.y() << ") is missing";
  }
  for (const Vector2& a : actual) {
    EXPECT_LT(NearestBar(a, expected), tol) << "unexpected bar (" << a.x() << ", " << a.y() << ")";
  }
}

void ExpectPoint(const Vector2& actual, double x, double y, double tol, const std::string& what) {
  EXPECT_NEAR(actual.x(), x, tol) << what << ".x";
  EXPECT_NEAR(actual.y(), y, tol) << what << ".y";
}

// --- PointsOf ------------------------------------------------------------------------------------

// Hanging straight down (θ1 = θ2 = 0) from the origin: elbow l1 below the pivot, the free
// gripper l1 + l2 below; with arm A on the pivot, gripper A is the pivot and B is the free one.
TEST(VizPointsOf, HangingStraightDown) {
  const Parameters p = Table1();
  ASSERT_DOUBLE_EQ(p.l1, 0.5);
  ASSERT_DOUBLE_EQ(p.l2, 0.5);
  viz::RobotPose pose;
  pose.theta1 = 0.0;
  pose.theta2 = 0.0;
  pose.pivot_arm = 0;
  const viz::ArmPoints a = viz::PointsOf(p, pose);
  ExpectPoint(a.gripper_a, 0.0, 0.0, 1e-15, "gripper A (pivot)");
  ExpectPoint(a.elbow, 0.0, -0.5, 1e-15, "elbow");
  ExpectPoint(a.gripper_b, 0.0, -1.0, 1e-15, "gripper B (free)");
}

// The link lengths are the parameters' (not the preset's): 0.7 m and 0.3 m links.
TEST(VizPointsOf, UsesTheGivenLinkLengths) {
  Parameters p = Table1();
  p.l1 = 0.7;
  p.l2 = 0.3;
  viz::RobotPose pose;
  const viz::ArmPoints down = viz::PointsOf(p, pose);
  ExpectPoint(down.elbow, 0.0, -0.7, 1e-15, "elbow");
  ExpectPoint(down.gripper_b, 0.0, -1.0, 1e-15, "free gripper");
  // θ1 = π/2: link 1 points along +x; θ2 = −π/2 turns link 2 straight down.
  pose.theta1 = M_PI / 2;
  pose.theta2 = -M_PI / 2;
  const viz::ArmPoints bent = viz::PointsOf(p, pose);
  ExpectPoint(bent.elbow, 0.7, 0.0, 1e-12, "elbow (bent)");
  ExpectPoint(bent.gripper_b, 0.7, -0.3, 1e-12, "free gripper (bent)");
}

// The ladder start for bars 0.6 m apart with 0.5 m links: θ1 = −π/2 + acos(0.6),
// θ2 = −2 acos(0.6) puts the elbow at (−0.3, −0.4) (a 3-4-5 triangle) and the free gripper on
// the rear bar at (−0.6, 0). A pivot at (1.2, 0.1) translates every point by that much; with arm B
// on the pivot the grippers trade places and the elbow stays.
TEST(VizPointsOf, LadderStartPivotOffsetAndArmSwap) {
  const Parameters p = Table1();
  const double a = std::acos(kSpacing / (p.l1 + p.l2));
  viz::RobotPose pose;
  pose.theta1 = -M_PI / 2 + a;
  pose.theta2 = -2.0 * a;
  pose.pivot_arm = 0;
  const viz::ArmPoints at_origin = viz::PointsOf(p, pose);
  ExpectPoint(at_origin.gripper_a, 0.0, 0.0, 1e-15, "gripper A");
  ExpectPoint(at_origin.elbow, -0.3, -0.4, 1e-12, "elbow");
  ExpectPoint(at_origin.gripper_b, -0.6, 0.0, 1e-12, "gripper B");

  pose.pivot = Vector2(1.2, 0.1);
  const viz::ArmPoints moved = viz::PointsOf(p, pose);
  ExpectPoint(moved.gripper_a, 1.2, 0.1, 1e-15, "gripper A (offset)");
  ExpectPoint(moved.elbow, 0.9, -0.3, 1e-12, "elbow (offset)");
  ExpectPoint(moved.gripper_b, 0.6, 0.1, 1e-12, "gripper B (offset)");

  pose.pivot_arm = 1;
  const viz::ArmPoints swapped = viz::PointsOf(p, pose);
  ExpectPoint(swapped.gripper_b, 1.2, 0.1, 1e-15, "gripper B (pivot)");
  ExpectPoint(swapped.elbow, 0.9, -0.3, 1e-12, "elbow (arm B on the pivot)");
  ExpectPoint(swapped.gripper_a, 0.6, 0.1, 1e-12, "gripper A (free)");
}

// --- Resample ------------------------------------------------------------------------------------

viz::RobotScene SceneAt(const std::vector<double>& times) {
  viz::RobotScene scene;
  scene.geometry = Table1();
  for (std::size_t i = 0; i < times.size(); ++i) {
    viz::RobotPose pose;
    pose.t = times[i];
    pose.theta1 = 10.0 + static_cast<double>(i);  // names the source pose
    scene.poses.push_back(pose);
  }
  return scene;
}

// Poses at 0, 0.25, 0.5, 0.5 (an event row repeating its time), 1.0, 1.05; every 0.1 s: each
// sample is the last pose at or before its time (the second of the two at 0.5), its time is the
// sample's, and the scene's end (1.05 s, off the 0.1 s grid) is the last sample.
TEST(VizResample, LastPoseAtOrBeforeAndTheEnd) {
  const viz::RobotScene scene = SceneAt({0.0, 0.25, 0.5, 0.5, 1.0, 1.05});
  const std::vector<viz::RobotPose> r = viz::Resample(scene, 0.0, std::numeric_limits<double>::infinity(), 0.1);
  const std::vector<double> times = {0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0, 1.05};
  // Source pose index per sample: 0 for t < 0.25, 1 for 0.25 ≤ t < 0.5, 3 for 0.5 ≤ t < 1.0, ...
  const std::vector<int> source = {0, 0, 0, 1, 1, 3, 3, 3, 3, 3, 4, 5};
  ASSERT_EQ(r.size(), times.size());
  for (std::size_t k = 0; k < r.size(); ++k) {
    EXPECT_NEAR(r[k].t, times[k], 1e-12) << "sample " << k;
    EXPECT_EQ(r[k].theta1, 10.0 + source[k]) << "sample " << k << " at t = " << times[k];
  }
}

// An end on the grid is not repeated; the window is clipped to the scene; steps of 0.25 s.
TEST(VizResample, WindowClippedEndOnTheGridNotRepeated) {
  const viz::RobotScene scene = SceneAt({0.0, 0.3, 0.6, 1.0});
  const std::vector<viz::RobotPose> all = viz::Resample(scene, -5.0, 5.0, 0.25);
  const std::vector<double> times = {0.0, 0.25, 0.5, 0.75, 1.0};
  const std::vector<int> source = {0, 0, 1, 2, 3};
  ASSERT_EQ(all.size(), times.size());
  for (std::size_t k = 0; k < all.size(); ++k) {
    EXPECT_DOUBLE_EQ(all[k].t, times[k]);
    EXPECT_EQ(all[k].theta1, 10.0 + source[k]) << "sample " << k;
  }
  // A window inside the scene: 0.3 to 0.8 every 0.25 s is 0.3, 0.55, 0.8.
  const std::vector<viz::RobotPose> part = viz::Resample(scene, 0.3, 0.8, 0.25);
  ASSERT_EQ(part.size(), 3u);
  EXPECT_NEAR(part[0].t, 0.3, 1e-12);
  EXPECT_NEAR(part[1].t, 0.55, 1e-12);
  EXPECT_NEAR(part[2].t, 0.8, 1e-12);
  EXPECT_EQ(part[0].theta1, 11.0);
  EXPECT_EQ(part[1].theta1, 11.0);
  EXPECT_EQ(part[2].theta1, 12.0);
  // A window wholly after or before the scene holds nothing; a window of one instant, one pose.
  EXPECT_TRUE(viz::Resample(scene, 2.0, 3.0, 0.1).empty());
  EXPECT_TRUE(viz::Resample(scene, -3.0, -2.0, 0.1).empty());
  const std::vector<viz::RobotPose> instant = viz::Resample(scene, 0.6, 0.6, 0.1);
  ASSERT_EQ(instant.size(), 1u);
  EXPECT_DOUBLE_EQ(instant[0].t, 0.6);
  EXPECT_EQ(instant[0].theta1, 12.0);
  // Nothing to sample: no step, or no poses.
  EXPECT_TRUE(viz::Resample(scene, 0.0, 1.0, 0.0).empty());
  EXPECT_TRUE(viz::Resample(scene, 0.0, 1.0, -0.1).empty());
  EXPECT_TRUE(viz::Resample(viz::RobotScene{}, 0.0, 1.0, 0.1).empty());
  // A one-pose scene: that pose, once.
  const std::vector<viz::RobotPose> one = viz::Resample(SceneAt({2.0}), 0.0, 10.0, 0.1);
  ASSERT_EQ(one.size(), 1u);
  EXPECT_DOUBLE_EQ(one[0].t, 2.0);
}

// --- LoadScene: a simulate trajectory ------------------------------------------------------------

// The trajectory CSV of a simulation, as `brachio simulate -o` writes it (sim::TrajectoryTable).
// The trajectory CSV of a simulation, as `brachio simulate -o` writes it (sim::TrajectoryTable).
brachio::sim::SimulationResult SimulateLadderSwing(const Parameters& p, double t_final) {
  const brachio::control::LawVoltage law(
      brachio::control::TargetDynamicsLaw(p, brachio::control::TargetDynamics::Ladder(3.36)));
  brachio::sim::SimulationOptions o;
  o.t_final = t_final;
  o.output_rate = 200.0;
  o.bars = {Vector2(kSpacing, 0.0)};
  return brachio::sim::Simulate(p, law, brachio::model::LadderStartState(p, kSpacing), o);
}

// Writes a ladder swing of `t_final` s as a simulate trajectory CSV in `dir`; returns its path.
std::string WriteLadderSwing(TempDir& dir, const Parameters& p, double t_final, const std::string& name) {
  const brachio::sim::SimulationResult r = SimulateLadderSwing(p, t_final);
  EXPECT_TRUE(r.ok()) << r.message;
  const std::string path = dir.File(name);
  io::WriteCsv(path, brachio::sim::TrajectoryTable(p, r));
  return path;
}

// A ladder-start trajectory: the poses are the file's rows (pivot at the origin on arm A, arm B
// free); the drawn free gripper is the file's gripper_x, gripper_y; the bars are the pivot's
// (0, 0), the rear bar where the gripper starts (−0.6, 0) and its mirror ahead (0.6, 0).
TEST(VizLoadScene, SimulateTrajectoryLadderStart) {
  TempDir dir;
  const Parameters p = Table1();
  const std::string path = WriteLadderSwing(dir, p, 0.5, "swing.csv");

  const viz::RobotScene scene = viz::LoadScene(path, p, {});
  EXPECT_EQ(scene.source, path);
  EXPECT_DOUBLE_EQ(scene.geometry.l1, 0.5);
  ExpectSameBars(scene.bars, {Vector2(0, 0), Vector2(-kSpacing, 0), Vector2(kSpacing, 0)}, 1e-9);

  const auto lines = SplitCsv(ReadText(path));
  ASSERT_GT(lines.size(), 50u);
  const std::vector<std::string>& header = lines[0];
  const int t = Index(header, "t"), th1 = Index(header, "theta1"), th2 = Index(header, "theta2");
  const int gx = Index(header, "gripper_x"), gy = Index(header, "gripper_y");
  ASSERT_GE(std::min({t, th1, th2, gx, gy}), 0);
  ASSERT_EQ(scene.poses.size(), lines.size() - 1);
  double worst = 0.0;
  for (std::size_t i = 0; i < scene.poses.size(); ++i) {
    const auto& row = lines[i + 1];
    const viz::RobotPose& pose = scene.poses[i];
    EXPECT_EQ(pose.t, std::stod(row[static_cast<std::size_t>(t)]));
    EXPECT_EQ(pose.theta1, std::stod(row[static_cast<std::size_t>(th1)]));
    EXPECT_EQ(pose.theta2, std::stod(row[static_cast<std::size_t>(th2)]));
    EXPECT_EQ(pose.pivot_arm, 0);
    EXPECT_EQ(pose.pivot, Vector2(0, 0));
    EXPECT_TRUE(pose.closed[0]);
    EXPECT_FALSE(pose.closed[1]);
    const viz::ArmPoints a = viz::PointsOf(p, pose);
    ExpectPoint(a.gripper_a, 0.0, 0.0, 0.0, "pivot gripper");
    const Vector2 logged(std::stod(row[static_cast<std::size_t>(gx)]), std::stod(row[static_cast<std::size_t>(gy)]));
    worst = std::max(worst, Distance(a.gripper_b, logged));
  }
  EXPECT_LT(worst, 1e-9) << "drawn free gripper vs the file's gripper_x, gripper_y";
  // Hand-derived: the swing starts with the free gripper on the rear bar, at rest.
  ExpectPoint(viz::PointsOf(p, scene.poses.front()).gripper_b, -kSpacing, 0.0, 1e-9, "start gripper");
  EXPECT_EQ(scene.poses.front().t, 0.0);
  EXPECT_NEAR(scene.poses.back().t, 0.5, 1e-12);
  std::printf("[ measured ] %zu poses; drawn vs logged free gripper: max %.2e m\n", scene.poses.size(), worst);
}

// Extra bars are added, a bar already in the scene (within a micrometre) is not repeated.
TEST(VizLoadScene, ExtraBarsAddedOnce) {
  TempDir dir;
  const Parameters p = Table1();
  const std::string path = WriteLadderSwing(dir, p, 0.1, "swing.csv");
  const viz::RobotScene scene =
      viz::LoadScene(path, p, {Vector2(1.2, 0.0), Vector2(kSpacing, 0.0), Vector2(kSpacing + 1e-8, 0.0), Vector2(0.3, -0.2)});
  ExpectSameBars(scene.bars,
                 {Vector2(0, 0), Vector2(-kSpacing, 0), Vector2(kSpacing, 0), Vector2(1.2, 0), Vector2(0.3, -0.2)}, 1e-6);
}

// A start off the pivot's level (hanging straight down) is no ladder start: only the pivot bar.
TEST(VizLoadScene, SimulateTrajectoryHangingHasOnlyThePivotBar) {
  TempDir dir;
  const Parameters p = Table1();
  const brachio::control::StepVoltage step(2.0);
  brachio::sim::SimulationOptions o;
  o.t_final = 0.2;
  o.output_rate = 100.0;
  const brachio::sim::SimulationResult r = brachio::sim::Simulate(p, step, State::Zero(), o);
  ASSERT_TRUE(r.ok()) << r.message;
  const std::string path = dir.File("hanging.csv");
  io::WriteCsv(path, brachio::sim::TrajectoryTable(p, r));
  const viz::RobotScene scene = viz::LoadScene(path, p, {});
  ExpectSameBars(scene.bars, {Vector2(0, 0)}, 1e-12);
  ASSERT_FALSE(scene.poses.empty());
  ExpectPoint(viz::PointsOf(p, scene.poses.front()).gripper_b, 0.0, -1.0, 1e-12, "hanging gripper");
}

// A trajectory of 0.5 m links read with 0.6 m links: InputError naming the file and the
// gripper column, and nothing is drawn from it.
TEST(VizLoadScene, OtherLinkLengthsAreRejected) {
  TempDir dir;
  const Parameters p = Table1();
  const std::string path = WriteLadderSwing(dir, p, 0.1, "swing.csv");
  Parameters longer = p;
  longer.l1 = longer.l2 = 0.6;
  try {
    viz::LoadScene(path, longer, {});
    FAIL() << "a trajectory of 0.5 m links was accepted with 0.6 m links";
  } catch (const InputError& e) {
    EXPECT_EQ(e.source(), path);
    EXPECT_NE(e.field().find("gripper_x"), std::string::npos) << e.what();
    EXPECT_NE(e.field().find("line 2"), std::string::npos) << e.what();  // the first data row
  }
  // A millimetre off in l2 alone is caught too (the check is to a micrometre).
  Parameters slightly = p;
  slightly.l2 = 0.501;
  EXPECT_THROW(viz::LoadScene(path, slightly, {}), InputError);
}

// Neither kind of file, a header alone, time going backwards, a missing column: InputError.
TEST(VizLoadScene, MalformedFilesAreRejected) {
  TempDir dir;
  const Parameters p = Table1();
  const auto expect_error = [&](const std::string& name, const std::string& text, const std::string& in_message) {
    SCOPED_TRACE(name);
    const std::string path = dir.File(name);
    WriteText(path, text);
    try {
      viz::LoadScene(path, p, {});
      ADD_FAILURE() << name << " was accepted";
    } catch (const InputError& e) {
      EXPECT_EQ(e.source(), path);
      EXPECT_NE(std::string(e.what()).find(in_message), std::string::npos) << e.what();
    }
  };
  expect_error("neither.csv", "a,b\n1,2\n", "neither");
  expect_error("header_only.csv", "t,theta1,theta2,gripper_x,gripper_y\n", "no rows");
  expect_error("no_gripper.csv", "t,theta1,theta2\n0,0,0\n", "gripper_x");
  expect_error("backwards.csv", "t,theta1,theta2,gripper_x,gripper_y\n0.1,0,0,0,-1\n0.05,0,0,0,-1\n", "backwards");
  expect_error("word.csv", "t,theta1,theta2,gripper_x,gripper_y\n0,zero,0,0,-1\n", "not a number");
  EXPECT_THROW(viz::LoadScene(dir.File("missing.csv"), p, {}), InputError);
}

// --- LoadScene: a run log ------------------------------------------------------------------------

constexpr int kRungs = 2;

// The columns a brachio run log had before bars at different heights, and before it named its
// bars at all (git history: the pivot columns came with brachio animate).
const std::vector<std::string> kYColumns = {"pivot_y", "target_y", "pivot_y_true"};
const std::vector<std::string> kPivotColumns = {"pivot_arm", "pivot_x", "pivot_y", "target_x", "target_y",
                                                "pivot_arm_true", "pivot_x_true", "pivot_y_true"};

struct RunLog {
  cfg::ControllerConfig config;
  rt::RunResult result;
  std::string path;              // the log RunTask wrote
  std::vector<brachio::world::Point> task_bars; // runtime::TaskBars for the task
  fs::path dir;
  bool ok = false;
};

// One ceiling task of kRungs rungs with the designed 0.6 m ladder config, logged by RunTask;
// made once per process (ctest gives every test a process of its own) by the tests that need it.
const RunLog& GetRunLog() {
  static const RunLog log = [] {
    RunLog out;
    out.config = brachio::testing::PaperLadderConfig("table1", "viz_test");
    const cfg::ControllerConfig& c = out.config;

    rt::SupervisorOptions so;
    so.start = rt::TaskStart::kCeiling;
    so.rungs = kRungs;
    rt::Supervisor supervisor;
    supervisor.Configure(c, so);
    out.task_bars = rt::TaskBars(c, so.rungs);
    rt::SimulatedRobot robot(c.model.parameters, out.task_bars, rt::StartPose::kCeiling,
                             rt::SimulatedRobotOptionsFor(c, c.model, 11));
    out.dir = fs::temp_directory_path() / ("brachio_viz_runlog_" + std::to_string(::getpid()));
    fs::remove_all(out.dir);
    fs::create_directories(out.dir);
    out.path = (out.dir / "run.csv").string();
    rt::RunOptions run;
    run.max_time = 30.0;
    run.log_path = out.path;
    run.seed = 11;
    out.result = rt::RunTask(supervisor, c, robot, run);
    out.ok = out.result.outcome == rt::Outcome::kCompleted && out.result.rungs_completed == kRungs;
    EXPECT_TRUE(out.ok) << rt::OutcomeName(out.result.outcome) << ": " << out.result.reason;
    return out;
  }();
  return log;
}

class VizRunLog : public ::testing::Test {
 protected:
  static void TearDownTestSuite() {
    std::error_code ignored;
    if (!GetRunLogDir().empty()) fs::remove_all(GetRunLogDir(), ignored);
  }
  static fs::path& GetRunLogDir() {
    static fs::path dir;
    return dir;
  }
  const RunLog& Log() {
    const RunLog& log = GetRunLog();
    GetRunLogDir() = log.dir;
    return log;
  }
  static std::vector<Vector2> BarsOf(const std::vector<brachio::world::Point>& bars) {
    std::vector<Vector2> out;
    for (const brachio::world::Point& b : bars) out.emplace_back(b.x, b.y);
    return out;
  }
  // The log at `path` without the columns `names` (each must be there), written to `out`, as a
  // brachio of before those columns wrote it.
  static void WriteWithoutColumns(const std::string& path, const std::vector<std::string>& names,
                                  const std::string& out) {
    auto lines = SplitCsv(ReadText(path));
    std::vector<int> drop;
    for (const std::string& name : names) {
      drop.push_back(Index(lines[0], name));
      ASSERT_GE(drop.back(), 0) << name;
    }
    std::sort(drop.rbegin(), drop.rend());
    for (auto& cells : lines) {
      for (const int c : drop) cells.erase(cells.begin() + c);
    }
    WriteText(out, JoinCsv(lines));
  }
  // The pivot gripper and the free gripper of a drawn pose.
  static Vector2 Pivot(const viz::ArmPoints& a, const viz::RobotPose& pose) {
    return pose.pivot_arm == 0 ? a.gripper_a : a.gripper_b;
  }
  static Vector2 Free(const viz::ArmPoints& a, const viz::RobotPose& pose) {
    return pose.pivot_arm == 0 ? a.gripper_b : a.gripper_a;
  }
};

// The log's bars are exactly the task's (runtime::TaskBars: the rear and pivot bars and one per
// rung), the one the supervisor would go for after the last rung not among them.
TEST_F(VizRunLog, BarsAreTheTasks) {
  const RunLog& log = Log();
  ASSERT_TRUE(log.ok);
  ASSERT_EQ(log.task_bars.size(), static_cast<std::size_t>(kRungs + 2));
  const viz::RobotScene scene = viz::LoadScene(log.path, log.config.model.parameters, {});
  ExpectSameBars(scene.bars, BarsOf(log.task_bars), 1e-9);
  EXPECT_GT(NearestBar(Vector2(log.task_bars.back().x + kSpacing, 0.0), scene.bars), 0.5 * kSpacing)
      << "a bar after the last rung";
}

// With the truth columns: every pose is the simulated robot's true state on its true pivot;
// the pivot gripper always sits on one of the task's bars, every gripper whose switch reads
// closed sits on one, and at each "grasped" event the free gripper is within the grab radius of
// the bar ahead of the pivot.
TEST_F(VizRunLog, TruthIsDrawnGrippersOnBars) {
  const RunLog& log = Log();
  ASSERT_TRUE(log.ok);
  const Parameters& p = log.config.model.parameters;
  const viz::RobotScene scene = viz::LoadScene(log.path, p, {});
  const auto lines = SplitCsv(ReadText(log.path));
  ASSERT_EQ(scene.poses.size(), lines.size() - 1);
  const auto& h = lines[0];
  const int t = Index(h, "t"), phase = Index(h, "phase"), event = Index(h, "event");
  const int th1 = Index(h, "theta1_true"), th2 = Index(h, "theta2_true"), arm = Index(h, "pivot_arm_true"),
            px = Index(h, "pivot_x_true"), py = Index(h, "pivot_y_true"), th1_est = Index(h, "theta1_est"),
            ca = Index(h, "closed_a"), cb = Index(h, "closed_b");
  ASSERT_GE(std::min({t, phase, event, th1, th2, arm, px, py, th1_est, ca, cb}), 0);
  const std::vector<Vector2> bars = BarsOf(log.task_bars);

  int grasps = 0, arm_b_pivot = 0;
  double worst_pivot = 0.0, worst_closed = 0.0, worst_grasp = 0.0, largest_est_gap = 0.0;
  for (std::size_t i = 0; i < scene.poses.size(); ++i) {
    const auto& row = lines[i + 1];
    const auto cell = [&](int c) { return row[static_cast<std::size_t>(c)]; };
    const viz::RobotPose& pose = scene.poses[i];
    ASSERT_FALSE(cell(th1).empty()) << "the simulated robot logs its truth";
    EXPECT_EQ(pose.t, std::stod(cell(t)));
    EXPECT_EQ(pose.phase, cell(phase));
    EXPECT_EQ(pose.theta1, std::stod(cell(th1)));
    EXPECT_EQ(pose.theta2, std::stod(cell(th2)));
    EXPECT_EQ(pose.pivot_arm, std::stoi(cell(arm)));
    EXPECT_EQ(pose.pivot.x(), std::stod(cell(px)));
    EXPECT_EQ(pose.pivot.y(), std::stod(cell(py)));
    EXPECT_EQ(pose.closed[0], cell(ca) == "1");
    EXPECT_EQ(pose.closed[1], cell(cb) == "1");
    largest_est_gap = std::max(largest_est_gap, std::abs(pose.theta1 - std::stod(cell(th1_est))));
    if (pose.pivot_arm == 1) ++arm_b_pivot;

    const viz::ArmPoints a = viz::PointsOf(p, pose);
    worst_pivot = std::max(worst_pivot, NearestBar(Pivot(a, pose), bars));
    if (pose.closed[0]) worst_closed = std::max(worst_closed, NearestBar(a.gripper_a, bars));
    if (pose.closed[1]) worst_closed = std::max(worst_closed, NearestBar(a.gripper_b, bars));
    if (cell(event) == "grasped") {
      ++grasps;
      const double d = NearestBar(Free(a, pose), scene.bars);
      worst_grasp = std::max(worst_grasp, d);
      EXPECT_LE(d, kGrabRadius) << "t = " << pose.t;
      // The bar it caught is the one ahead of the pivot.
      EXPECT_LE(Distance(Free(a, pose), pose.pivot + Vector2(kSpacing, 0.0)), kGrabRadius) << "t = " << pose.t;
    }
  }
  EXPECT_EQ(grasps, kRungs);
  EXPECT_EQ(scene.note, "") << "a log of this version needs no assumption";
  EXPECT_GT(arm_b_pivot, 0) << "the arms swap after the first rung";
  EXPECT_LT(worst_pivot, 1e-12);
  EXPECT_LT(worst_closed, 1e-9);
  EXPECT_GT(largest_est_gap, 1e-6) << "the truth and the estimate are different columns";
  std::printf("[ measured ] %zu poses, %d grasps: pivot gripper off its bar max %.2e m, closed gripper max %.2e m, "
              "free gripper at the grasp max %.2e m; |theta1 truth - estimate| max %.3e rad\n",
              scene.poses.size(), grasps, worst_pivot, worst_closed, worst_grasp, largest_est_gap);
}

// The same log with the truth cells blanked (as a hardware run writes it): the controller's
// estimate on the pivot it believes in is drawn; the grippers still land on the bars to within
// a few centimetres, and the bars are still the task's.
TEST_F(VizRunLog, WithoutTruthTheEstimateIsDrawn) {
  const RunLog& log = Log();
  ASSERT_TRUE(log.ok);
  const Parameters& p = log.config.model.parameters;
  auto lines = SplitCsv(ReadText(log.path));
  const auto& h = lines[0];
  const std::vector<std::string> truth_columns = {"theta1_true",    "theta2_true",  "theta1_dot_true", "theta2_dot_true",
                                                  "pivot_arm_true", "pivot_x_true", "pivot_y_true"};
  for (std::size_t r = 1; r < lines.size(); ++r) {
    for (const std::string& name : truth_columns) {
      const int c = Index(h, name);
      ASSERT_GE(c, 0) << name;
      lines[r][static_cast<std::size_t>(c)].clear();
    }
  }
  const std::string path = (log.dir / "run_no_truth.csv").string();
  WriteText(path, JoinCsv(lines));
  // The last columns of every row are empty: the file ends each line in ",,,,,,,".
  ASSERT_NE(ReadText(path).find(",,,,,,,\n"), std::string::npos);

  const viz::RobotScene scene = viz::LoadScene(path, p, {});
  ASSERT_EQ(scene.poses.size(), lines.size() - 1);
  ExpectSameBars(scene.bars, BarsOf(log.task_bars), 1e-9);
  const int event = Index(h, "event"), th1 = Index(h, "theta1_est"), th2 = Index(h, "theta2_est"),
            arm = Index(h, "pivot_arm"), px = Index(h, "pivot_x");
  const std::vector<Vector2> bars = BarsOf(log.task_bars);
  int grasps = 0;
  double worst_pivot = 0.0, worst_grasp = 0.0, worst_settled = 0.0;
  for (std::size_t i = 0; i < scene.poses.size(); ++i) {
    const auto& row = lines[i + 1];
    const auto cell = [&](int c) { return row[static_cast<std::size_t>(c)]; };
    const viz::RobotPose& pose = scene.poses[i];
    EXPECT_EQ(pose.theta1, std::stod(cell(th1)));
    EXPECT_EQ(pose.theta2, std::stod(cell(th2)));
    EXPECT_EQ(pose.pivot_arm, std::stoi(cell(arm)));
    EXPECT_EQ(pose.pivot.x(), std::stod(cell(px)));
    const viz::ArmPoints a = viz::PointsOf(p, pose);
    worst_pivot = std::max(worst_pivot, NearestBar(Pivot(a, pose), bars));
    if (pose.phase == "settle") worst_settled = std::max(worst_settled, NearestBar(Free(a, pose), bars));
    if (cell(event) == "grasped") {
      ++grasps;
      worst_grasp = std::max(worst_grasp, NearestBar(Free(a, pose), scene.bars));
    }
  }
  EXPECT_EQ(grasps, kRungs);
  EXPECT_LT(worst_pivot, 1e-12);
  EXPECT_LT(worst_grasp, 0.05) << "the estimated free gripper at the grasp";
  EXPECT_LT(worst_settled, 0.05) << "the estimated free gripper while both hands hold";
  std::printf("[ measured ] estimate drawn: free gripper at the grasp max %.4f m, while settling max %.4f m from a bar\n",
              worst_grasp, worst_settled);
}

// The log was made with 0.5 m links (the controller's gripper_distance says so): read with
// 0.6 m links, or 0.501 m, it is refused, naming the column.
TEST_F(VizRunLog, OtherLinkLengthsAreRejected) {
  const RunLog& log = Log();
  ASSERT_TRUE(log.ok);
  for (const double l : {0.6, 0.501}) {
    SCOPED_TRACE(l);
    Parameters other = log.config.model.parameters;
    other.l1 = other.l2 = l;
    try {
      viz::LoadScene(log.path, other, {});
      ADD_FAILURE() << "a run log of 0.5 m links was accepted with " << l << " m links";
    } catch (const InputError& e) {
      EXPECT_EQ(e.source(), log.path);
      EXPECT_NE(e.field().find("column gripper_distance"), std::string::npos) << e.what();
    }
  }
}

// A robot that knows nothing of itself (as the hardware link): RunTask leaves the truth cells of
// every row empty, and the scene is the estimate's, its grippers on the task's bars to a few cm.
class NoTruthRobot : public rt::RobotInterface {
 public:
  explicit NoTruthRobot(rt::RobotInterface& inner) : inner_(inner) {}
  bool Exchange(const rt::Command& c, rt::SensorReading& r) noexcept override { return inner_.Exchange(c, r); }

 private:
  rt::RobotInterface& inner_;
};

TEST_F(VizRunLog, RunWithoutTruthLogsEmptyCellsAndDrawsTheEstimate) {
  const RunLog& log = Log();
  ASSERT_TRUE(log.ok);
  const cfg::ControllerConfig& c = log.config;
  rt::SupervisorOptions so;
  so.rungs = 1;
  rt::Supervisor supervisor;
  supervisor.Configure(c, so);
  const std::vector<brachio::world::Point> task_bars = rt::TaskBars(c, so.rungs);
  rt::SimulatedRobot sim(c.model.parameters, task_bars, rt::StartPose::kCeiling,
                         rt::SimulatedRobotOptionsFor(c, c.model, 5));
  NoTruthRobot robot(sim);
  rt::RunOptions run;
  run.max_time = 30.0;
  run.log_path = (log.dir / "hardware_like.csv").string();
  const rt::RunResult result = rt::RunTask(supervisor, c, robot, run);
  ASSERT_EQ(result.outcome, rt::Outcome::kCompleted) << result.reason;

  const auto lines = SplitCsv(ReadText(run.log_path));
  const int th1_true = Index(lines[0], "theta1_true"), px_true = Index(lines[0], "pivot_x_true");
  ASSERT_GE(std::min(th1_true, px_true), 0);
  for (std::size_t r = 1; r < lines.size(); ++r) {
    ASSERT_EQ(lines[r].size(), lines[0].size()) << "line " << r + 1;
    ASSERT_TRUE(lines[r][static_cast<std::size_t>(th1_true)].empty()) << "line " << r + 1;
    ASSERT_TRUE(lines[r][static_cast<std::size_t>(px_true)].empty()) << "line " << r + 1;
  }
  const viz::RobotScene scene = viz::LoadScene(run.log_path, c.model.parameters, {});
  ASSERT_EQ(scene.poses.size(), lines.size() - 1);
  ExpectSameBars(scene.bars, BarsOf(task_bars), 1e-9);
  const int event = Index(lines[0], "event");
  int grasps = 0;
  double worst = 0.0;
  for (std::size_t i = 0; i < scene.poses.size(); ++i) {
    if (lines[i + 1][static_cast<std::size_t>(event)] != "grasped") continue;
    ++grasps;
    const viz::ArmPoints a = viz::PointsOf(c.model.parameters, scene.poses[i]);
    worst = std::max(worst, NearestBar(Free(a, scene.poses[i]), scene.bars));
  }
  EXPECT_EQ(grasps, 1);
  EXPECT_LT(worst, 0.05);
  std::printf("[ measured ] no truth: estimated free gripper at the grasp %.4f m from the bar\n", worst);
}

// From hanging: the swing-up to the first rung, then kRungs ladder swings. The bars are the
// task's (TaskBars for a hanging start: one held, then one per swing), the pivot gripper always
// on one, and each of the kRungs + 1 grasps within the grab radius of the bar ahead.
TEST_F(VizRunLog, SwingUpFromHanging) {
  const RunLog& log = Log();  // for its directory
  ASSERT_TRUE(log.ok);
  const cfg::ControllerConfig c = brachio::testing::PaperSwingUpConfig("swingup-tuned", "viz_test");
  ASSERT_TRUE(c.swingup.has_value());

  rt::SupervisorOptions so;
  so.start = rt::TaskStart::kHanging;
  so.rungs = kRungs;
  rt::Supervisor supervisor;
  supervisor.Configure(c, so);
  const std::vector<brachio::world::Point> task_bars = rt::TaskBars(c, so.rungs);
  ASSERT_EQ(task_bars.size(), static_cast<std::size_t>(kRungs + 2));
  rt::SimulatedRobot robot(c.model.parameters, task_bars, rt::StartPose::kHanging,
                           rt::SimulatedRobotOptionsFor(c, c.model, 3));
  rt::RunOptions run;
  run.max_time = 40.0;
  run.log_path = (log.dir / "hanging.csv").string();
  const rt::RunResult result = rt::RunTask(supervisor, c, robot, run);
  ASSERT_EQ(result.outcome, rt::Outcome::kCompleted) << result.reason;

  const viz::RobotScene scene = viz::LoadScene(run.log_path, c.model.parameters, {});
  ExpectSameBars(scene.bars, BarsOf(task_bars), 1e-9);
  // The same log as brachio wrote it before the pivot columns: the start is told from the
  // hanging estimate, the bars reconstructed.
  const std::string oldest = (log.dir / "hanging_oldest.csv").string();
  WriteWithoutColumns(run.log_path, kPivotColumns, oldest);
  const viz::RobotScene old = viz::LoadScene(oldest, c.model.parameters, {});
  EXPECT_NE(old.note.find("hanging from bar 0"), std::string::npos) << old.note;
  ExpectSameBars(old.bars, BarsOf(task_bars), 1e-9);
  const auto lines = SplitCsv(ReadText(run.log_path));
  ASSERT_EQ(scene.poses.size(), lines.size() - 1);
  const int event = Index(lines[0], "event");
  const std::vector<Vector2> bars = BarsOf(task_bars);
  int grasps = 0;
  double worst_pivot = 0.0, worst_grasp = 0.0;
  for (std::size_t i = 0; i < scene.poses.size(); ++i) {
    const viz::RobotPose& pose = scene.poses[i];
    const viz::ArmPoints a = viz::PointsOf(c.model.parameters, pose);
    worst_pivot = std::max(worst_pivot, NearestBar(Pivot(a, pose), bars));
    if (lines[i + 1][static_cast<std::size_t>(event)] == "grasped") {
      ++grasps;
      const double d = Distance(Free(a, pose), pose.pivot + Vector2(kSpacing, 0.0));
      worst_grasp = std::max(worst_grasp, d);
      EXPECT_LE(d, kGrabRadius) << "t = " << pose.t;
    }
  }
  EXPECT_EQ(grasps, kRungs + 1);
  EXPECT_LT(worst_pivot, 1e-12);
  // Hanging at the start: the free gripper straight below the first bar, l1 + l2 down.
  ExpectPoint(Free(viz::PointsOf(c.model.parameters, scene.poses.front()), scene.poses.front()), 0.0,
              -(c.model.parameters.l1 + c.model.parameters.l2), 1e-9, "hanging gripper");
  std::printf("[ measured ] from hanging: %zu poses, %d grasps, free gripper at the grasp max %.2e m\n",
              scene.poses.size(), grasps, worst_grasp);
}

// A log written before the y columns reads as bars at y = 0: the same scene as the full log's
// (this ladder's bars are all at y = 0), with a note saying so.
TEST_F(VizRunLog, LogWithoutYColumnsReadsBarsAtHeightZero) {
  const RunLog& log = Log();
  ASSERT_TRUE(log.ok);
  const std::string path = (log.dir / "run_no_y.csv").string();
  WriteWithoutColumns(log.path, kYColumns, path);
  const viz::RobotScene full = viz::LoadScene(log.path, log.config.model.parameters, {});
  const viz::RobotScene old = viz::LoadScene(path, log.config.model.parameters, {});
  EXPECT_NE(old.note.find("no pivot_y column"), std::string::npos) << old.note;
  EXPECT_NE(old.note.find("y = 0"), std::string::npos) << old.note;
  ExpectSameBars(old.bars, BarsOf(log.task_bars), 1e-9);
  ASSERT_EQ(old.poses.size(), full.poses.size());
  for (std::size_t i = 0; i < old.poses.size(); ++i) {
    EXPECT_EQ(old.poses[i].pivot, full.poses[i].pivot) << "row " << i;
    EXPECT_EQ(old.poses[i].pivot_arm, full.poses[i].pivot_arm) << "row " << i;
    EXPECT_EQ(old.poses[i].theta1, full.poses[i].theta1) << "row " << i;
  }
}

// The oldest log (no pivot columns at all) is drawn, not refused: the controller's estimate on
// the pivot it believed in, the bars reconstructed from its gripper distances. Every pose's
// pivot and arm are the ones the full log names (the row of a swap still on the old pivot,
// where the estimate logged is), and the bars are the task's.
TEST_F(VizRunLog, OldestLogWithoutPivotColumnsIsDrawnFromTheEstimate) {
  const RunLog& log = Log();
  ASSERT_TRUE(log.ok);
  const Parameters& p = log.config.model.parameters;
  const std::string path = (log.dir / "run_oldest.csv").string();
  WriteWithoutColumns(log.path, kPivotColumns, path);
  const viz::RobotScene scene = viz::LoadScene(path, p, {});
  EXPECT_EQ(scene.note.rfind("this log has no pivot_x column", 0), 0u) << scene.note;
  EXPECT_NE(scene.note.find("from the ceiling"), std::string::npos) << scene.note;
  ExpectSameBars(scene.bars, BarsOf(log.task_bars), 1e-9);
  double worst_bar = 0.0;
  for (const Vector2& b : scene.bars) worst_bar = std::max(worst_bar, NearestBar(b, BarsOf(log.task_bars)));

  const auto lines = SplitCsv(ReadText(log.path));
  ASSERT_EQ(scene.poses.size(), lines.size() - 1);
  const auto& h = lines[0];
  const int event = Index(h, "event"), th1 = Index(h, "theta1_est"), th2 = Index(h, "theta2_est"),
            arm = Index(h, "pivot_arm"), px = Index(h, "pivot_x");
  ASSERT_GE(std::min({event, th1, th2, arm, px}), 0);
  double worst_pivot = 0.0;
  int swaps = 0;
  for (std::size_t i = 0; i < scene.poses.size(); ++i) {
    const auto& row = lines[i + 1];
    // The full log names the new pivot on the swap's row; the estimate there is the old one's.
    const auto& named = row[static_cast<std::size_t>(event)] == "swap_arms" ? lines[i] : row;
    if (row[static_cast<std::size_t>(event)] == "swap_arms") ++swaps;
    const viz::RobotPose& pose = scene.poses[i];
    EXPECT_EQ(pose.theta1, std::stod(row[static_cast<std::size_t>(th1)])) << "row " << i;
    EXPECT_EQ(pose.theta2, std::stod(row[static_cast<std::size_t>(th2)])) << "row " << i;
    EXPECT_EQ(pose.pivot_arm, std::stoi(named[static_cast<std::size_t>(arm)])) << "row " << i;
    EXPECT_EQ(pose.pivot.y(), 0.0) << "row " << i;
    worst_pivot = std::max(worst_pivot, std::abs(pose.pivot.x() - std::stod(named[static_cast<std::size_t>(px)])));
  }
  EXPECT_EQ(swaps, kRungs);
  EXPECT_LT(worst_pivot, 1e-9);
  std::printf("[ measured ] log without pivot columns: bars reconstructed within %.2e m, pivots within %.2e m\n",
              worst_bar, worst_pivot);

  // Its gripper distances still tell the model: read with 0.6 m links it is refused.
  Parameters other = p;
  other.l1 = other.l2 = 0.6;
  try {
    viz::LoadScene(path, other, {});
    ADD_FAILURE() << "a log of 0.5 m links was accepted with 0.6 m links";
  } catch (const InputError& e) {
    EXPECT_EQ(e.source(), path);
    EXPECT_NE(e.field().find("column gripper_distance"), std::string::npos) << e.what();
  }
}

// --- LoadScene: bars at different heights --------------------------------------------------------

// A log of a task on bars at different heights, its rows written by the run log's own writer
// (AppendLogRow) from reports the test makes up: bar 0 at the origin, then (0.55, 0.08),
// (1.2, -0.05), (1.8, 0.04). On the first rung the controller hangs from bar 1 on arm A and
// goes for bar 2, on the second from bar 2 on arm B for bar 3; the simulated robot's truth is on
// the first rows, none (a real robot) on the last. The scene's bars are those points, each
// pose's pivot the truth's or the controller's point, the pivot gripper drawn on it.
TEST(VizRunLogHeights, BarsAtDifferentHeightsAreDrawnWhereTheLogPutsThem) {
  const Parameters p = Table1();
  const std::vector<Vector2> bars = {{0.0, 0.0}, {0.55, 0.08}, {1.2, -0.05}, {1.8, 0.04}};
  // The free gripper from the pivot (docs/conventions.md), by hand.
  const auto gripper = [&](double th1, double th2) {
    return Vector2(p.l1 * std::sin(th1) + p.l2 * std::sin(th1 + th2), -p.l1 * std::cos(th1) - p.l2 * std::cos(th1 + th2));
  };
  struct Row {
    double t;
    rt::Phase phase;
    rt::TaskEvent event;
    int rung;  // pivot bar rung + 1, target rung + 2, arm rung % 2
    double th1, th2;
    bool truth;
  };
  const std::vector<Row> rows = {
      {0.0, rt::Phase::kCalibrate, rt::TaskEvent::kNone, 0, -0.7, -1.7, true},
      {0.1, rt::Phase::kSwing, rt::TaskEvent::kLadderLawOn, 0, -0.5, -1.2, true},
      {0.2, rt::Phase::kSwing, rt::TaskEvent::kNone, 0, 0.1, -0.4, true},
      {0.3, rt::Phase::kClosing, rt::TaskEvent::kNone, 0, 0.6, 0.3, true},
      {0.4, rt::Phase::kSwing, rt::TaskEvent::kNone, 1, -0.6, -1.5, false},
      {0.5, rt::Phase::kSwing, rt::TaskEvent::kNone, 1, 0.4, -0.2, false},
  };
  std::string text = rt::LogHeader() + "\n";
  for (const Row& r : rows) {
    const Vector2 pivot = bars[static_cast<std::size_t>(r.rung + 1)], target = bars[static_cast<std::size_t>(r.rung + 2)];
    rt::StepReport report;
    report.phase = r.phase;
    report.event = r.event;
    report.estimate << r.th1, r.th2, 0.0, 0.0;
    report.gripper_distance = (gripper(r.th1, r.th2) - (target - pivot)).norm();
    report.pivot_arm = r.rung % 2;
    report.pivot_x = pivot.x();
    report.pivot_y = pivot.y();
    report.target_x = target.x();
    report.target_y = target.y();
    rt::RobotTruth truth;
    truth.q[0] = r.th1 + 0.01;  // the truth a little off the estimate
    truth.q[1] = r.th2 - 0.02;
    truth.pivot_arm = r.rung % 2;
    truth.pivot_x = pivot.x();
    truth.pivot_y = pivot.y();
    const rt::Command command;
    const rt::SensorReading reading;
    rt::AppendLogRow({r.t, report, command, reading, true, r.truth ? &truth : nullptr}, text);
  }
  TempDir dir;
  const std::string path = dir.File("heights.csv");
  WriteText(path, text);

  const viz::RobotScene scene = viz::LoadScene(path, p, {});
  EXPECT_EQ(scene.note, "");
  ExpectSameBars(scene.bars, bars, 1e-12);
  ASSERT_EQ(scene.poses.size(), rows.size());
  for (std::size_t i = 0; i < rows.size(); ++i) {
    SCOPED_TRACE(i);
    const Row& r = rows[i];
    const viz::RobotPose& pose = scene.poses[i];
    const Vector2 pivot = bars[static_cast<std::size_t>(r.rung + 1)];
    ExpectPoint(pose.pivot, pivot.x(), pivot.y(), 0.0, "pivot");
    EXPECT_EQ(pose.pivot_arm, r.rung % 2);
    EXPECT_EQ(pose.theta1, r.truth ? r.th1 + 0.01 : r.th1);
    EXPECT_EQ(pose.theta2, r.truth ? r.th2 - 0.02 : r.th2);
    const viz::ArmPoints a = viz::PointsOf(p, pose);
    ExpectPoint(pose.pivot_arm == 0 ? a.gripper_a : a.gripper_b, pivot.x(), pivot.y(), 1e-12, "pivot gripper");
    const Vector2 free = pose.pivot_arm == 0 ? a.gripper_b : a.gripper_a;
    const Vector2 g = pivot + gripper(pose.theta1, pose.theta2);
    ExpectPoint(free, g.x(), g.y(), 1e-12, "free gripper");
  }

  // The same log read with 0.6 m links: the controller's distances to the raised and lowered
  // bars say it was another model.
  Parameters other = p;
  other.l1 = other.l2 = 0.6;
  EXPECT_THROW(viz::LoadScene(path, other, {}), InputError);
}

// --- io::ReadCsvText, io::ParseCsvNumber ---------------------------------------------------------

// Empty cells are kept (a trailing ",," is two empty cells), CRLF line ends are stripped, blank
// lines are skipped, and each row knows its file line.
TEST(VizCsvText, KeepsEmptyCellsAndFileLines) {
  TempDir dir;
  const std::string path = dir.File("cells.csv");
  WriteText(path, "a,b,c\r\n1,,\r\n\n,2,3\n\r\nx,y,z\n");
  const io::TextTable table = io::ReadCsvText(path);
  ASSERT_EQ(table.columns, (std::vector<std::string>{"a", "b", "c"}));
  ASSERT_EQ(table.rows.size(), 3u);
  EXPECT_EQ(table.rows[0], (std::vector<std::string>{"1", "", ""}));
  EXPECT_EQ(table.rows[1], (std::vector<std::string>{"", "2", "3"}));
  EXPECT_EQ(table.rows[2], (std::vector<std::string>{"x", "y", "z"}));
  EXPECT_EQ(table.line_numbers, (std::vector<int>{2, 4, 6}));
  EXPECT_EQ(table.Column("a"), 0);
  EXPECT_EQ(table.Column("c"), 2);
  EXPECT_EQ(table.Column("d"), -1);
  EXPECT_EQ(table.Column(""), -1);
}

// A row of another width is an error naming the file and its line (blank lines counted).
TEST(VizCsvText, WidthMismatchNamesTheLine) {
  TempDir dir;
  const std::string path = dir.File("ragged.csv");
  WriteText(path, "a,b,c\n1,2,3\n\n4,5,6,\n");
  try {
    io::ReadCsvText(path);
    FAIL() << "a 4-cell row under a 3-column header was accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.source(), path);
    EXPECT_EQ(e.field(), "line 4") << e.what();
    EXPECT_NE(e.message().find("expected 3 columns, got 4"), std::string::npos) << e.what();
  }
  const std::string short_row = dir.File("short.csv");
  WriteText(short_row, "a,b,c\n1,2\n");
  try {
    io::ReadCsvText(short_row);
    FAIL() << "a 2-cell row was accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "line 2") << e.what();
  }
  const std::string empty = dir.File("empty.csv");
  WriteText(empty, "\n\n");
  EXPECT_THROW(io::ReadCsvText(empty), InputError);
  EXPECT_THROW(io::ReadCsvText(dir.File("missing.csv")), InputError);
}

// Numbers parse exactly; empty, non-numeric, partly numeric or padded cells are errors naming
// the file, the line and the column.
TEST(VizCsvText, ParseCsvNumberRejectsNonNumbers) {
  TempDir dir;
  const std::string path = dir.File("numbers.csv");
  WriteText(path, "good,empty,word,tail,space,exp\n-2.5,,abc,1.5x, 1,1e-3\n");
  const io::TextTable table = io::ReadCsvText(path);
  ASSERT_EQ(table.rows.size(), 1u);
  EXPECT_EQ(io::ParseCsvNumber(table, 0, 0, path), -2.5);
  EXPECT_EQ(io::ParseCsvNumber(table, 0, 5, path), 1e-3);
  for (std::size_t c = 1; c <= 4; ++c) {
    SCOPED_TRACE(table.columns[c]);
    try {
      io::ParseCsvNumber(table, 0, c, path);
      ADD_FAILURE() << "'" << table.rows[0][c] << "' parsed as a number";
    } catch (const InputError& e) {
      EXPECT_EQ(e.source(), path);
      EXPECT_EQ(e.field(), "line 2, column " + table.columns[c]) << e.what();
    }
  }
  // ReadCsv (numeric tables) is built on it: the empty cell is refused there too.
  EXPECT_THROW(io::ReadCsv(path), InputError);
  const std::string numeric = dir.File("numeric.csv");
  WriteText(numeric, "x,y\n1,2\n0.125,-3e2\n");
  const io::Table t = io::ReadCsv(numeric);
  ASSERT_EQ(t.rows.size(), 2u);
  EXPECT_EQ(t.rows[1], (std::vector<double>{0.125, -300.0}));
}

}  // namespace
