#include "brachio/world/ladder.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "brachio/common/error.h"
#include "brachio/common/quantity.h"

namespace brachio::world {

double Distance(const Point& a, const Point& b) noexcept { return std::hypot(a.x - b.x, a.y - b.y); }

Ladder Ladder::Regular(double spacing) {
  Ladder l;
  l.spacing_ = spacing;
  return l;
}

Ladder Ladder::FromSpacings(const std::vector<double>& spacings) {
  if (spacings.size() == 1) return Regular(spacings.front());
  std::vector<Point> bars;
  if (spacings.empty()) return FromBars(bars);
  bars.push_back({0.0, 0.0});
  bars.push_back({spacings.front(), 0.0});
  for (const double d : spacings) bars.push_back({bars.back().x + d, 0.0});
  Ladder l = FromBars(std::move(bars));
  l.spacings_ = spacings;
  return l;
}

double Ladder::Gap(std::size_t i) const noexcept {
  if (regular()) return spacing_;
  if (!spacings_.empty()) return spacings_[std::min(i == 0 ? 0 : i - 1, spacings_.size() - 1)];
  return Distance(Bar(i + 1), Bar(i));
}

Ladder Ladder::FromBars(std::vector<Point> bars) {
  Ladder l;
  l.spacing_ = 0.0;
  l.bars_ = std::move(bars);
  return l;
}

Point Ladder::Bar(std::size_t i) const noexcept {
  if (regular()) return {static_cast<double>(i) * spacing_, 0.0};
  return bars_[std::min(i, bars_.size() - 1)];
}

bool Ladder::level() const noexcept {
  return std::all_of(bars_.begin(), bars_.end(), [](const Point& p) { return p.y == 0.0; });
}

std::vector<Point> Ladder::TaskBars(std::size_t rungs) const {
  const std::size_t count = regular() ? rungs + 2 : std::min(rungs + 2, bars_.size());
  std::vector<Point> out;
  out.reserve(count);
  for (std::size_t i = 0; i < count; ++i) out.push_back(Bar(i));
  return out;
}

Swing RungSwing(const Ladder& ladder, std::size_t rung) noexcept {
  const Point pivot = ladder.Bar(rung + 1);
  if (ladder.regular() || !ladder.spacings().empty()) {
    return Swing::FromOffsets(pivot, {-ladder.Gap(rung), 0.0}, {ladder.Gap(rung + 1), 0.0});
  }
  return Swing::FromOffsets(pivot, ladder.Bar(rung) - pivot, ladder.Bar(rung + 2) - pivot);
}

Swing SwingUpSwing(const Ladder& ladder) noexcept {
  const Point pivot = ladder.Bar(0);
  const Point target = ladder.regular() || !ladder.spacings().empty() ? Point{ladder.Gap(0), 0.0} : ladder.Bar(1) - pivot;
  return Swing::FromOffsets(pivot, {0.0, 0.0}, target);
}

double PolarAngleOf(const Point& offset) noexcept { return std::atan2(offset.x, -offset.y); }

double SwingCenter(const Swing& swing) noexcept {
  if (swing.rear_offset == Point{}) return 0.0;
  return 0.5 * (PolarAngleOf(swing.RearOffset()) + PolarAngleOf(swing.TargetOffset()));
}

void Validate(const Ladder& ladder, double reach, const std::string& source, const std::string& where) {
  if (ladder.regular()) {
    const double d = ladder.spacing();
    if (!std::isfinite(d) || !(d >= kMinBarSeparation)) {
      throw InputError(source, where + "spacing",
                       fmt::format("{} is out of range (expected a spacing of at least {} m)", FormatNumber(d),
                                   FormatNumber(kMinBarSeparation)));
    }
    if (reach > 0.0 && !(d < reach)) {
      throw InputError(source, where + "spacing",
                       fmt::format("{} m is out of reach (expected less than l1 + l2 = {} m)", FormatNumber(d),
                                   FormatNumber(reach)));
    }
    return;
  }
  const auto& bars = ladder.bars();
  if (bars.size() < 2 || bars.size() > kMaxBars) {
    throw InputError(source, where + "bars", fmt::format("{} bars: expected 2 to {}", bars.size(), kMaxBars));
  }
  for (std::size_t i = 0; i < bars.size(); ++i) {
    const std::string at = fmt::format("{}bars[{}]", where, i);
    if (!std::isfinite(bars[i].x)) throw InputError(source, at + ".x", fmt::format("{} is not a finite number (m)", FormatNumber(bars[i].x)));
    if (!std::isfinite(bars[i].y)) throw InputError(source, at + ".y", fmt::format("{} is not a finite number (m)", FormatNumber(bars[i].y)));
    if (i == 0) {
      if (bars[0] != Point{}) {
        throw InputError(source, at,
                         fmt::format("({}, {}) m: expected bar 0 at the origin (0 m, 0 m), the frame's origin; give the "
                                     "others relative to it",
                                     FormatNumber(bars[0].x), FormatNumber(bars[0].y)));
      }
      continue;
    }
    const double gap = Distance(bars[i], bars[i - 1]);
    if (gap < kMinBarSeparation) {
      throw InputError(source, at, fmt::format("at the same point as bar {} (expected bars at least {} m apart)", i - 1,
                                               FormatNumber(kMinBarSeparation)));
    }
    if (!(bars[i].x > bars[i - 1].x)) {
      throw InputError(source, at + ".x",
                       fmt::format("{} m is not ahead of bar {} at x = {} m (expected the bars in the order of travel, "
                                   "x increasing)",
                                   FormatNumber(bars[i].x), i - 1, FormatNumber(bars[i - 1].x)));
    }
    if (reach > 0.0 && !(gap < reach)) {
      throw InputError(source, at,
                       fmt::format("{:.4g} m from bar {}: out of reach (expected less than l1 + l2 = {} m)", gap, i - 1,
                                   FormatNumber(reach)));
    }
  }
}

std::string Describe(const Ladder& ladder) {
  if (ladder.regular()) return fmt::format("regular, bars {} m apart at one height", FormatNumber(ladder.spacing()));
  const auto& bars = ladder.bars();
  std::string gaps;
  double low = bars.front().y, high = bars.front().y;
  for (std::size_t i = 0; i + 1 < bars.size(); ++i) {
    gaps += fmt::format("{}{:.4g}", gaps.empty() ? "" : ", ", ladder.Gap(i));
    low = std::min(low, bars[i + 1].y);
    high = std::max(high, bars[i + 1].y);
  }
  std::string out = fmt::format("{} bars, {} m apart", bars.size(), gaps);
  if (low != high) out += fmt::format(", heights {:.4g} to {:.4g} m", low, high);
  return out;
}

}  // namespace brachio::world
