#include "brachio/config/law_config.h"

#include <fmt/format.h>

#include <cmath>
#include <optional>
#include <type_traits>
#include <utility>

#include "brachio/common/error.h"
#include "common/yaml_io.h"
#include "config/law_yaml.h"

namespace brachio::config {

std::unique_ptr<control::Law> LadderLawConfig::Make(const model::Parameters& controller) const {
  return std::make_unique<control::TargetDynamicsLaw>(controller, control::TargetDynamics::Ladder(omega, center));
}

std::unique_ptr<control::Law> SwingUpLawConfig::Make(const model::Parameters& controller) const {
  return std::make_unique<control::TargetDynamicsLaw>(
      controller, control::TargetDynamics::SwingUp(omega, ke, energy_ratio, pumping));
}

void SwingUpLawConfig::Check(const model::RobotModel& controller, const std::string& source,
                             const std::string& where) const {
  if (!(std::abs(kick.voltage) <= controller.limits.voltage)) {
    throw InputError(source, where + "kick.voltage",
                     fmt::format("{} is out of range (expected non-zero, within the voltage limit of {} V)",
                                 FormatNumber(kick.voltage), FormatNumber(controller.limits.voltage)));
  }
}

const char* LawKindName(const LawConfig& law) noexcept {
  return std::visit([](const auto& l) { return std::decay_t<decltype(l)>::kKind; }, law);
}

LawRole RoleOf(const LawConfig& law) noexcept {
  return std::visit([](const auto& l) { return std::decay_t<decltype(l)>::kRole; }, law);
}

namespace {

// A law config with a `kick` member (every swing-up law: hanging at rest is an equilibrium).
template <class T, class = void>
struct HasKick : std::false_type {};
template <class T>
struct HasKick<T, std::void_t<decltype(std::declval<T&>().kick)>> : std::true_type {};

template <class Law>
auto* KickIn(Law& law) noexcept {
  // Kick* or const Kick*, named outside the lambda (Clang 14 crashes on a lambda's return type
  // that names the enclosing function's parameter).
  using KickPointer = decltype(&std::get<SwingUpLawConfig>(law).kick);
  return std::visit(
      [](auto& l) -> KickPointer {
        if constexpr (HasKick<std::decay_t<decltype(l)>>::value) {
          return &l.kick;
        } else {
          return nullptr;
        }
      },
      law);
}

}  // namespace

const Kick* KickOf(const LawConfig& law) noexcept { return KickIn(law); }
Kick* KickOf(LawConfig& law) noexcept { return KickIn(law); }

namespace {

// Calls f(T{}) for each alternative T of LawConfig.
template <class F, std::size_t... I>
void ForEachKind(F&& f, std::index_sequence<I...>) {
  (f(std::variant_alternative_t<I, LawConfig>{}), ...);
}
template <class F>
void ForEachKind(F&& f) {
  ForEachKind(std::forward<F>(f), std::make_index_sequence<std::variant_size_v<LawConfig>>{});
}

}  // namespace

std::string LawKindNames() {
  std::string out;
  ForEachKind([&](const auto& law) { out += (out.empty() ? "" : ", ") + std::string(law.kKind); });
  return out;
}

bool IsLawKind(const std::string& kind) {
  bool found = false;
  ForEachKind([&](const auto& law) { found = found || kind == law.kKind; });
  return found;
}

std::string LawsFormatReference() {
  std::string out;
  ForEachKind([&](const auto& law) {
    using Law = std::decay_t<decltype(law)>;
    out += yaml::SelfReference<Law>(std::string("law.") + Law::kKind + ".");
  });
  return out;
}

std::unique_ptr<control::Law> MakeLaw(const LawConfig& law, const model::Parameters& controller) {
  return std::visit([&](const auto& l) { return l.Make(controller); }, law);
}

void Validate(const LawConfig& law, const model::RobotModel& controller, const std::string& source,
              const std::string& where) {
  model::ValidateForTargetDynamics(controller.parameters, controller.source);
  std::visit(
      [&](const auto& l) {
        yaml::FieldChecker check(source, where);
        std::decay_t<decltype(l)>::VisitFields(l, check);
        l.Check(controller, source, where);
      },
      law);
}

std::string LawFieldsYaml(const LawConfig& law, int indent) {
  return std::visit(
      [&](const auto& l) {
        yaml::FieldWriter writer(indent);
        std::decay_t<decltype(l)>::VisitFields(l, writer);
        return writer.text();
      },
      law);
}

nlohmann::json LawFieldsJson(const LawConfig& law) {
  return std::visit(
      [&](const auto& l) {
        yaml::FieldJson json;
        std::decay_t<decltype(l)>::VisitFields(l, json);
        return json.json();
      },
      law);
}

std::string DescribeLaw(const LawConfig& law) {
  return std::visit(
      [&](const auto& l) {
        using T = std::decay_t<decltype(l)>;
        yaml::FieldSummary summary;
        T::VisitFields(l, summary);
        return fmt::format("{} ({}): {}", T::kTitle, T::kSummary, summary.text());
      },
      law);
}

LawConfig ReadLaw(const std::string& kind, const YAML::Node& section, const std::string& source,
                  const std::string& where) {
  std::optional<LawConfig> out;
  ForEachKind([&](auto law) {
    using T = decltype(law);
    if (out || kind != T::kKind) return;
    yaml::FieldReader reader(section, source, where);
    T::VisitFields(law, reader);
    reader.Finish();
    out = law;
  });
  if (!out) throw InputError(source, where, fmt::format("'{}': expected one of {}", kind, LawKindNames()));
  return *out;
}

LawConfig LawFromFields(const std::string& kind, const std::vector<std::pair<std::string, std::string>>& fields,
                        const model::RobotModel& controller, const std::string& source) {
  if (!IsLawKind(kind)) throw InputError(source, "kind", fmt::format("'{}': expected one of {}", kind, LawKindNames()));
  // The defaults as a file would state them, then each assignment over them.
  LawConfig defaults;
  ForEachKind([&](auto law) {
    if (kind == decltype(law)::kKind) defaults = law;
  });
  YAML::Node node = YAML::Load(LawFieldsYaml(defaults, 0));
  if (!node.IsMap()) node = YAML::Node(YAML::NodeType::Map);
  for (const auto& [name, value] : fields) {
    // "kick.voltage": nested maps, each level created as needed.
    std::vector<std::string> path;
    std::size_t begin = 0;
    while (begin <= name.size()) {
      const std::size_t end = std::min(name.find('.', begin), name.size());
      path.push_back(name.substr(begin, end - begin));
      begin = end + 1;
    }
    std::vector<YAML::Node> chain = {node};
    for (std::size_t i = 0; i + 1 < path.size(); ++i) {
      YAML::Node next = chain.back()[path[i]];
      if (!next.IsMap()) {
        chain.back()[path[i]] = YAML::Node(YAML::NodeType::Map);
        next = chain.back()[path[i]];
      }
      chain.push_back(next);
    }
    chain.back()[path.back()] = value;
  }
  const LawConfig law = ReadLaw(kind, node, source, "");
  Validate(law, controller, source, "");
  return law;
}

}  // namespace brachio::config
