// Fuzz target: the design problem (design::ParseProblem, problems/*.yaml). Accepted problems
// validate, every number in them is finite, and the text ProblemToYaml writes parses back to
// the same problem and is a fixed point.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>

#include "brachio/design/problem.h"
#include "fuzz_util.h"

namespace {

using namespace brachio;
using design::DesignProblem;

bool Same(const DesignProblem& a, const DesignProblem& b) {
  return a.kind == b.kind && a.name == b.name && a.description == b.description && a.plant == b.plant &&
         a.controller == b.controller && a.spacings.form == b.spacings.form && a.spacings.values == b.spacings.values &&
         a.spacings.bars == b.spacings.bars && a.capture_max_speed == b.capture_max_speed && a.condition == b.condition && a.omega == b.omega && a.kick.speed == b.kick.speed &&
         a.kick.voltage == b.kick.voltage && a.kick.duration == b.kick.duration && a.search == b.search &&
         a.ke == b.ke && a.energy_ratio == b.energy_ratio && a.box.ke_min == b.box.ke_min &&
         a.box.ke_max == b.box.ke_max && a.box.ratio_min == b.box.ratio_min && a.box.ratio_max == b.box.ratio_max &&
         a.box.objective == b.box.objective && a.box.seed == b.box.seed && a.horizon == b.horizon &&
         a.side == b.side && a.limit_margin == b.limit_margin && a.capture_tolerance == b.capture_tolerance &&
         a.rtol == b.rtol;
}

void RequireFiniteProblem(const DesignProblem& p) {
  for (const double d : p.spacings.values) fuzz::RequireFinite(d, "spacing");
  for (const auto& b : p.spacings.bars) {
    fuzz::RequireFinite(b.x, "ladder.bars[].x");
    fuzz::RequireFinite(b.y, "ladder.bars[].y");
  }
  fuzz::RequireFinite(p.capture_max_speed, "capture.max_speed");
  if (p.omega) fuzz::RequireFinite(*p.omega, "swingup.omega");
  fuzz::RequireFinite(p.kick.speed, "kick.speed");
  fuzz::RequireFinite(p.kick.voltage, "kick.voltage");
  fuzz::RequireFinite(p.kick.duration, "kick.duration");
  fuzz::RequireFinite(p.ke, "gains.ke");
  fuzz::RequireFinite(p.energy_ratio, "gains.energy_ratio");
  fuzz::RequireFinite(p.box.ke_min, "search.ke.from");
  fuzz::RequireFinite(p.box.ke_max, "search.ke.to");
  fuzz::RequireFinite(p.box.ratio_min, "search.energy_ratio.from");
  fuzz::RequireFinite(p.box.ratio_max, "search.energy_ratio.to");
  fuzz::RequireFinite(p.box.seed, "search.seed");
  fuzz::RequireFinite(p.horizon, "horizon");
  fuzz::RequireFinite(p.limit_margin, "limit_margin");
  fuzz::RequireFinite(p.capture_tolerance, "capture.tolerance");
  fuzz::RequireFinite(p.rtol, "integrator.rtol");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  const std::string source = "fuzz/problem.yaml";
  std::optional<DesignProblem> parsed;
  if (!fuzz::ParsesOrRefuses([&] { parsed = design::ParseProblem(text, source); }, "ParseProblem")) return 0;
  const DesignProblem& p = *parsed;

  fuzz::Require(!p.spacings.values.empty() || p.spacings.bars.size() >= 2, "an accepted problem has a spacing or bars");
  RequireFiniteProblem(p);
  fuzz::MustNotThrow([&] { design::Validate(p); }, "Validate of an accepted problem");
  fuzz::MustNotThrow([&] { (void)design::ForConfig(p); }, "ForConfig of an accepted problem");

  std::string yaml;
  fuzz::MustNotThrow([&] { yaml = design::ProblemToYaml(p); }, "ProblemToYaml of an accepted problem");
  std::optional<DesignProblem> again;
  fuzz::MustNotThrow([&] { again = design::ParseProblem(yaml, source); }, "ParseProblem(ProblemToYaml(problem))");
  fuzz::Require(Same(*again, p), "problem round trip: ParseProblem(ProblemToYaml(p)) == p", yaml);
  fuzz::Require(design::ProblemToYaml(*again) == yaml, "ProblemToYaml is a fixed point", yaml);
  return 0;
}
