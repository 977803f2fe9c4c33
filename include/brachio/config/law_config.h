#pragma once
/// @file The control laws a controller config can name, each described once.
///
/// A law config is a value type with its kind (the name files use), its role in a task and its
/// fields, described once by VisitFields (common/fields.h): the same description parses the
/// config's `law.<kind>` section, writes it, checks its bounds and builds the control law
/// (MakeLaw). The ladder law drives every rung, with the ω each rung records; a swing-up law
/// swings the robot up from hanging at rest, after a kick, before the first rung.
///
/// Adding a law: its class in control/ (derived from control::Law), its config struct here
/// (kind, role, VisitFields, Make, Check) and an entry in LawConfig. Nothing else lists laws:
/// the config parser and writer, the runtime and `brachio simulate --config` work through
/// LawConfig.

#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include "brachio/common/fields.h"
#include "brachio/control/law.h"
#include "brachio/control/target_dynamics.h"
#include "brachio/model/parameters.h"

namespace brachio::config {

/// What a law is for in a task.
enum class LawRole {
  kRung,     ///< swings from the two-bar pose to the bar ahead (the ladder rungs)
  kSwingUp,  ///< swings up from hanging at rest, after a kick, to the bar ahead
};

/// The impulse-like voltage pulse before a swing-up law starts (hanging at rest is an
/// equilibrium, sec. 4.2.2): V volts for T seconds; its sign picks the swing's direction.
struct Kick {
  double voltage = 3.0;   ///< V
  double duration = 0.1;  ///< s
  bool operator==(const Kick& o) const noexcept { return voltage == o.voltage && duration == o.duration; }
};

/// The plausible ranges of the laws' gains (larger is a typo or a wrong unit): ω ≤ 1000 rad/s,
/// K_e ≤ 1000 s/rad², R ≤ 100.
inline constexpr double kMaxOmega = 1000.0;
inline constexpr double kMaxKe = 1000.0;
inline constexpr double kMaxEnergyRatio = 100.0;

/// The ladder law (eq. 8 with the target θ̈ = −ω²(θ − θc) of eq. 2).
struct LadderLawConfig {
  static constexpr const char* kKind = "ladder";
  static constexpr LawRole kRole = LawRole::kRung;
  static constexpr const char* kTitle = "ladder law";
  static constexpr const char* kSummary = "eq. (8): theta'' = -omega^2 (theta - theta_c)";

  double omega = 0.0;   ///< rad/s
  /// θc, rad: 0 between bars at one height; a config's rung takes it from its bars
  /// (world::SwingCenter), so configs do not record it.
  double center = 0.0;

  template <class Self, class V>
  static void VisitFields(Self& self, V& v) {
    v.Quantity("omega", self.omega, Unit::kRadianPerSecond, Bounds::PositiveUpTo(kMaxOmega), "target frequency of theta");
    v.Quantity("center", self.center, Unit::kRadian, Bounds::Between(-M_PI, M_PI),
               "theta_c, the centre theta swings about (from the bars, for a config's rungs)", /*optional=*/true);
  }
  /// Checks against the controller's model beyond the fields' own bounds (nothing here).
  void Check(const model::RobotModel&, const std::string&, const std::string&) const {}
  std::unique_ptr<control::Law> Make(const model::Parameters& controller) const;
  bool operator==(const LadderLawConfig& o) const noexcept { return omega == o.omega && center == o.center; }
};

/// The swing-up law (eq. 9): θ̈* = −ω²θ − K_e (Ē − R·Ē*_nom) θ̇, after a kick.
struct SwingUpLawConfig {
  static constexpr const char* kKind = "swingup";
  static constexpr LawRole kRole = LawRole::kSwingUp;
  static constexpr const char* kTitle = "swing-up law";
  static constexpr const char* kSummary = "eq. (9): theta'' = -omega^2 theta - K_e (E - R E*_nom) theta'";

  double omega = 0.0;         ///< ω of the swing-up target, rad/s
  double ke = 0.0;            ///< K_e, s/rad²
  double energy_ratio = 1.1;  ///< R, Ē* = R·½ω²(π/2)²
  control::EnergyPumping pumping = control::EnergyPumping::kVelocity;
  Kick kick;                  ///< the pulse the design used

  template <class Self, class V>
  static void VisitFields(Self& self, V& v) {
    v.Quantity("omega", self.omega, Unit::kRadianPerSecond, Bounds::PositiveUpTo(kMaxOmega), "target frequency of theta");
    v.Quantity("ke", self.ke, Unit::kSecondPerRadian2, Bounds::PositiveUpTo(kMaxKe), "energy-pumping gain K_e");
    v.Quantity("energy_ratio", self.energy_ratio, Unit::kDimensionless, Bounds::PositiveUpTo(kMaxEnergyRatio),
               "R: E* = R (1/2) omega^2 (pi/2)^2");
    v.Choice("pumping", self.pumping, control::kEnergyPumpingNames,
             "velocity (eq. 9) or printed-eq10 (comparison only)");
    v.Group("kick", "the pulse before the law starts, as designed", [&] {
      v.Quantity("voltage", self.kick.voltage, Unit::kVolt, Bounds::NonZero(), "its sign picks the direction");
      v.Quantity("duration", self.kick.duration, Unit::kSecond, Bounds::Between(0.0, 2.0, true, false), "");
    });
  }
  /// The kick within the voltage limit.
  void Check(const model::RobotModel& controller, const std::string& source, const std::string& where) const;
  std::unique_ptr<control::Law> Make(const model::Parameters& controller) const;
  bool operator==(const SwingUpLawConfig& o) const noexcept {
    return omega == o.omega && ke == o.ke && energy_ratio == o.energy_ratio && pumping == o.pumping && kick == o.kick;
  }
};

/// Every law a config can name.
using LawConfig = std::variant<LadderLawConfig, SwingUpLawConfig>;

/// The law's kind as files spell it ("ladder", "swingup").
const char* LawKindName(const LawConfig& law) noexcept;
LawRole RoleOf(const LawConfig& law) noexcept;
/// The kick before a swing-up law; nullptr for a rung law.
const Kick* KickOf(const LawConfig& law) noexcept;
Kick* KickOf(LawConfig& law) noexcept;
/// Every kind, for messages ("ladder, swingup").
std::string LawKindNames();
/// True when `kind` names a law.
bool IsLawKind(const std::string& kind);

/// A law of kind `kind` from field assignments, as a file would give them ("ke" = "0.47 s/rad^2",
/// "kick.voltage" = "3 V", a unit on every number), every other field at the law's default. The
/// command line's generic way to name any law's fields. Throws InputError(source, field) for an
/// unknown kind or field, a missing unit or a value out of range.
LawConfig LawFromFields(const std::string& kind, const std::vector<std::pair<std::string, std::string>>& fields,
                        const model::RobotModel& controller, const std::string& source);

/// Every law's fields as Markdown table rows (paths "law.<kind>.<field>"), from their descriptions.
std::string LawsFormatReference();

/// Builds the control law for the controller's model. Allocates (configure time only).
std::unique_ptr<control::Law> MakeLaw(const LawConfig& law, const model::Parameters& controller);

/// Checks the law's fields against their bounds and the controller's model; throws InputError
/// naming `source` and where + the field ("law.swingup.ke").
void Validate(const LawConfig& law, const model::RobotModel& controller, const std::string& source,
              const std::string& where);

/// The law's fields as YAML lines at `indent` (units and meanings included).
std::string LawFieldsYaml(const LawConfig& law, int indent);

/// The law's fields as JSON (SI units, choices by name).
nlohmann::json LawFieldsJson(const LawConfig& law);

/// One line: the law, its equation and its fields ("swing-up law (eq. (9): ...): omega 3.36 rad/s, ...").
std::string DescribeLaw(const LawConfig& law);

}  // namespace brachio::config
