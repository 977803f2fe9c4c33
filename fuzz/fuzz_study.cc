// Fuzz target: the study file (study::ParseStudy, studies/*.yaml; LoadStudy reads the file and
// calls it). Accepted studies name plain output files, describe finite, non-empty grids, and
// can be recorded in the manifest RunStudy writes (JSON: its name, description and text).

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "brachio/study/study.h"
#include "fuzz_util.h"

namespace {

using namespace brachio;

bool PlainName(const std::string& name) {
  return !name.empty() && name.find('/') == std::string::npos && name != "." && name != "..";
}

void RequireGrid(double from, double to, int count, const char* what) {
  fuzz::RequireFinite(from, what);
  fuzz::RequireFinite(to, what);
  fuzz::Require(from > 0.0 && to > from, "an accepted grid has 0 < from < to", what);
  fuzz::Require(count >= 2 && count <= 10000, "an accepted grid has 2 to 10000 points", what);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  std::optional<study::Study> parsed;
  if (!fuzz::ParsesOrRefuses([&] { parsed = study::ParseStudy(text, "fuzz-study.yaml"); }, "ParseStudy")) return 0;
  const study::Study& s = *parsed;

  fuzz::Require(PlainName(s.name), "an accepted study's name is a plain name", s.name);
  fuzz::Require(PlainName(s.table), "an accepted study's table is a plain file name", s.table);
  fuzz::Require(s.plot.empty() || PlainName(s.plot), "an accepted study's plot is a plain file name", s.plot);
  fuzz::Require(s.text == text, "the study keeps its text");
  fuzz::MustNotThrow(
      [&] {
        (void)nlohmann::json({{"study", s.name}, {"description", s.description}, {"study_text", s.text},
                              {"models", s.sweep.models}, {"model", s.map.model}, {"outputs", {s.table, s.plot}}})
            .dump(2);
      },
      "the manifest of an accepted study");
  if (s.command == study::StudyKind::kDesignLadder) {
    RequireGrid(s.sweep.spacing_from, s.sweep.spacing_to, s.sweep.count, "parameters.spacing");
    fuzz::Require(!s.sweep.models.empty(), "an accepted ladder study has a model");
  } else if (s.command == study::StudyKind::kVerify) {
    const study::VerifySweep& v = s.verify;
    fuzz::Require(!v.configs.empty() && !v.c2_errors.empty() && !v.mass_errors.empty(),
                  "an accepted verify study has a config and error sizes");
    for (const double e : v.c2_errors) fuzz::Require(e >= 0.0 && e <= 0.9, "an accepted c2 error is 0 to 90 %");
    for (const double e : v.mass_errors) fuzz::Require(e >= 0.0 && e <= 0.9, "an accepted mass error is 0 to 90 %");
    fuzz::Require(v.samples >= 1 && v.threads >= 1 && v.threads <= 256, "an accepted verify study has samples and threads");
  } else {
    const study::MapSweep& m = s.map;
    fuzz::RequireFinite(m.spacing, "parameters.spacing");
    fuzz::Require(m.spacing > 0.0, "an accepted map study's spacing is > 0");
    RequireGrid(m.ke_from, m.ke_to, m.ke_count, "parameters.ke");
    RequireGrid(m.ratio_from, m.ratio_to, m.ratio_count, "parameters.energy_ratio");
    fuzz::RequireFinite(m.kick_speed, "parameters.kick_speed");
    fuzz::Require(m.kick_speed != 0.0, "an accepted map study kicks");
    fuzz::RequireFinite(m.tolerance, "parameters.tolerance");
    fuzz::Require(m.threads >= 1 && m.threads <= 256, "an accepted map study has 1 to 256 threads");
  }
  return 0;
}
