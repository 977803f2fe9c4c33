#include "brachio/viz/robot_figure.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "brachio/common/error.h"
#include "brachio/io/csv.h"
#include "brachio/io/plot.h"
#include "brachio/runtime/run_log.h"
#include "brachio/runtime/supervisor.h"

namespace brachio::viz {
namespace {

// Adds a bar unless one is already within a micrometre.
void AddBar(std::vector<Vector2>& bars, const Vector2& bar) {
  for (const Vector2& b : bars) {
    if ((b - bar).norm() < 1e-6) return;
  }
  bars.push_back(bar);
}

// The column's index; throws InputError naming it when the file lacks it.
std::size_t RequireColumn(const io::TextTable& table, const std::string& name, const std::string& path,
                          const std::string& kind) {
  const int c = table.Column(name);
  if (c < 0) throw InputError(path, name, fmt::format("missing column (expected in a {})", kind));
  return static_cast<std::size_t>(c);
}

// A scene of `p`'s links with the pivot's bar and room for `poses` poses.
RobotScene EmptyScene(const model::Parameters& p, const std::string& path, std::size_t poses) {
  RobotScene scene;
  scene.geometry = p;
  scene.source = path;
  scene.bars.emplace_back(0.0, 0.0);
  scene.poses.reserve(poses);
  return scene;
}

// Adds a pose read from file line `line`; time must not go backwards.
void Append(RobotScene& scene, RobotPose pose, int line) {
  if (!scene.poses.empty() && pose.t < scene.poses.back().t) {
    throw InputError(scene.source, fmt::format("line {}, column t", line), "time goes backwards");
  }
  scene.poses.push_back(std::move(pose));
}

// The columns of a run log a scene is read from. A log of this version names the bars the
// controller hangs from and goes for as points (pivot_x, pivot_y, target_x, target_y) and the
// simulated robot's pivot (pivot_x_true, pivot_y_true); a log written before bars at different
// heights has no y columns (its bars are at y = 0); one written before the pivot columns has no
// pivot_arm, pivot_x, target_x or their truth (ControllerViewsFromDistances). -1: absent.
struct RunLogColumns {
  std::size_t t, phase, event, closed_a, closed_b, th1, th2, distance, th1_true, th2_true;
  int arm = -1, pivot_x = -1, pivot_y = -1, target_x = -1, target_y = -1;
  int arm_true = -1, pivot_x_true = -1, pivot_y_true = -1;
};

RunLogColumns RunLogColumnsOf(const io::TextTable& table, const std::string& path) {
  const std::string kind = "brachio run log";
  const auto required = [&](runtime::LogColumn c) {
    return RequireColumn(table, runtime::LogColumnName(c), path, kind);
  };
  const auto optional = [&](runtime::LogColumn c) { return table.Column(runtime::LogColumnName(c)); };
  using runtime::LogColumn;
  RunLogColumns c{required(LogColumn::kTime),          required(LogColumn::kPhase),
                  required(LogColumn::kEvent),         required(LogColumn::kClosedA),
                  required(LogColumn::kClosedB),       required(LogColumn::kTheta1Estimate),
                  required(LogColumn::kTheta2Estimate), required(LogColumn::kGripperDistance),
                  required(LogColumn::kTheta1True),    required(LogColumn::kTheta2True)};
  // The pivot columns come together, and so do their y columns.
  const auto with = [&](runtime::LogColumn column) { return static_cast<int>(required(column)); };
  if (optional(LogColumn::kPivotX) < 0) return c;  // written before the pivot columns
  c.pivot_x = with(LogColumn::kPivotX);
  c.arm = with(LogColumn::kPivotArm);
  c.target_x = with(LogColumn::kTargetX);
  c.arm_true = with(LogColumn::kPivotArmTrue);
  c.pivot_x_true = with(LogColumn::kPivotXTrue);
  if (optional(LogColumn::kPivotY) < 0) return c;  // written before bars at different heights
  c.pivot_y = with(LogColumn::kPivotY);
  c.target_y = with(LogColumn::kTargetY);
  c.pivot_y_true = with(LogColumn::kPivotYTrue);
  return c;
}

// Where the controller hangs and what it goes for on one row.
struct ControllerView {
  Vector2 pivot = Vector2::Zero();
  Vector2 target = Vector2::Zero();
  int arm = 0;
};

// A point of two columns, the y one absent (-1) in logs of bars at one height: y = 0.
Vector2 PointOf(const io::TextTable& table, std::size_t row, int x, int y, const std::string& path) {
  return Vector2(io::ParseCsvNumber(table, row, static_cast<std::size_t>(x), path, true),
                 y < 0 ? 0.0 : io::ParseCsvNumber(table, row, static_cast<std::size_t>(y), path, true));
}

// The controller's view on every row of a log written before the pivot columns, from what it
// did log. It started on arm A, hanging from bar 0, or, its estimated free gripper starting at
// the pivot's height behind it, from the ceiling, on bar 1 one rung spacing ahead of bar 0
// (the two-bar pose it was given); it swapped arms at each swap_arms, its estimate in the new
// pivot's frame from the next row on. Its bars were at y = 0 and each target one spacing ahead
// of the pivot: the first row on a pivot gives that spacing, the free gripper g with the logged
// distance D to the target putting it at g.x + sqrt(D² − g.y²) (ahead of the gripper).
std::vector<ControllerView> ControllerViewsFromDistances(const io::TextTable& table, const RunLogColumns& c,
                                                         const model::Parameters& p, const std::string& path,
                                                         bool& ceiling) {
  const std::size_t rows = table.rows.size();
  const auto gripper = [&](std::size_t r) {
    return model::GripperPosition(p, Vector2(io::ParseCsvNumber(table, r, c.th1, path, true),
                                             io::ParseCsvNumber(table, r, c.th2, path, true)));
  };
  // The spacing from the first row of the segment that starts at `first`, preferring one without
  // an event.
  const auto spacing_from = [&](std::size_t first) {
    std::size_t r = first;
    for (std::size_t k = first; k < rows; ++k) {
      const std::string& event = table.rows[k][c.event];
      if (event.empty()) {
        r = k;
        break;
      }
      if (event == "swap_arms") break;  // the segment's end
    }
    const Vector2 g = gripper(r);
    const double d = io::ParseCsvNumber(table, r, c.distance, path, true);
    return g.x() + std::sqrt(std::max(d * d - g.y() * g.y(), 0.0));
  };
  const Vector2 g0 = gripper(0);
  ceiling = std::abs(g0.y()) < 0.01 && g0.x() < -0.01;
  std::vector<ControllerView> views(rows);
  ControllerView view;
  double spacing = spacing_from(0);
  view.pivot = ceiling ? Vector2(spacing, 0.0) : Vector2::Zero();
  for (std::size_t r = 0; r < rows; ++r) {
    view.target = view.pivot + Vector2(spacing, 0.0);
    views[r] = view;
    if (table.rows[r][c.event] == "swap_arms" && r + 1 < rows) {
      view.pivot = view.target;
      view.arm = 1 - view.arm;
      spacing = spacing_from(r + 1);
    }
  }
  return views;
}

// The controller's view on every row, as the log names it or (an older log) reconstructed, and
// the note saying what was assumed ("" for a log of this version).
std::vector<ControllerView> ControllerViews(const io::TextTable& table, const RunLogColumns& c,
                                            const model::Parameters& p, const std::string& path, std::string& note) {
  if (c.pivot_x < 0) {
    bool ceiling = false;
    std::vector<ControllerView> views = ControllerViewsFromDistances(table, c, p, path, ceiling);
    note = fmt::format("this log has no pivot_x column (written before run logs named their bars): the controller's "
                       "estimate is drawn, on bars assumed at y = 0, each the rung spacing its logged gripper "
                       "distances give ahead of the last ({})",
                       ceiling ? "from the ceiling: bar 0 one spacing behind the pivot" : "hanging from bar 0");
    return views;
  }
  if (c.pivot_y < 0) note = "this log has no pivot_y column (written before bars at different heights): bars read at y = 0";
  std::vector<ControllerView> views(table.rows.size());
  for (std::size_t r = 0; r < table.rows.size(); ++r) {
    views[r].pivot = PointOf(table, r, c.pivot_x, c.pivot_y, path);
    views[r].target = PointOf(table, r, c.target_x, c.target_y, path);
    views[r].arm = io::ParseCsvNumber(table, r, static_cast<std::size_t>(c.arm), path, true) != 0.0 ? 1 : 0;
  }
  return views;
}

RobotScene LoadRunLog(const io::TextTable& table, const model::Parameters& p, const std::string& path) {
  const RunLogColumns c = RunLogColumnsOf(table, path);
  RobotScene scene = EmptyScene(p, path, table.rows.size());
  const std::vector<ControllerView> views = ControllerViews(table, c, p, path, scene.note);
  const bool has_truth_pivot = c.pivot_x_true >= 0;
  for (std::size_t r = 0; r < table.rows.size(); ++r) {
    const auto number = [&](std::size_t col) { return io::ParseCsvNumber(table, r, col, path, true); };
    const ControllerView& view = views[r];
    RobotPose pose;
    pose.t = number(c.t);
    pose.phase = table.rows[r][c.phase];
    runtime::Phase known_phase{};
    if (!ParseName(pose.phase, known_phase)) {
      throw InputError(path, fmt::format("line {}, column phase", table.line_numbers[r]),
                       fmt::format("'{}' is not a phase of a brachio run ({})", pose.phase,
                                   ChoiceList<runtime::Phase>(", ")));
    }
    runtime::TaskEvent known_event{};
    if (!ParseName(table.rows[r][c.event], known_event)) {
      throw InputError(path, fmt::format("line {}, column event", table.line_numbers[r]),
                       fmt::format("'{}' is not an event of a brachio run", table.rows[r][c.event]));
    }
    pose.closed[0] = number(c.closed_a) != 0.0;
    pose.closed[1] = number(c.closed_b) != 0.0;
    // The simulated robot's truth where the log has it on its own pivot, else the controller's
    // estimate on the pivot it believes in.
    const bool truth = has_truth_pivot && !table.rows[r][c.th1_true].empty();
    pose.theta1 = number(truth ? c.th1_true : c.th1);
    pose.theta2 = number(truth ? c.th2_true : c.th2);
    pose.pivot_arm = truth ? (number(static_cast<std::size_t>(c.arm_true)) != 0.0 ? 1 : 0) : view.arm;
    pose.pivot = truth ? PointOf(table, r, c.pivot_x_true, c.pivot_y_true, path) : view.pivot;
    // The controller's distance from its estimated gripper to the target, with its model's links
    // (on a row without an event, where the estimate, pivot and target logged are the ones it used).
    if (table.rows[r][c.event].empty()) {
      const Vector2 gripper = model::GripperPosition(p, Vector2(number(c.th1), number(c.th2)));
      const double drawn = (gripper - (view.target - view.pivot)).norm();
      const double logged = number(c.distance);
      if (std::abs(drawn - logged) > 1e-6) {
        throw InputError(path, fmt::format("line {}, column gripper_distance", table.line_numbers[r]),
                         fmt::format("the logged gripper distance {:.6g} m is not the {:.6g} m that links of l1 = {} m, "
                                     "l2 = {} m give; pass the model the run was made with (--model)",
                                     logged, drawn, p.l1, p.l2));
      }
    }
    AddBar(scene.bars, pose.pivot);
    AddBar(scene.bars, view.pivot);
    // The bar it goes for, while it goes for it (after the last rung the supervisor's next
    // target is a bar the task does not have).
    if (pose.phase == "swing" || pose.phase == "swingup" || pose.phase == "closing") AddBar(scene.bars, view.target);
    Append(scene, std::move(pose), table.line_numbers[r]);
  }
  return scene;
}

RobotScene LoadTrajectory(const io::TextTable& table, const model::Parameters& p, const std::string& path) {
  const std::string kind = "brachio simulate trajectory";
  const std::size_t t = RequireColumn(table, "t", path, kind);
  const std::size_t th1 = RequireColumn(table, "theta1", path, kind);
  const std::size_t th2 = RequireColumn(table, "theta2", path, kind);
  const std::size_t gx = RequireColumn(table, "gripper_x", path, kind);
  const std::size_t gy = RequireColumn(table, "gripper_y", path, kind);
  RobotScene scene = EmptyScene(p, path, table.rows.size());
  for (std::size_t r = 0; r < table.rows.size(); ++r) {
    const auto number = [&](std::size_t c) { return io::ParseCsvNumber(table, r, c, path, true); };
    RobotPose pose;
    pose.t = number(t);
    pose.theta1 = number(th1);
    pose.theta2 = number(th2);
    const Vector2 logged(number(gx), number(gy));
    const Vector2 drawn = model::GripperPosition(p, Vector2(pose.theta1, pose.theta2));
    if ((logged - drawn).norm() > 1e-6) {
      throw InputError(path, fmt::format("line {}, column gripper_x", table.line_numbers[r]),
                       fmt::format("the logged gripper is {:.3g} m from where links of l1 = {} m, l2 = {} m put it; "
                                   "pass the model the trajectory was simulated with (--model)",
                                   (logged - drawn).norm(), p.l1, p.l2));
    }
    if (r == 0 && std::abs(logged.y()) < 1e-6 && std::abs(logged.x()) > 1e-6) {
      AddBar(scene.bars, Vector2(logged.x(), 0.0));   // a ladder start: the gripper on the rear bar
      AddBar(scene.bars, Vector2(-logged.x(), 0.0));  // and the bar ahead
    }
    Append(scene, std::move(pose), table.line_numbers[r]);
  }
  return scene;
}

// The x and y ranges that hold every drawn point, with a margin, m.
struct Extent {
  double x0 = 0, x1 = 0, y0 = 0, y1 = 0;
};

Extent ExtentOf(const RobotScene& scene, const std::vector<RobotPose>& poses) {
  Extent e{std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity(),
           std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity()};
  const auto take = [&](const Vector2& v) {
    e.x0 = std::min(e.x0, v.x());
    e.x1 = std::max(e.x1, v.x());
    e.y0 = std::min(e.y0, v.y());
    e.y1 = std::max(e.y1, v.y());
  };
  for (const Vector2& b : scene.bars) take(b);
  for (const RobotPose& pose : poses) {
    const ArmPoints a = PointsOf(scene.geometry, pose);
    take(a.gripper_a);
    take(a.elbow);
    take(a.gripper_b);
  }
  const double margin = 0.12;
  e.x0 -= margin;
  e.x1 += margin;
  e.y0 -= margin;
  e.y1 = std::max(e.y1 + margin, 0.15);
  return e;
}

std::string Point(const Vector2& v) { return fmt::format("{:.6f} {:.6f}", v.x(), v.y()); }

// gnuplot string literal in double quotes (titles are drawn noenhanced).
std::string Quoted(const std::string& text) {
  std::string out = "\"";
  for (const char c : text) {
    if (c == '"' || c == '\\') out += '\\';
    if (static_cast<unsigned char>(c) >= 0x20) out += c;
  }
  return out + "\"";
}

void CheckScene(const RobotScene& scene, const std::string& flag) {
  if (scene.poses.empty()) throw InputError(scene.source.empty() ? flag : scene.source, "", "no poses to draw");
}

}  // namespace

ArmPoints PointsOf(const model::Parameters& p, const RobotPose& pose) noexcept {
  const Vector2 q(pose.theta1, pose.theta2);
  const Vector2 elbow = pose.pivot + model::ElbowPosition(p, q);
  const Vector2 free_gripper = pose.pivot + model::GripperPosition(p, q);
  ArmPoints a;
  a.elbow = elbow;
  a.gripper_a = pose.pivot_arm == 0 ? pose.pivot : free_gripper;
  a.gripper_b = pose.pivot_arm == 0 ? free_gripper : pose.pivot;
  return a;
}

RobotScene SceneFromSimulation(const model::Parameters& p, const sim::SimulationResult& result,
                               const std::vector<Vector2>& bars) {
  RobotScene scene;
  scene.geometry = p;
  scene.source = "simulation";
  scene.bars.emplace_back(0.0, 0.0);
  for (const Vector2& b : bars) AddBar(scene.bars, b);
  scene.poses.reserve(result.trajectory.size());
  for (const sim::Sample& s : result.trajectory) {
    RobotPose pose;
    pose.t = s.t;
    pose.theta1 = s.x[0];
    pose.theta2 = s.x[1];
    scene.poses.push_back(pose);
  }
  return scene;
}

RobotScene LoadScene(const std::string& path, const model::Parameters& p, const std::vector<Vector2>& extra_bars) {
  const io::TextTable table = io::ReadCsvText(path);
  if (table.rows.empty()) throw InputError(path, "", "no rows after the header (nothing to draw)");
  RobotScene scene;
  if (table.Column(runtime::LogColumnName(runtime::LogColumn::kPhase)) >= 0) {
    scene = LoadRunLog(table, p, path);
  } else if (table.Column("theta1") >= 0) {
    scene = LoadTrajectory(table, p, path);
  } else {
    throw InputError(path, "columns",
                     "neither a brachio simulate trajectory (t,theta1,theta2,...,gripper_x,gripper_y) nor a "
                     "brachio run log (t,phase,...)");
  }
  for (const Vector2& b : extra_bars) AddBar(scene.bars, b);
  return scene;
}

long ResampleCount(const RobotScene& scene, double t_begin, double t_end, double step) noexcept {
  if (scene.poses.empty() || !(step > 0.0)) return 0;
  t_begin = std::max(t_begin, scene.poses.front().t);
  t_end = std::min(t_end, scene.poses.back().t);
  if (t_end < t_begin) return 0;
  const double intervals = std::floor((t_end - t_begin) / step + 1e-9);
  if (!(intervals < 1e15)) return std::numeric_limits<long>::max();
  const long n = static_cast<long>(intervals);
  return n + 1 + (t_begin + static_cast<double>(n) * step < t_end - 1e-9 ? 1 : 0);
}

std::vector<RobotPose> Resample(const RobotScene& scene, double t_begin, double t_end, double step) {
  std::vector<RobotPose> out;
  if (scene.poses.empty() || !(step > 0.0)) return out;
  t_begin = std::max(t_begin, scene.poses.front().t);
  t_end = std::min(t_end, scene.poses.back().t);
  if (t_end < t_begin) return out;  // the window holds no part of the scene
  const auto at = [&](double t) {
    // The last pose at or before t, allowing for rounding in t = t_begin + k·step.
    auto it = std::upper_bound(scene.poses.begin(), scene.poses.end(), t + 1e-9,
                               [](double value, const RobotPose& pose) { return value < pose.t; });
    return it == scene.poses.begin() ? *it : *(it - 1);
  };
  const long n = ResampleCount(scene, t_begin, t_end, step) > 0
                     ? static_cast<long>(std::floor((t_end - t_begin) / step + 1e-9))
                     : 0;
  out.reserve(static_cast<std::size_t>(n) + 2);
  for (long k = 0; k <= n; ++k) {
    const double t = t_begin + static_cast<double>(k) * step;
    RobotPose pose = at(t);
    pose.t = t;
    out.push_back(std::move(pose));
  }
  if (t_begin + static_cast<double>(n) * step < t_end - 1e-9) out.push_back(at(t_end));
  return out;
}

int PlotStroboscope(const RobotScene& scene, const std::string& output_path, const StroboscopeOptions& o,
                    const std::string& flag) {
  CheckScene(scene, flag);
  if (!(o.interval > 0.0)) throw InputError(kFigureOptionsSource, "interval", "must be > 0 s");
  const std::string terminal = io::TerminalFor(output_path, flag, o.width, o.height);
  const long count = ResampleCount(scene, o.t_begin, o.t_end, o.interval);
  if (count > o.max_figures) {
    throw InputError(kFigureOptionsSource, "interval",
                     fmt::format("{} s apart makes {} stick figures, more than {}: raise the interval", o.interval, count,
                                 o.max_figures));
  }
  const std::vector<RobotPose> poses = Resample(scene, o.t_begin, o.t_end, o.interval);
  if (poses.empty()) throw InputError(flag, "", "the time window holds no pose to draw");
  const Extent e = ExtentOf(scene, poses);

  std::string arm_a, arm_b, held, bars, targets;
  for (const RobotPose& pose : poses) {
    const ArmPoints a = PointsOf(scene.geometry, pose);
    arm_a += fmt::format("{} {:.6f}\n{} {:.6f}\n\n", Point(a.gripper_a), pose.t, Point(a.elbow), pose.t);
    arm_b += fmt::format("{} {:.6f}\n{} {:.6f}\n\n", Point(a.elbow), pose.t, Point(a.gripper_b), pose.t);
    if (pose.closed[0]) held += Point(a.gripper_a) + "\n";
    if (pose.closed[1]) held += Point(a.gripper_b) + "\n";
  }
  const auto is_target = [&](const Vector2& b) {
    return std::any_of(o.targets.begin(), o.targets.end(), [&](const Vector2& t) { return (t - b).norm() < 1e-6; });
  };
  for (const Vector2& b : scene.bars) (is_target(b) ? targets : bars) += Point(b) + "\n";
  for (const Vector2& t : o.targets) {
    if (std::none_of(scene.bars.begin(), scene.bars.end(), [&](const Vector2& b) { return (t - b).norm() < 1e-6; })) {
      targets += Point(t) + "\n";
    }
  }

  const double t0 = poses.front().t;
  const double t1 = std::max(poses.back().t, t0 + 1e-6);
  std::string s = terminal + "\nset output '@OUTPUT@'\n";
  s += "$armA << EOD\n" + arm_a + "EOD\n$armB << EOD\n" + arm_b + "EOD\n";
  if (!held.empty()) s += "$held << EOD\n" + held + "EOD\n";
  if (!bars.empty()) s += "$bars << EOD\n" + bars + "EOD\n";
  if (!targets.empty()) s += "$targets << EOD\n" + targets + "EOD\n";
  s += "set title " + Quoted(o.title) + " noenhanced\n";
  s += "set xlabel 'x (m)'\nset ylabel 'y (m)'\nset size ratio -1\nset grid lc rgb '#dddddd'\n";
  s += fmt::format("set xrange [{:.4f}:{:.4f}]\nset yrange [{:.4f}:{:.4f}]\n", e.x0, e.x1, e.y0, e.y1);
  s += fmt::format("set cbrange [{:.6f}:{:.6f}]\nset cblabel 't (s)'\n", t0, t1);
  s += "set palette defined (0 '#440154', 0.25 '#3b528b', 0.5 '#21918c', 0.75 '#5ec962', 1 '#fde725')\n";
  s += "set bmargin 6\nset key at screen 0.5, screen 0.01 center bottom horizontal samplen 2\n";  // the legend under the x label

  s += "plot $armA using 1:2:3 with lines lw 2.5 lc palette title 'arm A', "
       "$armB using 1:2:3 with lines lw 1.5 dt 2 lc palette title 'arm B (dashed)'";
  if (!held.empty()) s += ", $held using 1:2 with points pt 7 ps 0.7 lc rgb 'black' title 'gripper on a bar'";
  if (!bars.empty()) s += ", $bars using 1:2 with points pt 6 ps 1.6 lw 2 lc rgb '#555555' title 'bar'";
  if (!targets.empty()) s += ", $targets using 1:2 with points pt 1 ps 3 lw 2.5 lc rgb '#d62728' title 'target bar'";
  s += "\n";
  io::RunGnuplot(s, output_path);
  return static_cast<int>(poses.size());
}

AnimationSummary Animate(const RobotScene& scene, const std::string& gif_path, const AnimationOptions& o,
                         const std::string& flag) {
  CheckScene(scene, flag);
  io::CheckFigurePath(gif_path, flag);
  if (gif_path.size() < 4 || gif_path.compare(gif_path.size() - 4, 4, ".gif") != 0) {
    throw InputError(flag, "", "'" + gif_path + "': expected a .gif file name for an animation");
  }
  if (!(o.fps >= 1.0 && o.fps <= 50.0)) {
    throw InputError(kFigureOptionsSource, "fps", fmt::format("{}: expected 1 to 50 frames per second", o.fps));
  }
  if (!(o.speed > 0.0 && o.speed <= 100.0)) {
    throw InputError(kFigureOptionsSource, "speed", fmt::format("{}: expected a playback speed in (0, 100]", o.speed));
  }
  const int delay = std::max(2, static_cast<int>(std::lround(100.0 / o.fps)));  // GIF delays are in 1/100 s
  AnimationSummary summary;
  summary.fps = 100.0 / delay;
  const double step = o.speed / summary.fps;
  const long count = ResampleCount(scene, scene.poses.front().t, scene.poses.back().t, step);
  if (count > o.max_frames) {
    throw InputError(kFigureOptionsSource, o.speed < 1.0 ? "speed" : "fps",
                     fmt::format("{:.4g} s of the run at {:.4g} fps and {}x speed is {} frames, more than {}: "
                                 "lower the frame rate or raise the speed",
                                 scene.poses.back().t - scene.poses.front().t, summary.fps, o.speed, count, o.max_frames));
  }
  const std::vector<RobotPose> frames = Resample(scene, scene.poses.front().t, scene.poses.back().t, step);
  summary.frames = static_cast<int>(frames.size());
  summary.duration = frames.back().t - frames.front().t;
  const Extent e = ExtentOf(scene, frames);

  std::string arm_a, arm_b, grips, trail, times, phases, bars;
  const int n = summary.frames;
  for (int i = 0; i < n; ++i) {
    const RobotPose& pose = frames[static_cast<std::size_t>(i)];
    const ArmPoints a = PointsOf(scene.geometry, pose);
    const char* sep = i + 1 < n ? "\n\n" : "";
    arm_a += Point(a.gripper_a) + "\n" + Point(a.elbow) + "\n" + sep;
    arm_b += Point(a.elbow) + "\n" + Point(a.gripper_b) + "\n" + sep;
    // Point type 7 filled (closed), 6 ring (open); colours of arms A and B.
    grips += fmt::format("{} {} {}\n{} {} {}\n{}", Point(a.gripper_a), pose.closed[0] ? 7 : 6, 0x1f77b4,
                         Point(a.gripper_b), pose.closed[1] ? 7 : 6, 0xd62728, sep);
    trail += Point(pose.pivot_arm == 0 ? a.gripper_b : a.gripper_a) + "\n";
    times += fmt::format("T[{}] = {:.4f}\n", i + 1, pose.t);
    phases += fmt::format("P[{}] = {}\n", i + 1, Quoted(pose.phase));
  }
  for (const Vector2& b : scene.bars) bars += Point(b) + "\n";
  const int trail_frames = static_cast<int>(std::lround(1.5 * summary.fps));  // the last 1.5 s of playback

  std::string s = fmt::format("set terminal gif animate delay {} loop 0 size {},{} font 'DejaVuSans,11' "
                              "background rgb 'white'\nset output '@OUTPUT@'\n",
                              delay, o.width, o.height);
  s += "$armA << EOD\n" + arm_a + "\nEOD\n$armB << EOD\n" + arm_b + "\nEOD\n$grips << EOD\n" + grips +
       "\nEOD\n$trail << EOD\n" + trail + "EOD\n$bars << EOD\n" + bars + "EOD\n";
  s += fmt::format("array T[{}]\narray P[{}]\n", n, n) + times + phases;
  s += "set xlabel 'x (m)'\nset ylabel 'y (m)'\nset size ratio -1\nset grid lc rgb '#e5e5e5'\nunset key\n";
  s += fmt::format("set xrange [{:.4f}:{:.4f}]\nset yrange [{:.4f}:{:.4f}]\n", e.x0, e.x1, e.y0, e.y1);
  s += "TITLE = " + Quoted(o.title) + "\n";
  s += fmt::format("do for [i=0:{}] {{\n", n - 1);
  s += "  set title sprintf('%s   t = %.2f s   %s', TITLE, T[i+1], P[i+1]) noenhanced\n";
  s += fmt::format("  plot $bars using 1:2 with points pt 1 ps 3 lw 2 lc rgb 'black', \\\n"
                   "       $trail every ::(i > {0} ? i - {0} : 0)::i using 1:2 with points pt 7 ps 0.4 lc rgb '#999999', \\\n"
                   "       $armA index i using 1:2 with lines lw 5 lc rgb '#1f77b4', \\\n"
                   "       $armB index i using 1:2 with lines lw 5 lc rgb '#d62728', \\\n"
                   "       $grips index i using 1:2:3:4 with points pt variable ps 2.2 lw 2 lc rgb variable\n",
                   std::max(1, trail_frames));
  s += "}\n";
  io::RunGnuplot(s, gif_path);
  return summary;
}

}  // namespace brachio::viz
