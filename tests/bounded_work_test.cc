// Bounded work and safe stops (study/distributed.h, study/results_file.h, study/verify.h and the
// verify, map and study commands): items run in bounded memory and are used in index order
// whatever order they finish in; a stop flag ends the handing out, the items in flight are
// kept and a second run resumes to the uninterrupted result; `verify --samples 10000000`
// streams its first results within seconds under 100 MB; SIGTERM, SIGHUP and SIGINT stop
// verify, map and study with exit status 1, whole records and a resumable results file.

#include <gtest/gtest.h>

#include <fmt/format.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <fcntl.h>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "brachio/common/error.h"
#include "brachio/study/results_file.h"
#include "brachio/study/verify.h"
#include "cli_harness.h"

extern char** environ;

namespace {

namespace fs = std::filesystem;
using brachio::study::ResultsSpec;
using brachio::study::RunResumable;
using brachio::study::WorkHooks;
using brachio::testing::Args;
using brachio::testing::ReadText;
using brachio::testing::WriteText;

const std::string kPaperFile = std::string(BRACHIO_SOURCE_DIR) + "/problems/uncertainty-paper.yaml";

long Lines(const std::string& text) { return static_cast<long>(std::count(text.begin(), text.end(), '\n')); }

// Every line of a results file after its header is whole: "<position> <text>" and a newline.
void ExpectWholeRecords(const std::string& text, long count) {
  ASSERT_FALSE(text.empty());
  EXPECT_EQ(text.back(), '\n') << "the file ends mid-line";
  std::size_t at = text.find('\n') + 1;
  for (std::size_t end = text.find('\n', at); end != std::string::npos; at = end + 1, end = text.find('\n', at)) {
    const std::string line = text.substr(at, end - at);
    char* rest = nullptr;
    const long position = std::strtol(line.c_str(), &rest, 10);
    ASSERT_TRUE(rest != line.c_str() && *rest == ' ' && position >= 0 && position < count) << line;
  }
}

class Items : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* test = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() / fmt::format("bounded_work_test_{}_{}", test->name(), ::getpid());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    spec_.path = (dir_ / "results.txt").string();
    spec_.header = "# brachio test results 89ab";
    spec_.inputs = "the inputs";
  }
  void TearDown() override { fs::remove_all(dir_); }

  fs::path dir_;
  ResultsSpec spec_;
};

// Items that finish out of order (later indices sooner) on 4 threads are used in index order,
// each once, and are appended to the file as they finish.
TEST_F(Items, UsedInIndexOrderWhateverOrderTheyFinishIn) {
  std::vector<long> used;
  const auto end = RunResumable(
      40, 4, spec_,
      [](long i) {
        std::this_thread::sleep_for(std::chrono::milliseconds(i % 4 == 0 ? 8 : 1));
        return fmt::format("item {}", i);
      },
      [&](long i, const std::string& text) {
        EXPECT_EQ(text, fmt::format("item {}", i));
        used.push_back(i);
      });
  ASSERT_TRUE(end.here);
  EXPECT_EQ(end.run, 40);
  ASSERT_EQ(used.size(), 40u);
  for (long i = 0; i < 40; ++i) EXPECT_EQ(used[static_cast<std::size_t>(i)], i);
  const std::string file = ReadText(spec_.path);
  EXPECT_EQ(Lines(file), 41);
  ExpectWholeRecords(file, 40);
}

// A stop asked part-way: no item is handed out after it, the items in flight are appended
// whole, the run says what stopped it; started again, the rest runs and every item is used once,
// in order, as in a run never stopped.
TEST_F(Items, AStoppedRunKeepsWhatFinishedAndResumes) {
  std::atomic<int> stop{0};
  std::atomic<long> ran{0};
  bool stop_at_25 = true;
  WorkHooks hooks;
  hooks.stop = &stop;
  const auto run = [&](long i) {
    if (++ran == 25 && stop_at_25) stop = SIGTERM;
    return fmt::format("item {}", i * 3);
  };
  std::vector<long> used;
  const auto first = RunResumable(
      200, 2, spec_, run, [&](long i, const std::string&) { used.push_back(i); }, {}, hooks);
  EXPECT_EQ(first.stopped_by, SIGTERM);
  EXPECT_GE(first.run, 25);
  EXPECT_LE(first.run, 26);  // the other thread's item in flight at most
  EXPECT_LE(static_cast<long>(used.size()), first.run);
  const std::string partial = ReadText(spec_.path);
  EXPECT_EQ(Lines(partial), 1 + first.run);
  ExpectWholeRecords(partial, 200);

  stop = 0;
  stop_at_25 = false;
  used.clear();
  std::map<long, std::string> texts;
  const auto second = RunResumable(
      200, 2, spec_, run,
      [&](long i, const std::string& text) {
        used.push_back(i);
        texts[i] = text;
      },
      {}, hooks);
  EXPECT_FALSE(second.stopped());
  EXPECT_EQ(second.resumed, first.run);
  EXPECT_EQ(second.run, 200 - first.run);
  ASSERT_EQ(used.size(), 200u);
  for (long i = 0; i < 200; ++i) {
    EXPECT_EQ(used[static_cast<std::size_t>(i)], i);
    EXPECT_EQ(texts[i], fmt::format("item {}", i * 3));
  }
  EXPECT_EQ(Lines(ReadText(spec_.path)), 201);
}

// A stop asked before the work: nothing runs, and the run says so.
TEST_F(Items, AStopBeforeTheWorkRunsNothing) {
  std::atomic<int> stop{SIGHUP};
  WorkHooks hooks;
  hooks.stop = &stop;
  long ran = 0;
  const auto end = RunResumable(
      10, 2, spec_, [&](long) { return std::string(std::to_string(++ran)); }, [](long, const std::string&) {}, {}, hooks);
  EXPECT_EQ(end.stopped_by, SIGHUP);
  EXPECT_EQ(end.run, 0);
  EXPECT_EQ(ran, 0);
}

// A collector that is done (its results file failed) ends the handing out at once: the items in
// flight on the other thread finish and are collected, no more start, and the run says the
// collector ended it (not a stop signal).
TEST_F(Items, ACollectorThatIsDoneEndsTheHandingOut) {
  std::atomic<long> ran{0};
  long collected = 0;
  WorkHooks hooks;
  hooks.collector_done = [&] { return collected >= 10; };
  const auto end = brachio::study::RunItems(
      200, {}, 2,
      [&](long i) {
        ++ran;
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
        return std::to_string(i);
      },
      [&](long, const std::string&) { ++collected; }, {}, hooks);
  EXPECT_TRUE(end.collector_ended);
  EXPECT_FALSE(end.stopped());
  EXPECT_GE(end.run, 10);
  EXPECT_LE(end.run, 10 + 2);  // the items in flight on the two threads at most
  EXPECT_EQ(ran.load(), end.run);
  EXPECT_EQ(collected, end.run);
}

// An item that throws stops the handing out; the error reaches the caller (no crash), the
// items that finished are in the file.
TEST_F(Items, AnItemsErrorReachesTheCaller) {
  try {
    RunResumable(
        100, 2, spec_,
        [](long i) {
          if (i == 30) throw brachio::InputError("u.yaml", "plant.c2", "cannot be drawn");
          return std::string("ok");
        },
        [](long, const std::string&) {});
    ADD_FAILURE() << "the item's error was lost";
  } catch (const brachio::InputError& e) {
    EXPECT_EQ(e.field(), "plant.c2");
  }
  const std::string file = ReadText(spec_.path);
  ExpectWholeRecords(file, 100);
  EXPECT_GE(Lines(file), 1 + 29);
  EXPECT_LT(Lines(file), 1 + 100);
}

// The estimate is made once, on the first items, with the items left.
TEST_F(Items, TheEstimateIsMadeOnceOnTheFirstItems) {
  std::vector<brachio::study::WorkEstimate> estimates;
  WorkHooks hooks;
  hooks.estimate = [&](const brachio::study::WorkEstimate& e) { estimates.push_back(e); };
  RunResumable(
      300, 2, ResultsSpec{},
      [](long) {
        std::this_thread::sleep_for(std::chrono::microseconds(200));
        return std::string("x");
      },
      [](long, const std::string&) {}, {}, hooks);
  ASSERT_EQ(estimates.size(), 1u);
  EXPECT_EQ(estimates[0].total, 300);
  EXPECT_EQ(estimates[0].measured, 30);  // a tenth of the work, below 64
  EXPECT_EQ(estimates[0].left, 270);
  EXPECT_EQ(estimates[0].threads, 2);
  // 200 µs an item on 2 threads: at least 100 µs of wall time per item.
  EXPECT_GE(estimates[0].SecondsPerItem(), 100e-6);
  EXPECT_NEAR(estimates[0].SecondsLeft(), 270 * estimates[0].SecondsPerItem(), 1e-12);
}

// The percentiles: every sample up to kPercentileSamples (exact), a subsample by index above,
// the same whatever order the samples come in, within sampling error of the exact ones.
TEST(PercentileSketch, ExactUpToItsSizeAndOrderFreeAbove) {
  brachio::study::PercentileSketch small;
  for (int i = 0; i < 101; ++i) small.Add(static_cast<std::uint64_t>(i), static_cast<double>(100 - i));
  EXPECT_EQ(small.kept(), 101);
  EXPECT_DOUBLE_EQ(small.Get().p50, 50.0);
  EXPECT_DOUBLE_EQ(small.Get().p95, 95.0);
  EXPECT_DOUBLE_EQ(small.Get().max, 100.0);

  constexpr int n = 300000;
  std::vector<int> order(n);
  for (int i = 0; i < n; ++i) order[static_cast<std::size_t>(i)] = i;
  const auto value = [](int i) { return std::sqrt(static_cast<double>(i) / n); };  // p of value v: v²
  brachio::study::PercentileSketch in_order, shuffled;
  for (const int i : order) in_order.Add(static_cast<std::uint64_t>(i), value(i));
  std::shuffle(order.begin(), order.end(), std::mt19937(7));
  for (const int i : order) shuffled.Add(static_cast<std::uint64_t>(i), value(i));
  EXPECT_EQ(in_order.kept(), static_cast<long>(brachio::study::kPercentileSamples));
  EXPECT_EQ(in_order.Get().p50, shuffled.Get().p50);
  EXPECT_EQ(in_order.Get().p95, shuffled.Get().p95);
  EXPECT_EQ(in_order.Get().max, value(n - 1));
  // Quantile q of a subsample of 65536: its standard error in probability is sqrt(q(1−q)/65536)
  // (0.0020 at the median): within 4 of them.
  EXPECT_NEAR(in_order.Get().p50, std::sqrt(0.5), 4 * 0.0020 / (2 * std::sqrt(0.5)));
  EXPECT_NEAR(in_order.Get().p95, std::sqrt(0.95), 4 * 0.00085 / (2 * std::sqrt(0.95)));
}

// A child process of the command line, started without waiting for it.
class Child {
 public:
  Child(const fs::path& dir, const fs::path& capture, const Args& args, const std::string& program = BRACHIO_CLI) {
    std::vector<std::string> words = {program};
    words.insert(words.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (std::string& w : words) argv.push_back(w.data());
    argv.push_back(nullptr);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, 1, (capture / "stdout").c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_addopen(&actions, 2, (capture / "stderr").c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const fs::path here = fs::current_path();
    fs::current_path(dir);  // the child starts in `dir`
    const int failed = posix_spawnp(&pid_, program.c_str(), &actions, nullptr, argv.data(), environ);
    fs::current_path(here);
    posix_spawn_file_actions_destroy(&actions);
    if (failed != 0) pid_ = -1;
  }
  ~Child() {
    if (pid_ > 0 && !waited_) {
      ::kill(pid_, SIGKILL);
      Wait();
    }
  }
  pid_t pid() const { return pid_; }
  // The peak resident memory so far, kB (VmHWM), -1 when unknown.
  long PeakKb() const {
    std::ifstream in(fmt::format("/proc/{}/status", pid_));
    for (std::string line; std::getline(in, line);) {
      if (line.rfind("VmHWM:", 0) == 0) return std::strtol(line.c_str() + 6, nullptr, 10);
    }
    return -1;
  }
  // Waits for the child; its exit status (−signal when a signal ended it).
  int Wait() {
    int status = 0;
    ::waitpid(pid_, &status, 0);
    waited_ = true;
    return WIFEXITED(status) ? WEXITSTATUS(status) : -WTERMSIG(status);
  }

 private:
  pid_t pid_ = -1;
  bool waited_ = false;
};

class BoundedCli : public brachio::testing::CliTest {
 protected:
  void SetUp() override {
    CliTest::SetUp();
    ASSERT_EQ(Run({"design", "ladder", "--spacing", "0.6", "-o", "ladder.yaml"}).exit_code, 0);
  }
  // Waits (up to `seconds`) until `path` holds at least `lines` lines.
  bool WaitForLines(const fs::path& path, long lines, double seconds) {
    const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    while (std::chrono::steady_clock::now() < until) {
      if (Lines(ReadText(path)) >= lines) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return false;
  }
};

// `verify --samples 10000000`: its first results are in the results file within seconds, its
// estimate is on stderr, its peak memory stays under 100 MB; SIGTERM then stops it with exit
// status 1, whole records and the line that says how to resume.
TEST_F(BoundedCli, TenMillionSamplesStreamInBoundedMemoryAndStopOnSigterm) {
  Child child(work_, capture_,
              {"verify", "ladder.yaml", "--uncertainty", kPaperFile, "--samples", "10000000", "-j", "2", "--results", "r.txt",
               "-o", "samples.csv", "--json"});
  ASSERT_GT(child.pid(), 0);
  const auto start = std::chrono::steady_clock::now();
  ASSERT_TRUE(WaitForLines(work_ / "r.txt", 1 + 200, 30.0)) << "no results streamed within 30 s";
  const double first = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  ASSERT_TRUE(WaitForLines(capture_ / "stderr", 1, 10.0)) << ReadText(capture_ / "stderr");
  std::this_thread::sleep_for(std::chrono::seconds(2));
  const long peak_kb = child.PeakKb();
  ASSERT_EQ(::kill(child.pid(), SIGTERM), 0);
  const int status = child.Wait();
  std::cout << fmt::format("[measured] 200 results after {:.2f} s; peak resident memory {:.1f} MB\n", first,
                           static_cast<double>(peak_kb) / 1024.0);
  EXPECT_GT(peak_kb, 0);
  EXPECT_LT(peak_kb, 100 * 1024) << "VmHWM " << peak_kb << " kB";
  EXPECT_EQ(status, 1);
  const std::string file = ReadText(work_ / "r.txt");
  ExpectWholeRecords(file, 10000000);
  const std::string err = ReadText(capture_ / "stderr");
  EXPECT_NE(err.find("verify: 10000000 samples; about "), std::string::npos) << err;
  EXPECT_NE(err.find(fmt::format("stopped by SIGTERM: {} of 10000000 samples stored in r.txt; run the same command "
                                 "again to resume",
                                 Lines(file) - 1)),
            std::string::npos)
      << err;
  EXPECT_TRUE(ReadText(capture_ / "stdout").empty()) << "a stopped run prints no result";
  EXPECT_FALSE(fs::exists(work_ / "samples.csv")) << "a stopped run writes no samples CSV";
  for (const auto& name : WorkFiles()) EXPECT_EQ(name.find(".tmp-"), std::string::npos) << name;
}

// Stopped by SIGTERM part-way (exit 1, whole records) and started again, `verify` ends with the
// statistics and the samples CSV of an uninterrupted run.
TEST_F(BoundedCli, VerifyStoppedBySigtermResumesToTheUninterruptedResult) {
  const Args base = {"verify", "ladder.yaml", "--uncertainty", kPaperFile, "--samples", "400", "-j", "2", "--json"};
  Args whole = base;
  for (const char* a : {"-o", "whole.csv"}) whole.push_back(a);
  const auto uninterrupted = Run(whole);
  ASSERT_EQ(uninterrupted.exit_code, 0) << uninterrupted;
  Args resumable = base;
  for (const char* a : {"--results", "r.txt", "-o", "resumed.csv"}) resumable.push_back(a);
  Child child(work_, capture_, resumable);
  ASSERT_TRUE(WaitForLines(work_ / "r.txt", 1 + 20, 30.0));
  ASSERT_EQ(::kill(child.pid(), SIGTERM), 0);
  const int status = child.Wait();
  const std::string partial = ReadText(work_ / "r.txt");
  if (Lines(partial) - 1 == 400) GTEST_SKIP() << "the run finished before the signal: a machine this fast proves nothing here";
  EXPECT_EQ(status, 1) << ReadText(capture_ / "stderr");
  ExpectWholeRecords(partial, 400);
  EXPECT_NE(ReadText(capture_ / "stderr").find(fmt::format("stopped by SIGTERM: {} of 400 samples stored in r.txt",
                                                           Lines(partial) - 1)),
            std::string::npos);
  const auto finished = Run(resumable);
  ASSERT_EQ(finished.exit_code, 0) << finished;
  const auto a = nlohmann::json::parse(uninterrupted.out), b = nlohmann::json::parse(finished.out);
  EXPECT_EQ(b["resumed"], Lines(partial) - 1);
  for (const char* key : {"samples", "successes", "success_probability", "ci_low", "ci_high", "failures", "worst_miss",
                          "peak_voltage", "peak_elbow_speed", "percentiles_of"}) {
    EXPECT_EQ(a[key], b[key]) << key;
  }
  EXPECT_EQ(ReadText(work_ / "resumed.csv"), ReadText(work_ / "whole.csv"));
}

// `map swingup` stopped by SIGHUP: exit 1, whole records, no map written; started again it
// writes the uninterrupted map byte for byte.
TEST_F(BoundedCli, MapStoppedBySighupResumesToTheUninterruptedMap) {
  const Args map = {"map", "swingup", "--spacing", "0.6", "--model", "swingup-tuned", "--ke", "0.01:1.5:60",
                    "--energy-ratio", "0.9:1.3:40", "-j", "1"};
  Args whole = map;
  for (const char* a : {"-o", "whole.csv"}) whole.push_back(a);
  ASSERT_EQ(Run(whole).exit_code, 0);
  Args resumable = map;
  for (const char* a : {"--results", "r.txt", "-o", "resumed.csv"}) resumable.push_back(a);
  Child child(work_, capture_, resumable);
  ASSERT_TRUE(WaitForLines(work_ / "r.txt", 1 + 20, 30.0));
  ASSERT_EQ(::kill(child.pid(), SIGHUP), 0);
  const int status = child.Wait();
  const std::string partial = ReadText(work_ / "r.txt");
  if (Lines(partial) - 1 == 2400) GTEST_SKIP() << "the map finished before the signal";
  EXPECT_EQ(status, 1) << ReadText(capture_ / "stderr");
  ExpectWholeRecords(partial, 2400);
  EXPECT_FALSE(fs::exists(work_ / "resumed.csv"));
  EXPECT_NE(ReadText(capture_ / "stderr").find(fmt::format("stopped by SIGHUP: {} of 2400 rollouts stored in r.txt",
                                                           Lines(partial) - 1)),
            std::string::npos)
      << ReadText(capture_ / "stderr");
  const auto finished = Run(resumable);
  ASSERT_EQ(finished.exit_code, 0) << finished;
  EXPECT_EQ(ReadText(work_ / "resumed.csv"), ReadText(work_ / "whole.csv"));
}

// `study` stopped by SIGINT: exit 1, its results file whole, no table, figure or manifest;
// started again it writes the uninterrupted table byte for byte.
TEST_F(BoundedCli, StudyStoppedBySigintResumesToTheUninterruptedTable) {
  WriteText(work_ / "s.yaml",
            "study: small-robustness\ncommand: verify\nparameters:\n"
            "  configs:\n    - {name: nominal-ladder, file: ladder.yaml, start: ceiling}\n"
            "  c2_error: [0 %, 30 %]\n  mass_error: [5 %, 10 %]\n  samples: 150\n  threads: 1\n"
            "outputs: {table: robustness.csv}\n");
  ASSERT_EQ(Run({"study", "s.yaml", "-o", "whole", "-j", "2"}).exit_code, 0);
  Child child(work_, capture_, {"study", "s.yaml", "-o", "out", "-j", "2"});
  ASSERT_TRUE(WaitForLines(work_ / "out/results.txt", 1 + 20, 30.0));
  ASSERT_EQ(::kill(child.pid(), SIGINT), 0);
  const int status = child.Wait();
  const std::string partial = ReadText(work_ / "out/results.txt");
  if (Lines(partial) - 1 == 600) GTEST_SKIP() << "the study finished before the signal";
  EXPECT_EQ(status, 1) << ReadText(capture_ / "stderr");
  ExpectWholeRecords(partial, 600);
  EXPECT_FALSE(fs::exists(work_ / "out/robustness.csv"));
  EXPECT_FALSE(fs::exists(work_ / "out/manifest.json"));
  EXPECT_NE(ReadText(capture_ / "stderr").find(fmt::format("stopped by SIGINT: {} of 600 work items stored in "
                                                           "out/results.txt; run the same command again to resume",
                                                           Lines(partial) - 1)),
            std::string::npos)
      << ReadText(capture_ / "stderr");
  const auto finished = Run({"study", "s.yaml", "-o", "out", "-j", "2"});
  ASSERT_EQ(finished.exit_code, 0) << finished;
  EXPECT_EQ(ReadText(work_ / "out/robustness.csv"), ReadText(work_ / "whole/robustness.csv"));
  EXPECT_EQ(nlohmann::json::parse(ReadText(work_ / "out/manifest.json"))["resumed"], Lines(partial) - 1);
}

// Under `mpirun -np 2`, SIGTERM to mpirun stops every rank: rank 0 hands out no more chunks,
// the job exits 1 with whole records, and one process resumes it to the uninterrupted result.
TEST_F(BoundedCli, TwoMpiRanksStopOnSigtermAndResume) {
  ::setenv("OMPI_ALLOW_RUN_AS_ROOT", "1", 1);
  ::setenv("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1", 1);
  const Args verify = {"verify", "ladder.yaml", "--uncertainty", kPaperFile, "--samples", "3000", "-j", "1", "--json"};
  Args resumable = verify;
  for (const char* a : {"--results", "r.txt"}) resumable.push_back(a);
  Args mpi = {"--oversubscribe", "-np", "2", BRACHIO_CLI};
  mpi.insert(mpi.end(), resumable.begin(), resumable.end());
  Child child(work_, capture_, mpi, "mpirun");
  ASSERT_GT(child.pid(), 0);
  ASSERT_TRUE(WaitForLines(work_ / "r.txt", 1 + 100, 60.0)) << ReadText(capture_ / "stderr");
  ASSERT_EQ(::kill(child.pid(), SIGTERM), 0);
  const int status = child.Wait();
  const std::string partial = ReadText(work_ / "r.txt");
  if (Lines(partial) - 1 == 3000) GTEST_SKIP() << "the job finished before the signal";
  EXPECT_EQ(status, 1) << ReadText(capture_ / "stderr");
  ExpectWholeRecords(partial, 3000);
  EXPECT_NE(ReadText(capture_ / "stderr").find(fmt::format("stopped by SIGTERM: {} of 3000 samples stored in r.txt",
                                                           Lines(partial) - 1)),
            std::string::npos)
      << ReadText(capture_ / "stderr");
  const auto finished = Run(resumable);
  ASSERT_EQ(finished.exit_code, 0) << finished;
  const auto uninterrupted = Run(verify);
  ASSERT_EQ(uninterrupted.exit_code, 0) << uninterrupted;
  const auto a = nlohmann::json::parse(uninterrupted.out), b = nlohmann::json::parse(finished.out);
  EXPECT_EQ(b["resumed"], Lines(partial) - 1);
  for (const char* key : {"successes", "failures", "worst_miss", "peak_voltage", "peak_elbow_speed"}) {
    EXPECT_EQ(a[key], b[key]) << key;
  }
}

// Under `mpirun -np 2`, a results file at rank 0's file size limit stops every rank at once:
// rank 1 is sent no more chunks and ends (the job does not hang), the job exits 2 saying how
// many results the file holds, whole lines; one process with room resumes from them to the
// uninterrupted statistics.
TEST_F(BoundedCli, TwoMpiRanksStopWhenTheResultsFileFillsAndResume) {
  ::setenv("OMPI_ALLOW_RUN_AS_ROOT", "1", 1);
  ::setenv("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1", 1);
  const Args verify = {"verify", "ladder.yaml", "--uncertainty", kPaperFile, "--samples", "400", "-j", "1", "--json"};
  // The limit on rank 0 alone (Open MPI's own files elsewhere need room), over TCP between the
  // ranks (the shared-memory transport's backing file would be cut by the limit too).
  std::string rank = "trap '' XFSZ; [ \"$OMPI_COMM_WORLD_RANK\" = 0 ] && ulimit -f 4; exec " + brachio::testing::Quote(BRACHIO_CLI);
  for (const auto& a : verify) rank += " " + brachio::testing::Quote(a);
  rank += " --results r.txt";
  const auto r = brachio::testing::RunProgram("mpirun", work_, capture_,
                                              {"--oversubscribe", "--mca", "btl", "self,tcp", "-np", "2", "bash", "-c", rank});
  EXPECT_FALSE(r.signaled) << r;
  EXPECT_EQ(r.exit_code, 2) << r;
  const std::string partial = ReadText(work_ / "r.txt");
  const long stored = Lines(partial) - 1;
  ASSERT_GT(stored, 0) << r;
  ASSERT_LT(stored, 60) << r;
  ExpectWholeRecords(partial, 400);
  EXPECT_NE(r.err.find(fmt::format("error: r.txt: the file size limit was reached: {} of 400 results are stored in it; "
                                   "run again with room to resume from them",
                                   stored)),
            std::string::npos)
      << r;
  Args resumable = verify;
  for (const char* a : {"--results", "r.txt"}) resumable.push_back(a);
  const auto finished = Run(resumable);
  ASSERT_EQ(finished.exit_code, 0) << finished;
  const auto uninterrupted = Run(verify);
  ASSERT_EQ(uninterrupted.exit_code, 0) << uninterrupted;
  const auto a = nlohmann::json::parse(uninterrupted.out), b = nlohmann::json::parse(finished.out);
  EXPECT_EQ(b["resumed"], stored);
  for (const char* key : {"successes", "failures", "worst_miss", "peak_voltage", "peak_elbow_speed"}) {
    EXPECT_EQ(a[key], b[key]) << key;
  }
}

// `design ladder --robust` verifies each candidate on the samples; sent SIGTERM while it
// works, it stops: exit 1, the line naming the signal, and no config written.
TEST_F(BoundedCli, RobustDesignStoppedBySigtermWritesNothing) {
  Child child(work_, capture_,
              {"design", "ladder", "--spacing", "0.6", "--robust", kPaperFile, "--robust-samples", "200", "-j", "1", "-o",
               "c.yaml"});
  ASSERT_GT(child.pid(), 0);
  std::this_thread::sleep_for(std::chrono::milliseconds(800));  // under way: the nominal design's samples
  ASSERT_EQ(::kill(child.pid(), SIGTERM), 0);
  const auto signalled = std::chrono::steady_clock::now();
  const int status = child.Wait();
  const double after = std::chrono::duration<double>(std::chrono::steady_clock::now() - signalled).count();
  if (status == 0 && fs::exists(work_ / "c.yaml")) GTEST_SKIP() << "the design finished before the signal";
  std::cout << fmt::format("[measured] robust design ended {:.2f} s after SIGTERM\n", after);
  const std::string err = ReadText(capture_ / "stderr");
  EXPECT_EQ(status, 1) << err;
  EXPECT_NE(err.find("brachio design ladder --robust: stopped by SIGTERM before the search ended; no config written\n"),
            std::string::npos)
      << err;
  EXPECT_LT(after, 10.0) << "the samples in flight finish, no more candidates start";
  EXPECT_FALSE(fs::exists(work_ / "c.yaml")) << "a stopped design writes no config";
  for (const auto& name : WorkFiles()) EXPECT_EQ(name.find(".tmp-"), std::string::npos) << name;
}

}  // namespace
