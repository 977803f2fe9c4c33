// Enum names (common/enum_names.h): every enum's table names every value once, NameOf and
// ParseName are inverse, the names are the spellings files, logs and messages use (literals
// typed here or read from the shipped files, never taken from the tables), and the parsers'
// messages are the ones the command line has always printed.
#include <gtest/gtest.h>

#include <fstream>
#include <functional>
#include <regex>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "brachio/common/enum_names.h"
#include "brachio/common/error.h"
#include "brachio/config/law_config.h"
#include "brachio/design/ladder.h"
#include "brachio/design/problem.h"
#include "brachio/design/solver_result.h"
#include "brachio/design/swingup.h"
#include "brachio/ident/identify.h"
#include "brachio/ident/motion_log.h"
#include "brachio/runtime/start_pose.h"
#include "brachio/runtime/supervisor.h"
#include "brachio/sim/integrator_options.h"
#include "brachio/sim/simulator.h"
#include "brachio/study/study.h"
#include "brachio/study/uncertainty.h"

namespace {

using brachio::ChoiceList;
using brachio::InputError;
using brachio::NameOf;
using brachio::ParseName;
namespace control = brachio::control;
namespace design = brachio::design;
namespace ident = brachio::ident;
namespace runtime = brachio::runtime;
namespace sim = brachio::sim;
namespace study = brachio::study;

// `expected` lists every value of E in declaration order (0, 1, ...) with its spelling. Checks
// that the table has exactly these, NameOf gives each spelling, ParseName reads each back, and
// an unknown spelling is refused without touching the value.
template <class E>
void ExpectNames(const std::vector<std::pair<E, std::string>>& expected) {
  ASSERT_EQ(Names(E{}).size(), expected.size()) << "one name per value";
  std::set<std::string> seen;
  for (std::size_t i = 0; i < expected.size(); ++i) {
    const auto& [value, name] = expected[i];
    ASSERT_EQ(static_cast<std::size_t>(value), i) << "expected lists the values in declaration order";
    EXPECT_EQ(NameOf(value), name);
    E parsed = expected[(i + 1) % expected.size()].first;
    EXPECT_TRUE(ParseName(name, parsed)) << name;
    EXPECT_EQ(parsed, value) << name;
    EXPECT_TRUE(seen.insert(name).second) << name << " is named twice";
  }
  E untouched = expected.back().first;
  EXPECT_FALSE(ParseName("no-such-name", untouched));
  EXPECT_EQ(untouched, expected.back().first);
  EXPECT_FALSE(ParseName(expected.front().second + " ", untouched)) << "names match exactly";
}

std::string ReadSource(const std::string& relative) {
  std::ifstream in(std::string(BRACHIO_SOURCE_DIR) + "/" + relative);
  EXPECT_TRUE(in) << relative;
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// Every value given to `key` in a shipped YAML file ("key: value", quotes dropped), in order.
std::vector<std::string> ValuesOf(const std::string& relative, const std::string& key) {
  const std::string text = ReadSource(relative);
  const std::regex pattern("(^|[\\s{,])" + key + ":\\s*\"?([A-Za-z0-9_*.-]+)\"?");
  std::vector<std::string> values;
  for (auto it = std::sregex_iterator(text.begin(), text.end(), pattern); it != std::sregex_iterator(); ++it) {
    values.push_back((*it)[2]);
  }
  EXPECT_FALSE(values.empty()) << relative << " has no " << key;
  return values;
}

// The value of E that `relative` spells for `key` (every occurrence must parse).
template <class E>
std::vector<E> ParsedFrom(const std::string& relative, const std::string& key) {
  std::vector<E> out;
  for (const std::string& text : ValuesOf(relative, key)) {
    E value{};
    EXPECT_TRUE(ParseName(text, value)) << relative << ": " << key << ": " << text;
    out.push_back(value);
  }
  return out;
}

std::string MessageOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.text();
  }
  return "(no InputError)";
}

TEST(EnumNames, RuntimeLogNames) {
  using runtime::Phase;
  ExpectNames<Phase>({{Phase::kCalibrate, "calibrate"},
                      {Phase::kRelease, "release"},
                      {Phase::kSwing, "swing"},
                      {Phase::kKick, "kick"},
                      {Phase::kSwingUp, "swingup"},
                      {Phase::kClosing, "closing"},
                      {Phase::kSettle, "settle"},
                      {Phase::kDone, "done"},
                      {Phase::kSafeStop, "safe_stop"}});
  using runtime::Outcome;
  ExpectNames<Outcome>({{Outcome::kRunning, "running"},
                        {Outcome::kCompleted, "completed"},
                        {Outcome::kMissedBar, "missed_bar"},
                        {Outcome::kSafeStop, "safe_stop"}});
  using runtime::TaskEvent;
  ExpectNames<TaskEvent>({{TaskEvent::kNone, ""},
                          {TaskEvent::kOpenRearGripper, "open_rear_gripper"},
                          {TaskEvent::kKick, "kick"},
                          {TaskEvent::kLadderLawOn, "ladder_law_on"},
                          {TaskEvent::kSwingUpLawOn, "swingup_law_on"},
                          {TaskEvent::kCaptureCloseGripper, "capture_close_gripper"},
                          {TaskEvent::kGrasped, "grasped"},
                          {TaskEvent::kSwapArms, "swap_arms"}});
  using runtime::StartPose;
  ExpectNames<StartPose>({{StartPose::kCeiling, "ceiling"}, {StartPose::kHanging, "hanging"}});
  // The wrappers the logs call say the same.
  EXPECT_STREQ(runtime::PhaseName(Phase::kSafeStop), "safe_stop");
  EXPECT_STREQ(runtime::OutcomeName(Outcome::kMissedBar), "missed_bar");
  EXPECT_STREQ(runtime::TaskEventName(TaskEvent::kNone), "");
  EXPECT_STREQ(runtime::TaskEventName(TaskEvent::kSwapArms), "swap_arms");
}

TEST(EnumNames, DesignNames) {
  using design::LadderCondition;
  ExpectNames<LadderCondition>({{LadderCondition::kSymmetric, "symmetric"},
                                {LadderCondition::kReach, "reach"},
                                {LadderCondition::kCapture, "capture"}});
  using design::CaptureSide;
  ExpectNames<CaptureSide>(
      {{CaptureSide::kEither, "either"}, {CaptureSide::kFront, "front"}, {CaptureSide::kRear, "rear"}});
  using design::SwingUpObjective;
  ExpectNames<SwingUpObjective>({{SwingUpObjective::kTime, "time"}, {SwingUpObjective::kMargin, "margin"}});
  using design::ProblemKind;
  ExpectNames<ProblemKind>({{ProblemKind::kLadder, "ladder"}, {ProblemKind::kSwingUp, "swingup"}});
  using design::SolverStatus;
  ExpectNames<SolverStatus>({{SolverStatus::kConverged, "converged"},
                             {SolverStatus::kNoSolution, "no_solution"},
                             {SolverStatus::kMaxIterations, "max_iterations"},
                             {SolverStatus::kNumericalFailure, "numerical_failure"}});
  EXPECT_STREQ(design::LadderConditionName(LadderCondition::kReach), "reach");
  EXPECT_STREQ(design::CaptureSideName(CaptureSide::kRear), "rear");
  EXPECT_STREQ(design::ProblemKindName(ProblemKind::kSwingUp), "swingup");
  EXPECT_STREQ(design::SolverStatusName(SolverStatus::kNoSolution), "no_solution");
}

TEST(EnumNames, SimulationIdentificationAndStudyNames) {
  using sim::EventKind;
  ExpectNames<EventKind>({{EventKind::kCapture, "capture"},
                          {EventKind::kClosestApproach, "closest_approach"},
                          {EventKind::kStick, "stick"},
                          {EventKind::kSlip, "slip"},
                          {EventKind::kJointLimit, "joint_limit"}});
  using sim::SimulationStatus;
  ExpectNames<SimulationStatus>({{SimulationStatus::kCompleted, "completed"},
                                 {SimulationStatus::kCaptured, "captured"},
                                 {SimulationStatus::kJointLimit, "joint_limit"},
                                 {SimulationStatus::kIntegratorFailure, "integrator_failure"},
                                 {SimulationStatus::kEventLimit, "event_limit"}});
  using sim::OdeMethod;
  ExpectNames<OdeMethod>({{OdeMethod::kAdams, "adams"},
                          {OdeMethod::kBdf, "bdf"},
                          {OdeMethod::kDopri5, "dopri5"},
                          {OdeMethod::kArkodeVerner65, "arkode-verner65"},
                          {OdeMethod::kArkodeFehlberg78, "arkode-fehlberg78"},
                          {OdeMethod::kArkodeDopri5, "arkode-dopri5"}});
  OdeMethod method = OdeMethod::kAdams;
  EXPECT_TRUE(sim::ParseOdeMethod("arkode-dopri5", &method));
  EXPECT_EQ(method, OdeMethod::kArkodeDopri5);
  EXPECT_FALSE(sim::ParseOdeMethod("rk4", &method));
  EXPECT_STREQ(sim::OdeMethodName(OdeMethod::kBdf), "bdf");

  using ident::IdentifyStatus;
  ExpectNames<IdentifyStatus>({{IdentifyStatus::kConverged, "converged"},
                               {IdentifyStatus::kNotConverged, "not converged"},
                               {IdentifyStatus::kNoInformation, "no information"},
                               {IdentifyStatus::kNumericalFailure, "numerical failure"},
                               {IdentifyStatus::kAtBound, "at bound"}});
  using ident::InputUnit;
  ExpectNames<InputUnit>({{InputUnit::kVolt, "V"}, {InputUnit::kNewtonMetre, "N*m"}});
  using study::Distribution;
  ExpectNames<Distribution>({{Distribution::kUniform, "uniform"},
                             {Distribution::kNormal, "normal"},
                             {Distribution::kLogNormal, "lognormal"},
                             {Distribution::kRange, "uniform range"},
                             {Distribution::kFixed, "fixed"}});
  using study::StudyKind;
  ExpectNames<StudyKind>({{StudyKind::kDesignLadder, "design-ladder"},
                          {StudyKind::kMapSwingUp, "map-swingup"},
                          {StudyKind::kVerify, "verify"}});
  EXPECT_STREQ(study::StudyKindName(StudyKind::kMapSwingUp), "map-swingup");
  using control::EnergyPumping;
  ExpectNames<EnergyPumping>({{EnergyPumping::kVelocity, "velocity"}, {EnergyPumping::kPrintedEq10, "printed-eq10"}});
}

// The spellings in the shipped problem, study, uncertainty and config files name the values
// those files mean.
TEST(EnumNames, ShippedFilesSpellTheirValues) {
  using design::ProblemKind;
  EXPECT_EQ(ParsedFrom<ProblemKind>("problems/paper-ladder-0.6.yaml", "kind"),
            std::vector<ProblemKind>{ProblemKind::kLadder});
  EXPECT_EQ(ParsedFrom<ProblemKind>("problems/paper-swingup-0.6.yaml", "kind"),
            std::vector<ProblemKind>{ProblemKind::kSwingUp});
  EXPECT_EQ(ParsedFrom<design::LadderCondition>("problems/paper-ladder-0.6.yaml", "condition"),
            std::vector<design::LadderCondition>{design::LadderCondition::kSymmetric});
  EXPECT_EQ(ParsedFrom<design::CaptureSide>("problems/paper-swingup-0.6.yaml", "side"),
            std::vector<design::CaptureSide>{design::CaptureSide::kFront});
  EXPECT_EQ(ParsedFrom<design::SwingUpObjective>("problems/paper-swingup-0.6.yaml", "objective"),
            std::vector<design::SwingUpObjective>{design::SwingUpObjective::kTime});
  EXPECT_EQ(ParsedFrom<design::SolverStatus>("tests/data/config_valid.yaml", "solver_status"),
            std::vector<design::SolverStatus>{design::SolverStatus::kConverged});
  EXPECT_EQ(ParsedFrom<design::LadderCondition>("tests/data/config_valid.yaml", "condition"),
            std::vector<design::LadderCondition>{design::LadderCondition::kSymmetric});
  EXPECT_EQ(ParsedFrom<study::Distribution>("problems/uncertainty-paper.yaml", "distribution"),
            std::vector<study::Distribution>(3, study::Distribution::kUniform));
  // The column map's elbow input: "input: {column: elbow_meas_tau, unit: N*m, sign: 1}".
  const std::string columns = ReadSource("problems/acromonk-columns.yaml");
  std::smatch input;
  ASSERT_TRUE(std::regex_search(columns, input, std::regex("\\binput: \\{[^}]*unit: ([^,}]+)")));
  ident::InputUnit unit = ident::InputUnit::kVolt;
  EXPECT_TRUE(ParseName(input[1].str(), unit)) << input[1];
  EXPECT_EQ(unit, ident::InputUnit::kNewtonMetre);
  using study::StudyKind;
  EXPECT_EQ(ParsedFrom<StudyKind>("studies/omega-vs-spacing.yaml", "command"),
            std::vector<StudyKind>{StudyKind::kDesignLadder});
  EXPECT_EQ(ParsedFrom<StudyKind>("studies/swingup-capture-map.yaml", "command"),
            std::vector<StudyKind>{StudyKind::kMapSwingUp});
  EXPECT_EQ(ParsedFrom<StudyKind>("studies/robustness.yaml", "command"), std::vector<StudyKind>{StudyKind::kVerify});
  using runtime::StartPose;
  const std::vector<StartPose> starts = {StartPose::kCeiling, StartPose::kCeiling, StartPose::kHanging,
                                         StartPose::kHanging};
  EXPECT_EQ(ParsedFrom<StartPose>("studies/robustness.yaml", "start"), starts);
}

// The messages the command line and the file readers print for a name they do not know.
TEST(EnumNames, ParsersSayWhatTheyExpect) {
  EXPECT_EQ(runtime::ParseStartPose("hanging", "--start"), runtime::StartPose::kHanging);
  EXPECT_EQ(MessageOf([] { runtime::ParseStartPose("sideways", "--start"); }),
            "--start: 'sideways': expected ceiling or hanging");
  EXPECT_EQ(MessageOf([] { runtime::ParseStartPose("up", "s.yaml", "parameters.configs[0].start"); }),
            "s.yaml: parameters.configs[0].start: 'up': expected ceiling or hanging");
  EXPECT_EQ(MessageOf([] { design::ParseLadderCondition("tight", "--condition"); }),
            "--condition: 'tight': expected symmetric, reach or capture");
  EXPECT_EQ(MessageOf([] { design::ParseCaptureSide("left", "--side"); }),
            "--side: 'left': expected either, front or rear");
  EXPECT_EQ(MessageOf([] { design::ParseSwingUpObjective("speed", "--objective"); }),
            "--objective: 'speed': expected time or margin");
  EXPECT_EQ(ChoiceList<study::StudyKind>(", "), "design-ladder, map-swingup or verify");
  EXPECT_EQ(ChoiceList<design::LadderCondition>(), "symmetric or reach or capture");
  EXPECT_EQ(ChoiceList<runtime::Phase>(", "),
            "calibrate, release, swing, kick, swingup, closing, settle, done or safe_stop");
}

}  // namespace
