// `brachio animate LOG -o out.gif|out.svg|out.png` end to end: the built binary (BRACHIO_CLI) in
// a fresh directory, its exit code, stdout, stderr and the file it writes.
//
// The GIF is checked by walking its blocks (header, colour tables, extensions, image
// descriptors, trailer): the number of frames, each frame's delay, the looping extension and
// the picture's size. Expected frame counts are worked out by hand from the documented rule:
// a frame every speed/fps seconds of the run from its first sample, and the last sample, with
// the GIF's delay a whole number of 1/100 s.
//
// Project standard (tests/cli_test.cc): bad input is exit 2 with exactly one stderr line
// `error: <file or flag>: ...` and no output file.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include "brachio/io/plot.h"
#include "cli_harness.h"

namespace {

namespace fs = std::filesystem;
using brachio::testing::Args;
using brachio::testing::ReadText;
using brachio::testing::WriteText;
using Result = brachio::testing::CliResult;

// --- a GIF block walker ------------------------------------------------------------------------

struct GifInfo {
  std::string error;             // empty when the whole file parsed
  int width = 0, height = 0;     // logical screen
  int images = 0;                // image descriptors (0x2C)
  std::vector<int> delays;       // per graphic control extension (0x21 0xF9), 1/100 s
  bool netscape = false;         // the NETSCAPE2.0 application extension (looping)
  int loops = -1;                // its loop count (0: for ever)
  std::size_t trailing = 0;      // bytes after the trailer (0x3B)
};

GifInfo WalkGif(const std::string& bytes) {
  GifInfo g;
  std::size_t i = 0;
  const auto have = [&](std::size_t n) { return i + n <= bytes.size(); };
  const auto u8 = [&](std::size_t k) { return static_cast<unsigned>(static_cast<unsigned char>(bytes[k])); };
  const auto u16 = [&](std::size_t k) { return static_cast<int>(u8(k) | (u8(k + 1) << 8)); };
  // Data sub-blocks: a size byte, that many bytes, ..., a zero size.
  const auto skip_sub_blocks = [&]() {
    for (;;) {
      if (!have(1)) return false;
      const std::size_t n = u8(i++);
      if (n == 0) return true;
      if (!have(n)) return false;
      i += n;
    }
  };
  if (!have(13) || (bytes.compare(0, 6, "GIF89a") != 0 && bytes.compare(0, 6, "GIF87a") != 0)) {
    g.error = "no GIF header";
    return g;
  }
  g.width = u16(6);
  g.height = u16(8);
  const unsigned screen = u8(10);
  i = 13;
  if (screen & 0x80u) i += 3u * (1u << ((screen & 7u) + 1u));  // global colour table
  for (;;) {
    if (!have(1)) {
      g.error = "truncated before the trailer";
      return g;
    }
    const unsigned block = u8(i++);
    if (block == 0x3B) break;  // trailer
    if (block == 0x21) {       // extension
      if (!have(1)) {
        g.error = "truncated extension";
        return g;
      }
      const unsigned label = u8(i++);
      if (label == 0xF9) {  // graphic control: size 4, packed, delay (LE), transparent index, 0
        if (!have(6) || u8(i) != 4 || u8(i + 5) != 0) {
          g.error = "malformed graphic control extension";
          return g;
        }
        g.delays.push_back(u16(i + 2));
        i += 6;
        continue;
      }
      if (label == 0xFF && have(12) && u8(i) == 11) {  // application extension
        const std::string app = bytes.substr(i + 1, 11);
        i += 12;
        if (app == "NETSCAPE2.0") {
          g.netscape = true;
          if (have(4) && u8(i) == 3 && u8(i + 1) == 1) g.loops = u16(i + 2);
        }
      }
      if (!skip_sub_blocks()) {
        g.error = "truncated extension data";
        return g;
      }
      continue;
    }
    if (block == 0x2C) {  // image descriptor: left, top, width, height, packed
      if (!have(9)) {
        g.error = "truncated image descriptor";
        return g;
      }
      const unsigned packed = u8(i + 8);
      i += 9;
      if (packed & 0x80u) i += 3u * (1u << ((packed & 7u) + 1u));  // local colour table
      if (!have(1)) {
        g.error = "truncated image data";
        return g;
      }
      ++i;  // LZW minimum code size
      if (!skip_sub_blocks()) {
        g.error = "truncated image data";
        return g;
      }
      ++g.images;
      continue;
    }
    std::ostringstream os;
    os << "unknown block 0x" << std::hex << block << " at byte " << std::dec << (i - 1);
    g.error = os.str();
    return g;
  }
  g.trailing = bytes.size() - i;
  return g;
}

// --- the fixture ---------------------------------------------------------------------------------

// Inputs made by the CLI once per process, lazily (ctest gives every test a process of its own):
// a 1 s ladder swing (simulate, 100 samples/s, first row t = 0, last t = 1) and a 1-rung run log.
class AnimateCli : public brachio::testing::CliTest {
 protected:
  static void SetUpTestSuite() {
    shared_ = fs::temp_directory_path() / ("brachio_animate_cli_shared_" + std::to_string(::getpid()));
    fs::remove_all(shared_);
    fs::create_directories(shared_ / "capture");
  }
  static void TearDownTestSuite() {
    std::error_code ignored;
    fs::remove_all(shared_, ignored);
  }
  void SetUp() override {
    CliTest::SetUp();
    inputs_ = root_ / "inputs";
    fs::create_directories(inputs_);
  }

  static Result RunShared(const Args& args) { return brachio::testing::RunBrachio(shared_, shared_ / "capture", args); }

  static std::string Swing() {
    const fs::path path = shared_ / "swing.csv";
    if (!fs::exists(path)) {
      const Result r = RunShared({"simulate", "--controller", "ladder", "--omega", "3.36", "--start", "ladder:0.6",
                                  "--no-stop-at-capture", "--duration", "1.0", "--output-rate", "100", "-o",
                                  path.string()});
      EXPECT_EQ(r.exit_code, 0) << r;
    }
    return path.string();
  }
  static std::string RunLog() {
    const fs::path path = shared_ / "run.csv";
    if (!fs::exists(path)) {
      const Result d = RunShared({"design", "ladder", "--spacing", "0.6", "-o", "l.yaml"});
      EXPECT_EQ(d.exit_code, 0) << d;
      const Result r = RunShared({"run", "l.yaml", "--robot", "sim", "--rungs", "1", "--log", path.string()});
      EXPECT_EQ(r.exit_code, 0) << r;
    }
    return path.string();
  }
  // table1 with 0.6 m links (written from the preset's file, lengths replaced).
  static std::string LongLinksModel() {
    const fs::path path = shared_ / "long-links.yaml";
    if (!fs::exists(path)) {
      std::string text = ReadText(fs::path(BRACHIO_SOURCE_DIR) / "problems/models/table1.yaml");
      for (const char* key : {"l1: 0.50 m", "l2: 0.50 m"}) {
        const std::size_t at = text.find(key);
        EXPECT_NE(at, std::string::npos) << key;
        if (at != std::string::npos) text.replace(at + 4, 4, "0.60");
      }
      const std::size_t name = text.find("model: table1");
      if (name != std::string::npos) text.replace(name, 13, "model: long-links");
      WriteText(path, text);
    }
    return path.string();
  }

  // The first and last t of a CSV written by brachio (first column t).
  static std::pair<double, double> TimeSpan(const std::string& path) {
    std::istringstream in(ReadText(path));
    std::string line, first, last;
    std::getline(in, line);  // header
    while (std::getline(in, line)) {
      if (line.empty()) continue;
      if (first.empty()) first = line;
      last = line;
    }
    return {std::stod(first.substr(0, first.find(','))), std::stod(last.substr(0, last.find(',')))};
  }


  // Bad input: exit 2, exactly one stderr line "error: ..." naming each of `mentions`, nothing
  // on stdout, and no file written in the work directory.
  void ExpectBadInput(const Args& args, const std::vector<std::string>& mentions) {
    const Result r = Run(args);
    brachio::testing::ExpectBadInputResult(r, mentions);
    EXPECT_TRUE(WorkFiles().empty()) << "a file was written on bad input\n" << r;
  }

  static inline fs::path shared_;
  fs::path inputs_;
};

#define SKIP_WITHOUT_GNUPLOT() \
  if (!brachio::io::GnuplotAvailable()) GTEST_SKIP() << "gnuplot is not installed"

// --- GIF -----------------------------------------------------------------------------------------

struct GifCase {
  double fps, speed;
  int delay;   // 1/100 s: round(100 / fps), at least 2
  int frames;  // over the 1 s swing
};

// Over the 1 s swing (t = 0 to 1): a frame every speed/fps' s, fps' = 100/delay, and the end.
//   10 fps, 1x:   delay 10, every 0.1 s:  0, 0.1, ..., 1.0                  -> 11
//   20 fps, 2x:   delay 5, every 0.1 s                                      -> 11
//   25 fps, 0.5x: delay 4, every 0.02 s:  0, 0.02, ..., 1.0                 -> 51
//   30 fps, 1x:   delay 3 (33.3 fps), every 0.03 s: 0 ... 0.99, then 1.0    -> 35
//   50 fps, 4x:   delay 2, every 0.08 s: 0 ... 0.96, then 1.0               -> 14
//    1 fps, 0.25x: delay 100, every 0.25 s: 0, 0.25, ..., 1.0              -> 5
TEST_F(AnimateCli, GifFramesAndDelayFollowFpsAndSpeed) {
  SKIP_WITHOUT_GNUPLOT();
  const std::string swing = Swing();
  const auto [t0, t1] = TimeSpan(swing);
  ASSERT_EQ(t0, 0.0);
  ASSERT_EQ(t1, 1.0);
  const std::vector<GifCase> cases = {{10, 1, 10, 11}, {20, 2, 5, 11}, {25, 0.5, 4, 51},
                                      {30, 1, 3, 35},  {50, 4, 2, 14}, {1, 0.25, 100, 5}};
  for (const GifCase& c : cases) {
    std::ostringstream name;
    name << "fps " << c.fps << ", speed " << c.speed;
    SCOPED_TRACE(name.str());
    std::ostringstream fps, speed;
    fps << c.fps;
    speed << c.speed;
    const Result r = Run({"animate", swing, "-o", "swing.gif", "--fps", fps.str(), "--speed", speed.str()});
    ASSERT_EQ(r.exit_code, 0) << r;
    EXPECT_TRUE(r.err.empty()) << r;
    const GifInfo g = WalkGif(ReadText(work_ / "swing.gif"));
    ASSERT_TRUE(g.error.empty()) << g.error;
    EXPECT_EQ(g.trailing, 0u);
    EXPECT_EQ(g.images, c.frames);
    ASSERT_EQ(g.delays.size(), static_cast<std::size_t>(c.frames)) << "one graphic control extension per frame";
    for (const int d : g.delays) EXPECT_EQ(d, c.delay);
    EXPECT_TRUE(g.netscape);
    EXPECT_EQ(g.loops, 0) << "loops for ever";
    EXPECT_EQ(g.width, 720);   // the documented default size
    EXPECT_EQ(g.height, 400);
    EXPECT_NE(r.out.find(std::to_string(c.frames) + " frames"), std::string::npos) << r;
    fs::remove(work_ / "swing.gif");
  }
}

// --width/--height set the GIF's size; a run log animates from its first to its last tick.
TEST_F(AnimateCli, GifOfARunLogAndItsSize) {
  SKIP_WITHOUT_GNUPLOT();
  const std::string log = RunLog();
  const auto [t0, t1] = TimeSpan(log);
  ASSERT_EQ(t0, 0.0);
  ASSERT_GT(t1, 1.0);  // calibration 0.2 s, release lead, a ~0.94 s swing, closing, settling
  // 10 fps at 2x: a frame every 0.2 s of the run (times k * 0.2 for k = 0 .. floor(t1 / 0.2)),
  // and the last tick when it is off that grid.
  const long on_grid = static_cast<long>(std::floor(t1 / 0.2 + 1e-9)) + 1;
  const bool end_on_grid = std::abs(t1 - 0.2 * static_cast<double>(on_grid - 1)) < 1e-9;
  const int expected = static_cast<int>(on_grid) + (end_on_grid ? 0 : 1);
  const Result r = Run({"animate", log, "-o", "run.gif", "--fps", "10", "--speed", "2", "--width", "360", "--height",
                        "240", "--title", "one rung"});
  ASSERT_EQ(r.exit_code, 0) << r;
  const GifInfo g = WalkGif(ReadText(work_ / "run.gif"));
  ASSERT_TRUE(g.error.empty()) << g.error;
  EXPECT_EQ(g.width, 360);
  EXPECT_EQ(g.height, 240);
  EXPECT_EQ(g.images, expected) << "run of " << t1 << " s";
  ASSERT_EQ(g.delays.size(), static_cast<std::size_t>(expected));
  for (const int d : g.delays) EXPECT_EQ(d, 10);
  std::printf("[ measured ] run log of %.3f s -> %d GIF frames (%zu bytes)\n", t1, g.images,
              static_cast<std::size_t>(fs::file_size(work_ / "run.gif")));
}

// --- stick figures -------------------------------------------------------------------------------

// An SVG with the axes in metres; a figure every --interval s (0.25 s over 1 s: 0, 0.25, ...,
// 1.0, five figures; the default 0.1 s: eleven).
TEST_F(AnimateCli, SvgHasTheAxisLabelsAndOneFigurePerInterval) {
  SKIP_WITHOUT_GNUPLOT();
  const std::string swing = Swing();
  const Result r = Run({"animate", swing, "-o", "swing.svg", "--interval", "0.25"});
  ASSERT_EQ(r.exit_code, 0) << r;
  const std::string svg = ReadText(work_ / "swing.svg");
  EXPECT_NE(svg.find("<svg"), std::string::npos);
  EXPECT_NE(svg.find("x (m)"), std::string::npos);
  EXPECT_NE(svg.find("y (m)"), std::string::npos);
  EXPECT_NE(svg.find("swing.csv"), std::string::npos) << "the default title is the log's file name";
  EXPECT_NE(r.out.find(": 5 stick figures"), std::string::npos) << r;
  const Result d = Run({"animate", swing, "-o", "default.svg"});
  ASSERT_EQ(d.exit_code, 0) << d;
  EXPECT_NE(d.out.find(": 11 stick figures"), std::string::npos) << d;
}

// A PNG: the 8-byte signature, and an IHDR of the requested size (big-endian width, height).
TEST_F(AnimateCli, PngIsAPngOfTheRequestedSize) {
  SKIP_WITHOUT_GNUPLOT();
  const std::string log = RunLog();
  const Result r = Run({"animate", log, "-o", "run.png", "--width", "640", "--height", "300"});
  ASSERT_EQ(r.exit_code, 0) << r;
  const std::string png = ReadText(work_ / "run.png");
  ASSERT_GE(png.size(), 24u);
  EXPECT_EQ(png.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
  EXPECT_EQ(png.substr(12, 4), "IHDR");
  const auto be32 = [&](std::size_t k) {
    std::uint32_t v = 0;
    for (std::size_t j = 0; j < 4; ++j) v = (v << 8) | static_cast<unsigned char>(png[k + j]);
    return v;
  };
  EXPECT_EQ(be32(16), 640u);
  EXPECT_EQ(be32(20), 300u);
}

// --- bad input -----------------------------------------------------------------------------------

TEST_F(AnimateCli, MissingLogIsBadInput) {
  ExpectBadInput({"animate", (inputs_ / "nope.csv").string(), "-o", "out.gif"}, {"nope.csv"});
}

TEST_F(AnimateCli, CsvOfNeitherKindIsBadInput) {
  const std::string path = (inputs_ / "table.csv").string();
  WriteText(path, "t,voltage\n0,0\n0.5,1\n");
  ExpectBadInput({"animate", path, "-o", "out.gif"}, {"table.csv", "neither"});
}

TEST_F(AnimateCli, WrongOutputExtensionIsBadInput) {
  ExpectBadInput({"animate", Swing(), "-o", "out.txt"}, {"-o", "out.txt"});
}

TEST_F(AnimateCli, FpsOutOfRangeIsBadInput) {
  ExpectBadInput({"animate", Swing(), "-o", "out.gif", "--fps", "0"}, {"--fps"});
  ExpectBadInput({"animate", Swing(), "-o", "out.gif", "--fps", "100"}, {"--fps"});
}

TEST_F(AnimateCli, ZeroSpeedIsBadInput) {
  ExpectBadInput({"animate", Swing(), "-o", "out.gif", "--speed", "0"}, {"--speed"});
}

// Frame and figure counts are checked before anything is made: a tiny step is refused, not
// turned into an allocation failure.
TEST_F(AnimateCli, TooManyFramesOrFiguresIsBadInput) {
  ExpectBadInput({"animate", Swing(), "-o", "out.gif", "--speed", "1e-9"}, {"--speed", "frames"});
  ExpectBadInput({"animate", Swing(), "-o", "out.png", "--interval", "1e-9"}, {"--interval", "stick figures"});
}

// NaN and infinity are not coordinates.
TEST_F(AnimateCli, NonFiniteNumbersAreBadInput) {
  std::istringstream in(ReadText(Swing()));
  std::string line, out;
  for (int n = 0; std::getline(in, line); ++n) {
    if (n == 3) {  // the third data row (file line 4): theta1, the second cell, becomes nan
      const std::size_t first = line.find(',');
      line = line.substr(0, first + 1) + "nan" + line.substr(line.find(',', first + 1));
    }
    out += line + "\n";
  }
  const std::string path = (inputs_ / "nan.csv").string();
  WriteText(path, out);
  ExpectBadInput({"animate", path, "-o", "out.gif"}, {"nan.csv", "line 4", "finite"});
}

TEST_F(AnimateCli, BarWithOneNumberIsBadInput) {
  ExpectBadInput({"animate", Swing(), "-o", "out.gif", "--bar", "1"}, {"--bar"});
}

// The swing was simulated with 0.5 m links; drawing it with 0.6 m links is refused.
TEST_F(AnimateCli, ModelOfOtherLinkLengthsIsBadInput) {
  ExpectBadInput({"animate", Swing(), "-o", "out.gif", "--model", LongLinksModel()}, {"swing.csv", "--model"});
}

// The same for a run log: its gripper_distance column is the controller's, of 0.5 m links.
TEST_F(AnimateCli, ModelOfOtherLinkLengthsIsBadInputForARunLog) {
  ExpectBadInput({"animate", RunLog(), "-o", "out.gif", "--model", LongLinksModel()}, {"run.csv", "--model"});
}

// Older run logs animate: one written before the y columns (pivot_y, target_y, pivot_y_true)
// as bars at y = 0, the oldest, before the pivot columns (pivot_arm, pivot_x, target_x and their
// truth), from the controller's estimate; each GIF has the full log's frames, and stdout says in
// one line what was assumed.
TEST_F(AnimateCli, OldRunLogsAnimateSayingWhatWasAssumed) {
  SKIP_WITHOUT_GNUPLOT();
  // The log without the named columns, as a brachio of before them wrote it.
  const auto without = [&](const std::vector<std::string>& names, const std::string& file) {
    std::istringstream in(ReadText(RunLog()));
    std::string line, out;
    std::vector<bool> keep;
    while (std::getline(in, line)) {
      std::vector<std::string> cells(1);
      for (const char c : line) {
        if (c == ',') cells.emplace_back();
        else cells.back() += c;
      }
      if (keep.empty()) {
        for (const std::string& name : cells) keep.push_back(std::find(names.begin(), names.end(), name) == names.end());
        EXPECT_EQ(static_cast<std::size_t>(std::count(keep.begin(), keep.end(), false)), names.size());
      }
      EXPECT_EQ(cells.size(), keep.size());
      std::string kept;
      for (std::size_t c = 0; c < cells.size() && c < keep.size(); ++c) {
        if (keep[c]) kept += (kept.empty() ? "" : ",") + cells[c];
      }
      out += kept + "\n";
    }
    const std::string path = (inputs_ / file).string();
    WriteText(path, out);
    return path;
  };
  const Result full = Run({"animate", RunLog(), "-o", "full.gif", "--fps", "10", "--speed", "4"});
  ASSERT_EQ(full.exit_code, 0) << full;
  EXPECT_EQ(full.out.find("assumed"), std::string::npos) << full;
  const int frames = WalkGif(ReadText(work_ / "full.gif")).images;
  ASSERT_GT(frames, 1);
  struct OldLog {
    std::vector<std::string> dropped;
    std::string file, says;
  };
  const std::vector<OldLog> logs = {
      {{"pivot_y", "target_y", "pivot_y_true"}, "no_y.csv", "no pivot_y column"},
      {{"pivot_arm", "pivot_x", "pivot_y", "target_x", "target_y", "pivot_arm_true", "pivot_x_true", "pivot_y_true"},
       "oldest.csv", "no pivot_x column"}};
  for (const OldLog& old : logs) {
    SCOPED_TRACE(old.file);
    const std::string path = without(old.dropped, old.file);
    const Result r = Run({"animate", path, "-o", "old.gif", "--fps", "10", "--speed", "4"});
    ASSERT_EQ(r.exit_code, 0) << r;
    EXPECT_TRUE(r.err.empty()) << r;
    EXPECT_NE(r.out.find(old.file + ": this log has " + old.says), std::string::npos) << r;
    EXPECT_NE(r.out.find("y = 0"), std::string::npos) << r;
    EXPECT_EQ(std::count(r.out.begin(), r.out.end(), '\n'), 2) << "the note and the summary, one line each\n" << r;
    const GifInfo g = WalkGif(ReadText(work_ / "old.gif"));
    ASSERT_TRUE(g.error.empty()) << g.error;
    EXPECT_EQ(g.images, frames);
    fs::remove(work_ / "old.gif");
  }
}

// Sizes are 100 to 4000 pixels (0, the default, means the figure's own).
TEST_F(AnimateCli, SizeOutOfRangeIsBadInput) {
  ExpectBadInput({"animate", Swing(), "-o", "out.gif", "--width", "50"}, {"--width", "100 to 4000"});
  ExpectBadInput({"animate", Swing(), "-o", "out.png", "--height", "5000"}, {"--height", "100 to 4000"});
  ExpectBadInput({"animate", Swing(), "-o", "out.svg", "--width", "-1"}, {"--width"});
}

TEST_F(AnimateCli, MissingOutputDirectoryIsBadInput) {
  ExpectBadInput({"animate", Swing(), "-o", "no/such/dir/out.gif"}, {"-o", "does not exist"});
}

}  // namespace
