// `brachio animate LOG -o run.gif|run.svg|run.png`: the robot, bars and grippers over time,
// from a `brachio simulate` trajectory or a `brachio run` log.
#include <fmt/format.h>

#include <filesystem>
#include <iostream>
#include <limits>
#include <memory>

#include "brachio/common/error.h"
#include "brachio/viz/robot_figure.h"
#include "cli_util.h"
#include "commands.h"

namespace brachio::cli {
namespace {

struct AnimateOptions {
  std::string log;
  std::string output;
  std::string model = "table1";
  std::vector<std::string> bars;
  double fps = 25.0;
  double speed = 1.0;
  double interval = 0.1;
  std::string title;
  int width = 0;
  int height = 0;
};

// What was assumed to draw an older run log, once the figure is written.
void PrintNote(const std::string& log, const viz::RobotScene& scene) {
  if (!scene.note.empty()) std::cout << fmt::format("brachio animate: {}: {}\n", log, scene.note);
}

int Animate(const AnimateOptions& o) {
  const model::RobotModel m = LoadModelFor("--model", o.model);
  std::vector<viz::Vector2> bars;
  for (const std::string& text : o.bars) {
    const std::vector<double> v =
        ParseQuantityList(text, ',', "--bar", {Unit::kMeter}, "X,Y (m, world: the pivot bar of a simulation at 0,0)");
    if (v.size() != 2) throw InputError("--bar", "", fmt::format("'{}': expected X,Y (two numbers, m)", text));
    bars.emplace_back(v[0], v[1]);
  }
  const auto size_ok = [](int pixels) { return pixels == 0 || (pixels >= 100 && pixels <= 4000); };  // 0: default
  if (!size_ok(o.width) || !size_ok(o.height)) {
    throw InputError(!size_ok(o.width) ? "--width" : "--height", "", "expected 100 to 4000 pixels");
  }
  RequireOutputDirectory(o.output, "-o");
  const std::string extension = std::filesystem::path(o.output).extension().string();
  if (extension != ".gif" && extension != ".svg" && extension != ".png") {
    throw InputError("-o", "", fmt::format("'{}': expected a .gif (animation), .svg or .png (stick figures) file name", o.output));
  }
  const viz::RobotScene scene = viz::LoadScene(o.log, m.parameters, bars);
  FieldFlags flags(viz::kFigureOptionsSource);
  flags.Map("fps", "--fps");
  flags.Map("speed", "--speed");
  flags.Map("interval", "--interval");
  const std::string title = o.title.empty() ? std::filesystem::path(o.log).filename().string() : o.title;
  if (extension == ".gif") {
    viz::AnimationOptions a;
    a.fps = o.fps;
    a.speed = o.speed;
    a.title = title;
    if (o.width > 0) a.width = std::max(o.width, 100);
    if (o.height > 0) a.height = std::max(o.height, 100);
    const viz::AnimationSummary s = flags.Translate([&] { return viz::Animate(scene, o.output, a, "-o"); });
    PrintNote(o.log, scene);
    std::cout << fmt::format("brachio animate: {} -> {}: {} frames at {:.4g} fps, {:.3f} s of the run at {}x speed\n",
                             o.log, o.output, s.frames, s.fps, s.duration, o.speed);
  } else {
    viz::StroboscopeOptions st;
    st.interval = o.interval;
    st.title = title;
    if (o.width > 0) st.width = std::max(o.width, 100);
    if (o.height > 0) st.height = std::max(o.height, 100);
    const int n = flags.Translate([&] { return viz::PlotStroboscope(scene, o.output, st, "-o"); });
    PrintNote(o.log, scene);
    std::cout << fmt::format("brachio animate: {} -> {}: {} stick figures, {:.3g} s apart\n", o.log, o.output, n, o.interval);
  }
  return 0;
}

}  // namespace

Runner AddAnimateCommand(CLI::App& app) {
  auto o = std::make_shared<AnimateOptions>();
  CLI::App* cmd = app.add_subcommand(
      "animate", "Draw the robot, bars and grippers over time from a simulate trajectory or a run log");
  cmd->add_option("LOG", o->log, "trajectory CSV of brachio simulate, or log CSV of brachio run")->required();
  cmd->add_option("-o,--output", o->output, ".gif: an animation; .svg or .png: stroboscopic stick figures")->required();
  AddQuantityOption(cmd, "--fps", o->fps, Unit::kHertz, "frames per second of the GIF (1-50)");
  cmd->add_option("--speed", o->speed, "playback speed (2: twice as fast as the run)")->capture_default_str();
  AddQuantityOption(cmd, "--interval", o->interval, Unit::kSecond, "time between stick figures (.svg/.png), s");
  cmd->add_option("--model", o->model, "the model the log was made with (its link lengths are drawn)")->capture_default_str();
  cmd->add_option("--bar", o->bars, "an extra bar X,Y in m (repeatable; a run log names its own bars)");
  cmd->add_option("--title", o->title, "title (default: the log's file name)");
  cmd->add_option("--width", o->width, "pixels (default 720 for a GIF, 900 for a picture)");
  cmd->add_option("--height", o->height, "pixels (default 400 for a GIF, 420 for a picture)");
  return [o] { return Animate(*o); };
}

}  // namespace brachio::cli
