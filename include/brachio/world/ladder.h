#pragma once
/// @file Where the handholds are: the one description that problem files, controller configs,
/// the runtime, the simulated robot, the emulator, run logs, figures and the MJCF export share
/// (docs/conventions.md, "The world").
///
/// Frame: x along the direction of travel, y up, metres, the origin at bar 0. Bars are listed in
/// the order the robot takes them, each ahead of the one before (larger x).
///  - From the ceiling the robot starts with both hands on bars 0 and 1: the rear gripper on
///    bar 0, the pivot on bar 1.
///  - Hanging, it hangs from bar 0 and its swing-up takes bar 1.
/// Either way rung k (the k-th ladder swing, k = 0, 1, ...) starts with its hands on bars k and
/// k + 1, pivots on bar k + 1 and takes bar k + 2.
///
/// Two forms. A regular ladder is one spacing d with every bar at y = 0, bar i at (i d, 0), as
/// long as the task needs (unbounded). Otherwise the bars are listed one by one; a spacing list
/// [d0, d1, ...] is the shorthand for bars at one height where rung k takes a bar d_k ahead and the
/// start bars are d0 apart: (0, 0), (d0, 0), (2 d0, 0), (2 d0 + d1, 0), ...
/// A handhold along a line (a rope) is a later kind; files reserve the key `lines` for it.

#include <cstddef>
#include <limits>
#include <string>
#include <vector>

namespace brachio::world {

/// A point in the world frame, m.
struct Point {
  double x = 0.0;
  double y = 0.0;
  bool operator==(const Point& o) const noexcept { return x == o.x && y == o.y; }
  bool operator!=(const Point& o) const noexcept { return !(*this == o); }
};
inline Point operator-(const Point& a, const Point& b) noexcept { return {a.x - b.x, a.y - b.y}; }
inline Point operator+(const Point& a, const Point& b) noexcept { return {a.x + b.x, a.y + b.y}; }
double Distance(const Point& a, const Point& b) noexcept;

/// What errors about a ladder name as their source when it has no file.
inline constexpr const char* kLadderSource = "ladder";

/// Bars no closer than this count as distinct, m.
inline constexpr double kMinBarSeparation = 1e-3;
/// Most bars a listed ladder may have.
inline constexpr std::size_t kMaxBars = 10002;

class Ladder {
 public:
  /// Rungs of an unbounded (regular) ladder.
  static constexpr std::size_t kUnbounded = std::numeric_limits<std::size_t>::max();

  /// The paper's ladder: 0.6 m, regular.
  Ladder() = default;
  /// Every bar `spacing` ahead of the last, all at y = 0, unbounded.
  static Ladder Regular(double spacing);
  /// Bars at one height: rung k takes a bar spacings[k] ahead; the start bars are spacings[0]
  /// apart. One spacing gives the regular ladder.
  static Ladder FromSpacings(const std::vector<double>& spacings);
  /// Bars listed as points, in the order of travel.
  static Ladder FromBars(std::vector<Point> bars);

  bool regular() const noexcept { return bars_.empty(); }
  /// The regular ladder's spacing, m (0 for a listed ladder).
  double spacing() const noexcept { return regular() ? spacing_ : 0.0; }
  /// The listed bars (empty for a regular ladder).
  const std::vector<Point>& bars() const noexcept { return bars_; }
  /// Bar i (regular: (i d, 0); listed: the i-th, i < bars().size()).
  Point Bar(std::size_t i) const noexcept;
  /// Ladder swings from the two-bar start: bars − 2, or kUnbounded.
  std::size_t rungs() const noexcept { return regular() ? kUnbounded : (bars_.size() >= 2 ? bars_.size() - 2 : 0); }
  /// All bars at y = 0.
  bool level() const noexcept;
  /// The distance from bar i to bar i + 1, m (a spacing list's own value, exactly).
  double Gap(std::size_t i) const noexcept;
  /// The bars a task of `rungs` ladder swings touches (bars 0 to rungs + 1), listed.
  std::vector<Point> TaskBars(std::size_t rungs) const;

  /// The spacing list a ladder was made from (FromSpacings; one spacing for a regular ladder),
  /// kept exactly for writing the shorthand back and for the swings' offsets; empty otherwise.
  const std::vector<double>& spacings() const noexcept { return spacings_; }
  std::vector<double> AsSpacings() const { return regular() ? std::vector<double>{spacing_} : spacings_; }

  bool operator==(const Ladder& o) const noexcept {
    return spacing_ == o.spacing_ && bars_ == o.bars_ && spacings_ == o.spacings_;
  }
  bool operator!=(const Ladder& o) const noexcept { return !(*this == o); }

 private:
  double spacing_ = 0.6;
  std::vector<Point> bars_;
  std::vector<double> spacings_;  // FromSpacings' list (rung k takes a bar spacings_[k] ahead)
};

/// One ladder swing's bars, in the world frame: the robot hangs from `pivot`, its free gripper
/// starts on `rear` (or hangs, for a swing-up: rear == pivot) and takes `target`. The offsets
/// from the pivot are kept as the ladder gives them (a spacing list's spacings exactly, not the
/// difference of two sums).
struct Swing {
  Point rear;
  Point pivot;
  Point target;
  Point rear_offset;
  Point target_offset;
  /// The offsets from the pivot, m.
  Point RearOffset() const noexcept { return rear_offset; }
  Point TargetOffset() const noexcept { return target_offset; }
  /// A swing from offsets relative to a pivot at `pivot`.
  static Swing FromOffsets(Point pivot, Point rear_offset, Point target_offset) noexcept {
    return {pivot + rear_offset, pivot, pivot + target_offset, rear_offset, target_offset};
  }
};
/// Rung k: bars k, k + 1, k + 2.
Swing RungSwing(const Ladder& ladder, std::size_t rung) noexcept;
/// The swing-up: hanging from bar 0, taking bar 1.
Swing SwingUpSwing(const Ladder& ladder) noexcept;
/// The swing of a robot hanging from bar `pivot`: the swing-up from bar 0, rung pivot − 1 from
/// any other.
inline Swing SwingFrom(const Ladder& ladder, std::size_t pivot) noexcept {
  return pivot == 0 ? SwingUpSwing(ladder) : RungSwing(ladder, pivot - 1);
}

/// The polar angle of an offset from the pivot as the output θ = θ1 + θ2/2 measures it: from the
/// downward vertical, counter-clockwise positive (docs/conventions.md): atan2(x, −y). A bar at the
/// pivot's height ahead is at π/2, behind at −π/2. rad.
double PolarAngleOf(const Point& offset) noexcept;

/// The centre θc = (θs + θt)/2 of the ladder law's swing from the rear bar's polar angle θs to the
/// target's θt (0 for bars at one height), rad. A swing-up (rear == pivot) has θc = 0.
double SwingCenter(const Swing& swing) noexcept;

/// Checks the bars: finite coordinates, each ahead of the one before (x increasing), no two at
/// one point (kMinBarSeparation), each within `reach` (l1 + l2, m; 0: not checked) of the one
/// before. Throws InputError(source, where + "bars[i]..." or where + "spacing").
void Validate(const Ladder& ladder, double reach, const std::string& source, const std::string& where);

/// One line: "regular, 0.6 m" or "5 bars: 0.55, 0.7 m apart, heights 0 to 0.08 m".
std::string Describe(const Ladder& ladder);

}  // namespace brachio::world
