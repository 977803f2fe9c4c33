#pragma once
/// @file Pictures of the robot itself: stroboscopic stick figures and animated GIFs.
///
/// A RobotScene is what such a picture needs, taken from a simulation, a `brachio simulate`
/// trajectory CSV or a `brachio run` log: the link lengths, the bars, and the robot's pose over
/// time as world positions (the pivot bar, the joint angles in the pivot arm's frame, which
/// physical arm hangs from it, and which grippers hold). Points are
///   elbow   = pivot + l1 (sin θ1, −cos θ1),
///   gripper = elbow + l2 (sin(θ1 + θ2), −cos(θ1 + θ2)),
/// with x to the right and y up (docs/conventions.md). Figures go through gnuplot (io/plot.h).

#include <limits>
#include <string>
#include <vector>

#include "brachio/model/dynamics.h"
#include "brachio/model/parameters.h"
#include "brachio/sim/simulator.h"

namespace brachio::viz {

/// What errors about AnimationOptions and StroboscopeOptions name as their source (fields:
/// "fps", "speed", "interval").
inline constexpr const char* kFigureOptionsSource = "figure options";

using model::Vector2;

/// The robot at one instant.
struct RobotPose {
  double t = 0.0;                 ///< s
  Vector2 pivot = Vector2::Zero();  ///< world position of the gripper on the pivot bar, m
  double theta1 = 0.0;            ///< rad, in the pivot arm's frame
  double theta2 = 0.0;            ///< rad
  int pivot_arm = 0;              ///< the physical arm hanging from the pivot: 0 = A, 1 = B
  bool closed[2] = {true, false}; ///< gripper A, gripper B closed (holding or closing on a bar)
  std::string phase;              ///< what the controller was doing ("" for a simulation)
};

/// The world points of a pose: gripper A, the elbow, gripper B.
struct ArmPoints {
  Vector2 gripper_a = Vector2::Zero();
  Vector2 elbow = Vector2::Zero();
  Vector2 gripper_b = Vector2::Zero();
};
ArmPoints PointsOf(const model::Parameters& p, const RobotPose& pose) noexcept;

struct RobotScene {
  model::Parameters geometry;     ///< only l1 and l2 are drawn
  std::vector<Vector2> bars;      ///< world positions, m
  std::vector<RobotPose> poses;   ///< in increasing time
  std::string source;             ///< where it came from (a file name, "simulation")
  /// What was assumed to draw an older run log, one line ("" when nothing was): a log without
  /// pivot_y (written before bars at different heights) or without pivot_x (before run logs
  /// named their bars).
  std::string note;
};

/// A simulation's trajectory (pivot at the origin, gripper A on it, gripper B free) with the
/// simulation's bars and the pivot's.
RobotScene SceneFromSimulation(const model::Parameters& p, const sim::SimulationResult& result,
                               const std::vector<Vector2>& bars);

/// Reads a `brachio simulate` trajectory CSV or a `brachio run` log, told apart by their
/// columns. A run log's poses are the simulated robot's true state when the log has it, else the
/// controller's estimate on the pivot it believes in; its bars are every bar the log names, as
/// points in the world frame (world/ladder.h: the task's first bar at the origin). Older run logs
/// load too, with `note` saying what was assumed: without the y columns every bar is at y = 0;
/// without the pivot columns (pivot_arm, pivot_x, target_x and their truth) the controller's
/// estimate is drawn on bars at y = 0 spaced as its logged gripper distances give them.
/// A simulate CSV has the pivot at the origin; its bars are
/// the pivot's, and, when the gripper starts on the pivot's level (a ladder start), the start
/// bar and its mirror image (the bar ahead). `extra_bars` are added to either. The log's
/// gripper columns are checked against `p`'s link lengths (a log of another model is an
/// error). Throws InputError naming the file and what is wrong.
RobotScene LoadScene(const std::string& path, const model::Parameters& p, const std::vector<Vector2>& extra_bars);

struct StroboscopeOptions {
  double interval = 0.1;   ///< s between stick figures
  double t_begin = 0.0;    ///< s
  double t_end = std::numeric_limits<double>::infinity();  ///< s
  std::string title;
  int width = 900;         ///< pixels (SVG: its size units)
  int height = 420;
  /// Bars drawn as the target ("+", larger); the others are drawn as small circles.
  std::vector<Vector2> targets;
  long max_figures = 2000;  ///< more is refused (raise the interval)
};

/// Overlaid stick figures every `interval`, coloured by time, the grippers that hold marked,
/// bars drawn, axes in metres at equal scale. Writes .svg or .png. Returns the figures drawn.
int PlotStroboscope(const RobotScene& scene, const std::string& output_path, const StroboscopeOptions& options,
                    const std::string& flag = "-o");

struct AnimationOptions {
  double fps = 25.0;       ///< frames per second of the GIF (1–50; the frame delay is in 1/100 s)
  double speed = 1.0;      ///< playback speed: 2 plays the run twice as fast
  int width = 720;
  int height = 400;
  std::string title;
  long max_frames = 4000;  ///< more is refused (lower fps or raise the speed)
};

struct AnimationSummary {
  int frames = 0;
  double fps = 0.0;        ///< what the GIF plays at (100 / its delay)
  double duration = 0.0;   ///< s of the scene shown
};

/// An animated GIF of the robot: both arms (A blue, B red), the grippers (filled: closed, open
/// ring: open), the bars, the free gripper's path so far, the time and phase in the title.
/// Throws InputError (naming `flag` for the path, `--fps`/`--speed` for those) for bad options.
AnimationSummary Animate(const RobotScene& scene, const std::string& gif_path, const AnimationOptions& options,
                         const std::string& flag = "-o");

/// The poses at t0, t0 + step, … up to the scene's end: each the last pose at or before that time.
std::vector<RobotPose> Resample(const RobotScene& scene, double t_begin, double t_end, double step);
/// How many poses Resample would return (computed without making them).
long ResampleCount(const RobotScene& scene, double t_begin, double t_end, double step) noexcept;

}  // namespace brachio::viz
