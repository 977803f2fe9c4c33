#pragma once
/// @file Uncertainty as data: distributions over the plant's parameters and the simulated
/// robot's sensor, gripper, disturbance and link models, read from a YAML file, and the seeded
/// sample for index i (the same whatever the number of workers).
///
///     uncertainty: paper
///     description: "..."
///     seed: 1
///     plant:                                   # any model parameter: m1 m2 I1 I2 l1 l2 lc1 lc2 d1 d2 c1 c2 K
///       m1: {distribution: uniform, relative: 5 %}
///       c2: {distribution: uniform, relative: 30 %}
///     robot:                                   # the simulated robot's models
///       gyro_bias: {distribution: normal, absolute: 0.002 rad/s}
///       release_delay: {distribution: uniform, from: 0.08 s, to: 0.12 s}
///       cable_drag: {fixed: 0.2 N*m*s/rad}
///       packet_loss: {distribution: uniform, from: 0, to: 0.02}
///
/// An entry is one of
///   {distribution: uniform, relative: X %}   nominal × (1 + U(−X, X))
///   {distribution: normal, relative: X %}    nominal × (1 + N(0, X))
///   {distribution: lognormal, relative: X %} nominal × exp(N(0, X))
///   {distribution: uniform|normal, absolute: Q}  nominal + U(−Q, Q) or + N(0, Q), in the
///                                            parameter's unit
///   {distribution: uniform, from: A, to: B}  U(A, B)
///   {fixed: Q}                               Q
/// The controller keeps its nominal model: only the plant and the robot's models are sampled.
/// A quantity that must be positive (masses, lengths, inertias, K) is redrawn when a draw is
/// not (up to 1000 times, then the file is refused as too wide); one that must be non-negative
/// (friction, noise, drag, delays, loss) is clamped at zero; a draw that leaves lc above l is
/// redrawn likewise.
///
/// Robot entries: gyro_bias, gyro_noise, gyro_drift (rad/s; the drift's is per √s),
/// release_delay (s: the delay from the open command to the release; its nominal is the
/// middle of the robot's 0.08–0.1 s and a draw is a fixed delay), close_time (s), cable_drag
/// (N*m*s/rad), packet_loss (the probability that a reading is lost), kick_voltage (V) and
/// kick_duration (s) (a swing-up config's kick).
///
/// Quantities are independent unless the optional `groups` correlates some of them:
///
///     groups:
///       - name: masses
///         members: [m1, m2]                    # quantities of this file, by name
///         correlation: 0.8                     # one ρ for every pair, or the matrix:
///                                              # [[1, 0.8], [0.8, 1]] (members' order)
///
/// A group is a Gaussian copula: its members' standard normals are drawn together as L·ξ (ξ
/// independent, L the Cholesky factor of the correlation matrix) and each is mapped through its
/// member's marginal: a normal's z directly, a lognormal's z in log space, a uniform's (relative,
/// absolute or from/to) through Φ (u = 2Φ(z) − 1 on [−1, 1]). The marginals are unchanged; ρ is
/// the Pearson correlation of normal members (of the logs of lognormal ones), while two uniform
/// members correlate at (6/π)·asin(ρ/2) (0.786 for ρ = 0.8; their rank correlation likewise).
/// A member is in at most one group, a group has two or more members and none is fixed;
/// correlations lie in (−1, 1) and the matrix must be positive definite (ρ > −1/(n−1) for one ρ
/// over n members). The groups' normals come from a stream of their own, seeded by (seed, i),
/// and every quantity still takes its draws from the sample's stream as without groups, so the
/// ungrouped quantities draw the same values with or without the groups. A member's redraw (a
/// draw outside its bounds, above) is independent of the other members.
///
/// The bars may be displaced from where the config says they are (the optional `ladder`): the
/// simulated robot of a sample swings for the displaced bars while its controller keeps the
/// config's, as a real ladder is not where its drawing says.
///
///     ladder:
///       each:                                  # every bar independently
///         x: {distribution: normal, absolute: 5 mm}
///         y: {distribution: uniform, from: -1 cm, to: 1 cm}
///       whole:                                 # one draw per sample, shared by every bar
///         y: {distribution: normal, absolute: 1 cm}
///       bars:                                  # a named bar, on top of each and whole
///         3: {x: {fixed: 2 cm}}
///
/// Each entry is a displacement in m of the bar's x (along the ladder) or y (up), in the form of
/// the entries above with a nominal of 0: {distribution: uniform|normal, absolute: Q} (U(−Q, Q),
/// N(0, Q)), {distribution: uniform, from: A, to: B} (A and B may be negative) or {fixed: Q};
/// a displacement has no nominal to be relative to, so relative and lognormal are refused.
/// The frame is the robot's: the bars it is placed on do not move (bars 0 and 1 from the
/// ceiling, bar 0 hanging, where bar 1 is the swing-up's target and moves), and the others move
/// relative to them. `whole` is the ladder ahead of the start mounted off by one offset: every
/// moving bar shifted by the same draw (its x: the first gap ahead of the start longer or
/// shorter and the rest unchanged; its y: the ladder ahead higher or lower). `each` draws every
/// moving bar apart (uneven gaps and heights). A bar named under `bars` that the task does not
/// reach, or that does not move, is left alone. The draws are seeded by (seed, i) and the bar's
/// index alone: bar j of sample i is displaced the same whatever the task's length and the
/// other entries. A sample whose displaced bars are not in the order of travel, are closer than
/// 1 mm or farther apart than the sampled robot's reach (l1 + l2) fails without being run,
/// with that reason.

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "brachio/common/enum_names.h"
#include "brachio/config/controller_config.h"
#include "brachio/model/parameters.h"
#include "brachio/runtime/simulated_robot.h"
#include "brachio/runtime/start_pose.h"
#include "brachio/world/ladder.h"

namespace brachio::study {

enum class Distribution { kUniform, kNormal, kLogNormal, kRange, kFixed };
inline constexpr ChoiceName<Distribution> kDistributionNames[] = {{"uniform", Distribution::kUniform},
                                                                  {"normal", Distribution::kNormal},
                                                                  {"lognormal", Distribution::kLogNormal},
                                                                  {"uniform range", Distribution::kRange},
                                                                  {"fixed", Distribution::kFixed}};
constexpr NameList<Distribution> Names(Distribution) noexcept { return kDistributionNames; }
inline const char* DistributionName(Distribution d) noexcept { return NameOf(d); }

struct UncertainQuantity {
  std::string group;  ///< "plant" or "robot"
  std::string name;   ///< the parameter ("c2", "gyro_bias", ...)
  Distribution distribution = Distribution::kUniform;
  bool relative = true;  ///< a spread relative to the nominal value (a fraction), else absolute
  double spread = 0.0;   ///< half-width (uniform), standard deviation (normal), σ of ln (lognormal)
  double from = 0.0, to = 0.0;  ///< kRange
  double value = 0.0;           ///< kFixed
};

/// Quantities drawn together through a Gaussian copula (see the file's `groups`).
struct CorrelatedGroup {
  std::string name;
  std::vector<std::size_t> members;              ///< indices into Uncertainty::quantities, in the file's order
  std::vector<std::vector<double>> correlation;  ///< members × members, unit diagonal
  std::vector<std::vector<double>> cholesky;     ///< lower-triangular L with L Lᵀ = correlation
};

/// A bar's displacement (the file's ladder entries): an entry per coordinate, absent for none.
/// Each is an UncertainQuantity of group "ladder.each", "ladder.whole" or "ladder.bars.J" and
/// name "x" or "y", absolute (a nominal of 0), in m.
struct BarDisplacement {
  std::optional<UncertainQuantity> x, y;
  bool empty() const noexcept { return !x && !y; }
};

/// The file's `ladder`: how the bars' positions are drawn.
struct LadderUncertainty {
  BarDisplacement each;                          ///< every moving bar independently
  BarDisplacement whole;                         ///< one draw shared by every moving bar
  std::map<std::size_t, BarDisplacement> bars;   ///< by bar index, on top of each and whole
  bool empty() const noexcept { return each.empty() && whole.empty() && bars.empty(); }
};

struct Uncertainty {
  std::string name;
  std::string description;
  std::uint64_t seed = 1;
  std::vector<UncertainQuantity> quantities;  ///< in file order (the sampling order)
  std::vector<CorrelatedGroup> groups;        ///< empty: every quantity independent
  LadderUncertainty ladder;                   ///< empty: the bars are where the config says
  std::string source;  ///< the file it was read from ("" when built in code)
  std::string sha256;  ///< of the file's bytes
};

/// The uncertainty file format as a Markdown table, from its descriptions (docs/formats.md).
std::string UncertaintyFormatReference();

/// Reads and checks an uncertainty file. Throws InputError(path, field) on anything wrong.
Uncertainty LoadUncertainty(const std::string& path);
/// Parses uncertainty text; errors name `source`.
Uncertainty ParseUncertainty(const std::string& text, const std::string& source);

/// What one sample runs against.
struct Sample {
  std::uint64_t index = 0;
  std::uint64_t seed = 0;                  ///< the sample's own seed (its robot's noise too)
  model::Parameters plant;
  /// The drawn robot with arm B on the pivot: the same parameters for a nominal robot without a
  /// pivot_b; else model::Flipped of the drawn `plant` (one body: a drawn mass of arm B is link 2
  /// of one pivot and link 1 of the other), plus whatever the nominal pivot_b differs from
  /// Flipped of the nominal parameters.
  model::Parameters plant_b;
  runtime::SimulatedRobotOptions robot;
  double packet_loss = 0.0;
  bool has_kick = false;
  config::Kick kick;
  /// Each quantity's drawn value, in file order (SI), then the whole ladder's x and y shifts (m)
  /// those the file draws (DrawnNames).
  std::vector<double> values;
  LadderUncertainty ladder;                ///< the file's bar displacements (PerturbBars draws each bar's)
  world::Point ladder_shift;               ///< the whole ladder's draw, m (0 without one)
};

/// The sample for index i: plant and robot drawn from `u` around the nominal ones, seeded by
/// (u.seed, i) alone. `kick` is the nominal kick (a swing-up config's), or null. Throws
/// InputError(u.source, field) if a quantity cannot be drawn within its bounds.
/// `plant_b` is the nominal robot's pivot_b (null: none, the same parameters for both pivots).
Sample DrawSample(const Uncertainty& u, std::uint64_t index, const model::Parameters& plant,
                  const runtime::SimulatedRobotOptions& robot, const config::Kick* kick,
                  const model::Parameters* plant_b = nullptr);

/// What Sample::values holds, in its order: "group.name" of each quantity, then
/// "ladder.whole.x" and "ladder.whole.y" when the file gives them.
std::vector<std::string> DrawnNames(const Uncertainty& u);

/// The bars where sample `s` puts them: `bars` (the task's, in the world frame, bar 0 first)
/// with every bar the robot is not placed on at `start` displaced by the sample's ladder draws
/// (its whole-ladder shift, then its own draw and its named entry, seeded by (s.seed, bar)).
/// Without a ladder section, `bars` unchanged.
std::vector<world::Point> PerturbBars(const Sample& s, std::vector<world::Point> bars, runtime::TaskStart start);

/// Why a sample's drawn bars cannot be flown ("" when they can): bars not in the order of travel
/// (x increasing), two bars closer than world::kMinBarSeparation, or a bar farther from the one
/// before than `reach` (m, the sampled robot's l1 + l2). Bars at non-finite coordinates count
/// as out of order.
std::string DrawnLadderProblem(const std::vector<world::Point>& bars, double reach);

/// The 95 % Wilson score interval of k successes in n trials.
struct Interval {
  double low = 0.0, high = 1.0;
};
Interval WilsonInterval(long successes, long trials) noexcept;

}  // namespace brachio::study
