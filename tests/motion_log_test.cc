// Motion logs for identification (ident/motion_log.h): brachio run logs (segments of one closed
// gripper), simulate trajectories, foreign CSV through a column map (units, signs, offsets, nan
// rows, irregular sampling, gaps), windows, and every refusal naming its field. The AcroMonk
// recordings are read through problems/acromonk-columns.yaml when ../shared/data holds them.

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "brachio/common/error.h"
#include "brachio/ident/motion_log.h"
#include "brachio/runtime/run_log.h"

namespace {

namespace fs = std::filesystem;
using brachio::InputError;
using namespace brachio::ident;

class TempDir {
 public:
  TempDir() {
    std::string pattern = (fs::temp_directory_path() / "brachio-motion-log-XXXXXX").string();
    path_ = ::mkdtemp(pattern.data());
  }
  ~TempDir() { fs::remove_all(path_); }
  std::string Write(const std::string& name, const std::string& text) const {
    const std::string p = (path_ / name).string();
    std::ofstream(p, std::ios::binary) << text;
    return p;
  }

 private:
  fs::path path_;
};

InputError ExpectInputError(const std::function<void()>& f, const std::string& field, const std::string& fragment) {
  try {
    f();
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), field) << e.text();
    EXPECT_NE(e.text().find(fragment), std::string::npos) << e.text();
    return e;
  }
  ADD_FAILURE() << "no InputError (expected field " << field << ")";
  return InputError("", "", "");
}

// A swing: θ1 = 0.3 sin(3t), θ2 = 0.5 cos(3t), sampled at the given times.
std::string ForeignCsv(const std::vector<double>& times, const std::string& extra_row = "") {
  std::string out = "time_ms,shoulder_deg,elbow,shoulder_rate,tau\n";
  for (double t : times) {
    out += fmt::format("{},{},{},{},{}\n", 1000 * t, 0.3 * std::sin(3 * t) * 180 / M_PI, 0.5 * std::cos(3 * t),
                       0.9 * std::cos(3 * t), 0.1 * std::sin(5 * t));
  }
  return out + extra_row;
}

const char* kMap =
    "columns:\n"
    "  time: {column: time_ms, unit: ms}\n"
    "  theta1: {column: shoulder_deg, unit: deg, sign: -1, offset: 0.1 rad}\n"
    "  theta2: {column: elbow, unit: rad}\n"
    "  theta1_dot: {column: shoulder_rate, unit: rad/s, sign: -1}\n"
    "  input: {column: tau, unit: N*m}\n"
    "nan: skip\n";

std::vector<double> Regular(int n, double dt, double t0 = 0.0) {
  std::vector<double> t;
  for (int i = 0; i < n; ++i) t.push_back(t0 + i * dt);
  return t;
}

TEST(ColumnMap, ReadsUnitsSignsAndOffsets) {
  TempDir dir;
  const ColumnMap map = ReadColumnMap(dir.Write("map.yaml", kMap));
  EXPECT_EQ(map.time.column, "time_ms");
  EXPECT_DOUBLE_EQ(map.time.scale(), 1e-3);
  EXPECT_DOUBLE_EQ(map.theta1.scale(), M_PI / 180);
  EXPECT_EQ(map.theta1.sign, -1.0);
  EXPECT_DOUBLE_EQ(map.theta1.offset, 0.1);
  EXPECT_FALSE(map.theta2_dot.present());
  EXPECT_EQ(map.input_unit(), InputUnit::kNewtonMetre);
  EXPECT_STREQ(InputUnitName(map.input_unit()), "N*m");
}

TEST(ColumnMap, RefusesEachBadField) {
  TempDir dir;
  const auto refuses = [&](const std::string& text, const std::string& field, const std::string& fragment) {
    const std::string p = dir.Write("bad.yaml", text);
    const InputError e = ExpectInputError([&] { ReadColumnMap(p); }, field, fragment);
    EXPECT_EQ(e.source(), p);
  };
  const std::string map = kMap;
  refuses(std::string(kMap).replace(map.find("unit: deg"), 9, "unit: grad"), "columns.theta1.unit", "'grad'");
  refuses(std::string(kMap).replace(map.find("unit: N*m"), 9, "unit: A"), "columns.input.unit",
          "unit 'A' is wrong (expected a voltage: V or mV, or a torque: N*m");
  refuses(std::string(kMap).replace(map.find("unit: ms"), 8, "unit: rad"), "columns.time.unit",
          "unit 'rad' is wrong (expected a time: s, ms, us or min)");
  refuses(std::string(kMap).replace(map.find("sign: -1"), 8, "sign: 2"), "columns.theta1.sign", "1 or -1");
  refuses(std::string(kMap).replace(map.find("0.1 rad"), 7, "0.1 m"), "columns.theta1.offset", "unit 'm'");
  refuses(std::string(kMap).replace(map.find("nan: skip"), 9, "nan: keep"), "nan", "expected skip");
  refuses(std::string(kMap).replace(map.find("  theta2:"), 9, "  theta3:"), "columns.theta3", "");
  refuses("columns:\n  time: {column: t, unit: s}\n  theta1: {column: a, unit: rad}\n  input: {column: u, unit: V}\n",
          "columns.theta2", "missing");
}

// The column map's description: the other spellings of N*m, the units each quantity takes, an
// offset only on the angles and their rates, and the expectation a missing column states.
TEST(ColumnMap, DescribesEachColumnsUnitsAndOffset) {
  TempDir dir;
  const std::string base = "columns:\n  time: {column: t, unit: s}\n  theta1: {column: a, unit: rad}\n"
                           "  theta2: {column: b, unit: deg}\n";
  for (const char* spelling : {"N*m", "N m", "Nm", "N\xC2\xB7m"}) {
    const ColumnMap map = ReadColumnMap(dir.Write("torque.yaml", base + "  input: {column: u, unit: " + spelling + "}\n"));
    EXPECT_EQ(map.input.unit, spelling);
    EXPECT_DOUBLE_EQ(map.input.scale(), 1.0) << spelling;
    EXPECT_EQ(map.input_unit(), InputUnit::kNewtonMetre) << spelling;
  }
  const ColumnMap volts = ReadColumnMap(dir.Write("volts.yaml", base +
                                                  "  input: {column: u, unit: V}\n"
                                                  "  theta2_dot: {column: r, unit: deg/s, offset: 0.5 rad/s}\n"
                                                  "  joint1_torque: {column: j, unit: N m, sign: -1}\n"));
  EXPECT_EQ(volts.input_unit(), InputUnit::kVolt);
  EXPECT_EQ(volts.theta2.unit, "deg");
  EXPECT_DOUBLE_EQ(volts.theta2.scale(), M_PI / 180);
  EXPECT_EQ(volts.theta2_dot.unit, "deg/s");
  EXPECT_DOUBLE_EQ(volts.theta2_dot.scale(), M_PI / 180);
  EXPECT_DOUBLE_EQ(volts.theta2_dot.offset, 0.5);
  EXPECT_EQ(volts.joint1_torque.column, "j");
  EXPECT_EQ(volts.joint1_torque.sign, -1.0);
  EXPECT_DOUBLE_EQ(volts.joint1_torque.scale(), 1.0);
  EXPECT_FALSE(volts.theta1_dot.present());

  const auto refuses = [&](const std::string& text, const std::string& field, const std::string& fragment) {
    const std::string p = dir.Write("bad.yaml", text);
    ExpectInputError([&] { ReadColumnMap(p); }, field, fragment);
  };
  // Time, the input and joint 1's torque take no offset; a torque is never in volts.
  refuses("columns:\n  time: {column: t, unit: s, offset: 1 s}\n", "columns.time.offset", "unknown key");
  refuses(base + "  input: {column: u, unit: V, offset: 0 V}\n", "columns.input.offset", "unknown key");
  refuses(base + "  input: {column: u, unit: V}\n  joint1_torque: {column: j, unit: V}\n", "columns.joint1_torque.unit",
          "'V'");
  refuses(base + "  input: {column: u, unit: V}\n  theta1_dot: {column: r, unit: rad}\n", "columns.theta1_dot.unit",
          "unit 'rad' is wrong (expected an angular speed: rad/s");
  // A missing required column states its units once each; a column without its header name.
  refuses(base, "columns.input", "missing (expected {column: <header name>, unit: V or N*m})");
  refuses(base + "  input: {unit: V}\n", "columns.input.column", "missing");
  refuses(base + "  input: {column: \"\", unit: V}\n", "columns.input.column", "empty");
  refuses(base + "  input: [u, V]\n", "columns.input", "expected a map");
  refuses(base + "  input: {column: u, unit: V, sign: 0.5}\n", "columns.input.sign", "1 or -1");
}

// A column map's units are every spelling of the column's dimension that quantities take
// (common/quantity.h): the same motion logged in ms, mrad, rpm and mN*m reads as in s, rad,
// rad/s and N*m.
TEST(ColumnMap, TakesEverySpellingOfTheColumnsDimension) {
  TempDir dir;
  std::string si = "t,a,b,r,u\n", milli = "t,a,b,r,u\n";
  for (int i = 0; i < 200; ++i) {
    const double t = 0.002 * i, a = 0.3 * std::sin(3 * t), b = 0.5 * std::cos(3 * t), r = 0.9 * std::cos(3 * t),
                 u = 0.1 * std::sin(5 * t);
    si += fmt::format("{},{},{},{},{}\n", t, a, b, r, u);
    milli += fmt::format("{},{},{},{},{}\n", 1e3 * t, 1e3 * a, 1e3 * b, r * 30 / M_PI, 1e3 * u);
  }
  const auto read = [&](const std::string& name, const std::string& csv, const char* time, const char* angle,
                        const char* rate, const char* torque) {
    const ColumnMap map = ReadColumnMap(dir.Write(name + ".yaml",
        fmt::format("columns:\n  time: {{column: t, unit: {}}}\n  theta1: {{column: a, unit: {}}}\n"
                    "  theta2: {{column: b, unit: {}}}\n  theta1_dot: {{column: r, unit: {}}}\n"
                    "  input: {{column: u, unit: {}}}\n",
                    time, angle, angle, rate, torque)));
    return ReadMotionLog(dir.Write(name + ".csv", csv), &map);
  };
  const MotionLog a = read("si", si, "s", "rad", "rad/s", "N*m"), b = read("milli", milli, "ms", "mrad", "rpm", "mN*m");
  EXPECT_EQ(b.input_unit, InputUnit::kNewtonMetre);
  ASSERT_EQ(a.size(), 200u);
  ASSERT_EQ(b.size(), a.size());
  // The conversions differ from the SI file only by the rounding of the decimal text: 1e-12.
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_NEAR(b.t[i], a.t[i], 1e-12) << i;
    EXPECT_NEAR(b.theta1[i], a.theta1[i], 1e-12) << i;
    EXPECT_NEAR(b.theta2[i], a.theta2[i], 1e-12) << i;
    EXPECT_NEAR(b.theta1_dot[i], a.theta1_dot[i], 1e-12) << i;
    EXPECT_NEAR(b.input[i], a.input[i], 1e-12) << i;
  }
  EXPECT_NEAR(b.theta1[100], 0.3 * std::sin(3 * 0.2), 1e-12);
  // Microseconds and minutes are times too, millivolts a voltage; minutes are not an angle.
  const auto map = [&](const char* time, const char* angle) {
    return fmt::format("columns:\n  time: {{column: t, unit: {}}}\n  theta1: {{column: a, unit: {}}}\n"
                       "  theta2: {{column: b, unit: deg}}\n  input: {{column: u, unit: mV}}\n",
                       time, angle);
  };
  const ColumnMap us = ReadColumnMap(dir.Write("us.yaml", map("us", "mrad")));
  EXPECT_DOUBLE_EQ(us.time.scale(), 1e-6);
  EXPECT_DOUBLE_EQ(us.theta1.scale(), 1e-3);
  EXPECT_EQ(us.input_unit(), InputUnit::kVolt);
  EXPECT_DOUBLE_EQ(us.input.scale(), 1e-3);
  EXPECT_DOUBLE_EQ(ReadColumnMap(dir.Write("min.yaml", map("min", "rad"))).time.scale(), 60.0);
  const std::string wrong = dir.Write("wrong.yaml", map("s", "min"));
  ExpectInputError([&] { ReadColumnMap(wrong); }, "columns.theta1.unit", "unit 'min' is wrong (expected an angle: rad, mrad or deg)");
}

TEST(MotionLog, ColumnMapConvertsAndNotesNanRows) {
  TempDir dir;
  const std::string map_path = dir.Write("map.yaml", kMap);
  const ColumnMap map = ReadColumnMap(map_path);
  // Irregular sampling (3 to 5 ms), two rows with nan in a required column, one with nan in
  // an optional rate, one going back in time.
  std::vector<double> times;
  for (int i = 0; i < 100; ++i) times.push_back(0.004 * i + (i % 3 == 0 ? 0.001 : 0.0));
  std::string csv = ForeignCsv(times);
  csv += "500,nan,0.1,0.2,0.3\n";   // nan theta1: dropped
  csv += "501,1,0.1,0.2,\n";        // empty input: dropped
  csv += "502,1,0.1,nan,0.3\n";     // nan optional rate: kept
  csv += "100,1,0.1,0.2,0.3\n";     // not after 502 ms: dropped
  const MotionLog log = ReadMotionLog(dir.Write("log.csv", csv), &map);
  EXPECT_EQ(log.format, "column map " + map_path);
  ASSERT_EQ(log.size(), 101u);
  EXPECT_EQ(log.input_unit, InputUnit::kNewtonMetre);
  EXPECT_EQ(log.sha256.size(), 64u);
  // θ = sign·(column·unit) + offset, times in seconds.
  EXPECT_NEAR(log.t[10], 0.040, 1e-12);
  EXPECT_NEAR(log.theta1[10], -0.3 * std::sin(3 * log.t[10]) + 0.1, 1e-9);
  EXPECT_NEAR(log.theta2[10], 0.5 * std::cos(3 * log.t[10]), 1e-9);
  EXPECT_NEAR(log.theta1_dot[10], -0.9 * std::cos(3 * log.t[10]), 1e-9);
  EXPECT_TRUE(std::isnan(log.theta2_dot[10]));
  EXPECT_TRUE(std::isnan(log.theta1_dot.back()));
  EXPECT_TRUE(log.joint1_torque.empty());
  // The rows after 397 ms come 103 ms later (a gap): the one kept there is too short a segment.
  ASSERT_EQ(log.segments.size(), 1u);
  EXPECT_EQ(log.segments[0], std::make_pair(std::size_t{0}, std::size_t{100}));
  const auto has = [&](const std::string& s) {
    for (const auto& n : log.notes) {
      if (n == s) return true;
    }
    return false;
  };
  EXPECT_TRUE(has("1 row with nan in theta1 dropped")) << fmt::format("{}", fmt::join(log.notes, "; "));
  EXPECT_TRUE(has("1 row with nan in the input dropped"));
  EXPECT_TRUE(has("1 row with a time not after the previous row's dropped"));
  EXPECT_TRUE(has("1 segment shorter than 20 samples dropped"));
}

TEST(MotionLog, GapsSplitSegments) {
  TempDir dir;
  const ColumnMap map = ReadColumnMap(dir.Write("map.yaml", kMap));
  std::vector<double> t = Regular(50, 0.005);
  for (double x : Regular(30, 0.005, 1.0)) t.push_back(x);  // a 0.755 s gap
  for (double x : Regular(10, 0.005, 2.0)) t.push_back(x);  // a second gap, then too short a run
  const MotionLog log = ReadMotionLog(dir.Write("log.csv", ForeignCsv(t)), &map);
  ASSERT_EQ(log.segments.size(), 2u);
  EXPECT_EQ(log.segments[0], std::make_pair(std::size_t{0}, std::size_t{50}));
  EXPECT_EQ(log.segments[1], std::make_pair(std::size_t{50}, std::size_t{80}));
  EXPECT_EQ(log.size(), 90u);
  EXPECT_EQ(log.notes.size(), 2u);
  EXPECT_NE(log.notes[0].find("split at 2 gaps"), std::string::npos) << log.notes[0];
  EXPECT_NE(log.notes[1].find("1 segment shorter than 20"), std::string::npos) << log.notes[1];

  const MotionLog w = Window(log, 1.02, 3.0);
  EXPECT_NEAR(w.t.front(), 1.02, 1e-12);
  EXPECT_EQ(w.size(), 36u);
  ASSERT_EQ(w.segments.size(), 1u);  // the 10-sample run stays dropped
  EXPECT_EQ(w.segments[0], std::make_pair(std::size_t{0}, std::size_t{26}));
}

TEST(MotionLog, RefusesBadLogs) {
  TempDir dir;
  const std::string map_path = dir.Write("map.yaml", kMap);
  const ColumnMap map = ReadColumnMap(map_path);
  {
    std::string csv = ForeignCsv(Regular(30, 0.01));
    csv.replace(0, csv.find(','), "when");
    const std::string p = dir.Write("renamed.csv", csv);
    const InputError e = ExpectInputError([&] { ReadMotionLog(p, &map); }, "columns.time.column",
                                          "no column \"time_ms\" in " + p);
    EXPECT_EQ(e.source(), map_path);
  }
  ExpectInputError([&] { ReadMotionLog(dir.Write("few.csv", ForeignCsv(Regular(19, 0.01))), &map); }, "rows",
                   "19 usable samples");
  std::string still = "time_ms,shoulder_deg,elbow,shoulder_rate,tau\n";
  for (int i = 0; i < 40; ++i) still += fmt::format("{},0.01,0.0002,0,0.1\n", 10 * i);
  ExpectInputError([&] { ReadMotionLog(dir.Write("still.csv", still), &map); }, "theta1", "no motion");
  // Times going backwards are dropped, not an error, until too few remain.
  std::vector<double> back = Regular(30, 0.01);
  for (int i = 0; i < 15; ++i) back.push_back(0.001 * i);
  EXPECT_EQ(ReadMotionLog(dir.Write("back.csv", ForeignCsv(back)), &map).size(), 30u);
  ExpectInputError([&] { ReadMotionLog(dir.Write("bad.csv", ForeignCsv(Regular(30, 0.01), "1,x,2,3,4\n")), &map); },
                   "line 32, column shoulder_deg", "'x' is not a number");
  ExpectInputError([&] { ReadMotionLog(dir.Write("other.csv", "a,b\n1,2\n"), nullptr); }, "header",
                   "not a brachio run log or trajectory");
  const MotionLog log = ReadMotionLog(dir.Write("ok.csv", ForeignCsv(Regular(100, 0.01))), &map);
  ExpectInputError([&] { Window(log, 2.0, 3.0); }, "--from", "after the log's end");
  ExpectInputError([&] { Window(log, -2.0, -1.0); }, "--to", "before the log's start");
  ExpectInputError([&] { Window(log, 0.5, 0.6); }, "--to", "keeps 11 samples");
  ExpectInputError([&] { Window(log, 0.6, 0.5); }, "--to", "not after the window's start");
}

TEST(MotionLog, TrajectoryIsOneVoltSegment) {
  TempDir dir;
  std::string csv = "t,theta1,theta2,theta1_dot,theta2_dot,voltage,r,theta,theta_dot,gripper_x,gripper_y,energy\n";
  for (int i = 0; i < 50; ++i) {
    const double t = 0.01 * i;
    csv += fmt::format("{},{},{},{},{},{},0,0,0,0,0,0\n", t, 0.2 * t, -0.1 * t, 0.2, -0.1, 1.5);
  }
  const MotionLog log = ReadMotionLog(dir.Write("trajectory.csv", csv), nullptr);
  EXPECT_EQ(log.format, "brachio trajectory");
  EXPECT_EQ(log.input_unit, InputUnit::kVolt);
  ASSERT_EQ(log.size(), 50u);
  EXPECT_DOUBLE_EQ(log.theta1_dot[3], 0.2);
  EXPECT_DOUBLE_EQ(log.input[7], 1.5);
  ASSERT_EQ(log.segments.size(), 1u);
  EXPECT_EQ(log.segments[0].second, 50u);
  EXPECT_TRUE(log.notes.empty());
}

// A run log: both grippers closed (calibrate), then arm A holding (30 ticks), both closed, then
// arm B holding (25 ticks, pivot_arm 1), both again, then arm A for 10 ticks (too short).
TEST(MotionLog, RunLogSegmentsAreOneGripperRuns) {
  TempDir dir;
  std::string csv = brachio::runtime::LogHeader() + "\n";
  int tick = 0;
  const auto rows = [&](int n, const char* phase, int closed_a, int closed_b, int pivot) {
    for (int i = 0; i < n; ++i, ++tick) {
      const double t = 0.005 * tick;
      // The estimates move; the truth columns are empty as from a real robot.
      csv += fmt::format("{},{},,{},0,0,0.01,0,{},{},1,{},{},{},{},0.5,{},0.6,0,1.2,0,,,,,,,\n", t, phase, 0.5 * std::sin(t),
                         closed_a, closed_b, 0.3 * std::sin(2 * t), -0.2 * t, 0.6 * std::cos(2 * t), -0.2, pivot);
    }
  };
  rows(10, "calibrate", 1, 1, 0);
  rows(30, "swing", 1, 0, 0);
  rows(5, "settle", 1, 1, 0);
  rows(25, "swing", 0, 1, 1);
  rows(5, "settle", 1, 1, 1);
  rows(10, "swing", 1, 0, 0);
  const MotionLog log = ReadMotionLog(dir.Write("run.csv", csv), nullptr);
  EXPECT_EQ(log.format, "brachio run log");
  EXPECT_EQ(log.input_unit, InputUnit::kVolt);
  EXPECT_EQ(log.size(), 85u);
  ASSERT_EQ(log.segments.size(), 2u);
  EXPECT_EQ(log.segments[0], std::make_pair(std::size_t{10}, std::size_t{40}));
  EXPECT_EQ(log.segments[1], std::make_pair(std::size_t{45}, std::size_t{70}));
  EXPECT_NEAR(log.theta1[20], 0.3 * std::sin(2 * 0.1), 1e-12);
  EXPECT_NEAR(log.theta2_dot[20], -0.2, 1e-12);
  EXPECT_NEAR(log.input[20], 0.5 * std::sin(0.1), 1e-12);
  ASSERT_EQ(log.notes.size(), 1u);
  EXPECT_EQ(log.notes[0], "1 segment shorter than 20 samples dropped");
  // A run log's voltage is a command held over its tick, in the whole log and in a window of it.
  EXPECT_TRUE(log.input_held);
  EXPECT_TRUE(Window(log, log.t[10], log.t[60]).input_held);

  // Only both-closed ticks: no segment.
  std::string closed = brachio::runtime::LogHeader() + "\n";
  csv.swap(closed);
  tick = 0;
  rows(40, "settle", 1, 1, 0);
  ExpectInputError([&] { ReadMotionLog(dir.Write("closed.csv", csv), nullptr); }, "segments", "one gripper closed");
}

// The AcroMonk recordings through the column map this repository ships: the free swing the map
// documents is where the data says it is.
TEST(MotionLog, AcroMonkThroughItsColumnMap) {
  const std::string data = std::string(BRACHIO_SOURCE_DIR) + "/../shared/data/acromonk/";
  if (!fs::exists(data + "ZB_pd_1x.csv")) GTEST_SKIP() << "no " << data;
  const ColumnMap map = ReadColumnMap(std::string(BRACHIO_SOURCE_DIR) + "/problems/acromonk-columns.yaml");
  const MotionLog zb = ReadMotionLog(data + "ZB_pd_1x.csv", &map);
  EXPECT_EQ(zb.size(), 693u);
  EXPECT_EQ(zb.input_unit, InputUnit::kNewtonMetre);
  ASSERT_EQ(zb.segments.size(), 1u);  // the sample rate changes (8 ms to 4.5 ms), no gap
  const MotionLog swing = Window(zb, 0.1025, 3.6895);
  EXPECT_EQ(swing.size(), 677u);
  // Hanging at rest the shoulder reads 0.0464 rad: θ1 = 0.0464 − 0.063606 rad.
  EXPECT_NEAR(zb.theta1[0], 0.0464413 - 0.063606, 1e-6);

  const MotionLog bf = ReadMotionLog(data + "BF_pd_5x.csv", &map);
  EXPECT_EQ(bf.size(), 3578u);
  EXPECT_TRUE(bf.notes.empty());
  EXPECT_EQ(Window(bf, 0.2455, 2.0688).size(), 548u);
}

}  // namespace
