// Fuzz target: the uncertainty file (study::ParseUncertainty; LoadUncertainty reads the file and
// calls it). Accepted files name at least one quantity with finite, non-negative spreads and
// ranges, and every sample drawn from them is finite: the plant's positive quantities positive,
// its friction non-negative, lc within l. A distribution too wide to draw from is an
// InputError, never a hang.

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>

#include "brachio/model/model_io.h"
#include "brachio/study/uncertainty.h"
#include "fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace brachio;
  const std::string text(reinterpret_cast<const char*>(data), size);
  std::optional<study::Uncertainty> parsed;
  if (!fuzz::ParsesOrRefuses([&] { parsed = study::ParseUncertainty(text, "fuzz-uncertainty.yaml"); }, "ParseUncertainty")) {
    return 0;
  }
  const study::Uncertainty& u = *parsed;
  fuzz::Require(!u.quantities.empty(), "an accepted uncertainty names a quantity");
  for (const study::UncertainQuantity& q : u.quantities) {
    fuzz::RequireFinite(q.spread, "a spread");
    fuzz::Require(q.spread >= 0.0, "an accepted spread is >= 0", q.name);
    fuzz::RequireFinite(q.from, "a range's start");
    fuzz::RequireFinite(q.to, "a range's end");
    fuzz::RequireFinite(q.value, "a fixed value");
  }
  static const model::Parameters plant = model::LoadModel("table1").parameters;
  static const config::Kick kick;
  for (std::uint64_t i = 0; i < 4; ++i) {
    std::optional<study::Sample> s;
    if (!fuzz::ParsesOrRefuses([&] { s = study::DrawSample(u, i, plant, {}, &kick); }, "DrawSample")) return 0;
    for (double v : s->values) fuzz::RequireFinite(v, "a drawn value");
    const model::Parameters& p = s->plant;
    fuzz::Require(p.m1 > 0 && p.m2 > 0 && p.I1 > 0 && p.I2 > 0 && p.l1 > 0 && p.l2 > 0 && p.K > 0,
                  "a drawn plant's masses, inertias, lengths and K are positive");
    fuzz::Require(p.c1 >= 0 && p.c2 >= 0 && p.d1 >= 0 && p.d2 >= 0, "a drawn plant's friction is non-negative");
    fuzz::Require(p.lc1 <= p.l1 && p.lc2 <= p.l2, "a drawn plant's centres of mass lie on its links");
    fuzz::Require(s->packet_loss >= 0.0 && s->packet_loss <= 1.0, "a drawn loss is a probability");
  }
  return 0;
}
