#pragma once
// End-to-end runs over the UDP link for the tests: brachio-emulator (BRACHIO_EMULATOR) and
// `brachio run --robot udp://...` (BRACHIO_CLI) as separate processes, each in a fresh temp dir.
//
// Ports: each emulator listens on a port the kernel just handed out for 127.0.0.1:0 (bound,
// read, closed), so parallel ctest runs do not collide; a lost race (bind fails) is retried on
// another port. Every emulator runs with a bounded --idle-exit and is reaped with waitpid (a
// bounded wait, then SIGKILL), so nothing is left running; every process is waited for with a
// deadline.

#include <arpa/inet.h>
#include <fcntl.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#ifndef BRACHIO_EMULATOR
#error "BRACHIO_EMULATOR (the path of brachio-emulator) must be defined"
#endif

namespace {

namespace fs = std::filesystem;
using Args = std::vector<std::string>;
using Clock = std::chrono::steady_clock;

inline double Seconds(Clock::time_point since) { return std::chrono::duration<double>(Clock::now() - since).count(); }

inline std::string ReadText(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

inline sockaddr_in Loopback(std::uint16_t port) {
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(port);
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  return a;
}


struct Exit {
  bool exited = false;    // normal exit (code valid)
  int code = -1;
  int signal = 0;         // killed by this signal (ours on a timeout)
  bool timed_out = false;
  double seconds = 0.0;
};

std::ostream& operator<<(std::ostream& os, const Exit& e) {
  return os << (e.exited ? "exit " + std::to_string(e.code) : "signal " + std::to_string(e.signal))
            << (e.timed_out ? " (timed out, killed)" : "") << " after " << e.seconds << " s";
}

// fork + exec with stdout/stderr to files and stdin from /dev/null, in `cwd`.
pid_t Spawn(const Args& argv, const fs::path& cwd, const fs::path& out, const fs::path& err) {
  std::vector<char*> args;
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  const std::string dir = cwd.string(), out_path = out.string(), err_path = err.string();
  const pid_t pid = ::fork();
  if (pid == 0) {
    if (::chdir(dir.c_str()) != 0) ::_exit(126);
    const int in = ::open("/dev/null", O_RDONLY);
    const int o = ::open(out_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int e = ::open(err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (in < 0 || o < 0 || e < 0) ::_exit(126);
    ::dup2(in, 0);
    ::dup2(o, 1);
    ::dup2(e, 2);
    ::execv(args[0], args.data());
    ::_exit(127);
  }
  return pid;
}

Exit FromWaitStatus(int status) {
  Exit e;
  if (WIFEXITED(status)) {
    e.exited = true;
    e.code = WEXITSTATUS(status);
  } else if (WIFSIGNALED(status)) {
    e.signal = WTERMSIG(status);
  }
  return e;
}

// Waits up to `timeout` s for `pid`; then SIGKILLs and reaps it.
Exit Reap(pid_t pid, double timeout) {
  const auto start = Clock::now();
  int status = 0;
  for (;;) {
    const pid_t r = ::waitpid(pid, &status, WNOHANG);
    if (r == pid) {
      Exit e = FromWaitStatus(status);
      e.seconds = Seconds(start);
      return e;
    }
    if (r < 0) return Exit{};
    if (Seconds(start) > timeout) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  ::kill(pid, SIGKILL);
  ::waitpid(pid, &status, 0);
  Exit e = FromWaitStatus(status);
  e.timed_out = true;
  e.seconds = Seconds(start);
  return e;
}

// A port the kernel hands out for 127.0.0.1:0 right now (bound, read, released).
int FreeUdpPort() {
  const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
  if (fd < 0) return -1;
  sockaddr_in a = Loopback(0);
  socklen_t n = sizeof a;
  int port = -1;
  if (::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0 &&
      ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &n) == 0) {
    port = ntohs(a.sin_port);
  }
  ::close(fd);
  return port;
}

// One brachio-emulator process: started on a free loopback port, waited for until it has bound
// (its stderr banner), reaped on Finish() or, failing that, killed and reaped on destruction.
class Emulator {
 public:
  Emulator(const fs::path& dir, Args args) : dir_(dir), args_(std::move(args)) {}
  ~Emulator() {
    if (pid_ > 0) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, nullptr, 0);
    }
  }
  Emulator(const Emulator&) = delete;
  Emulator& operator=(const Emulator&) = delete;

  bool Start(std::string& why) {
    for (int attempt = 0; attempt < 8; ++attempt) {
      const int port = FreeUdpPort();
      if (port <= 0) continue;
      url_ = "udp://127.0.0.1:" + std::to_string(port);
      Args argv = {BRACHIO_EMULATOR, "--listen", url_};
      argv.insert(argv.end(), args_.begin(), args_.end());
      err_ = dir_ / ("emulator_" + std::to_string(attempt) + ".err");
      pid_ = Spawn(argv, dir_, dir_ / ("emulator_" + std::to_string(attempt) + ".out"), err_);
      if (pid_ <= 0) {
        why = "fork failed";
        return false;
      }
      const auto start = Clock::now();
      while (Seconds(start) < 15.0) {
        if (ReadText(err_).find(" on " + url_) != std::string::npos) return true;  // bound
        int status = 0;
        if (::waitpid(pid_, &status, WNOHANG) == pid_) {
          pid_ = -1;
          why = ReadText(err_);
          break;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(2));
      }
      if (pid_ > 0) {
        why = "the emulator did not come up within 15 s: " + ReadText(err_);
        return false;
      }
      if (why.find("cannot bind") == std::string::npos) return false;  // not a port race
    }
    return false;
  }

  Exit Finish(double timeout) {
    Exit e = Reap(pid_, timeout);
    pid_ = -1;
    return e;
  }
  const std::string& url() const { return url_; }
  pid_t pid() const { return pid_; }
  std::string err() const { return ReadText(err_); }

 private:
  fs::path dir_;
  Args args_;
  std::string url_;
  fs::path err_;
  pid_t pid_ = -1;
};

struct Cli {
  Exit exit;
  std::string out, err, command;
};

std::ostream& operator<<(std::ostream& os, const Cli& r) {
  return os << "$ " << r.command << "\n" << r.exit << "\n--- stdout\n" << r.out.substr(0, 3000) << "\n--- stderr\n"
            << r.err.substr(0, 3000);
}

Cli RunBrachio(const fs::path& dir, const Args& args, double timeout = 60.0) {
  Cli r;
  Args argv = {BRACHIO_CLI};
  argv.insert(argv.end(), args.begin(), args.end());
  for (const auto& a : argv) r.command += a + " ";
  static int counter = 0;
  const std::string tag = std::to_string(counter++);
  const fs::path out = dir / ("brachio_" + tag + ".out"), err = dir / ("brachio_" + tag + ".err");
  const pid_t pid = Spawn(argv, dir, out, err);
  r.exit = pid > 0 ? Reap(pid, timeout) : Exit{};
  r.out = ReadText(out);
  r.err = ReadText(err);
  return r;
}

// The per-tick CSV log of `brachio run`.
struct Log {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;

  int Col(const std::string& name) const {
    const auto it = std::find(header.begin(), header.end(), name);
    return it == header.end() ? -1 : static_cast<int>(it - header.begin());
  }
  const std::string& Cell(std::size_t row, int col) const { return rows[row][static_cast<std::size_t>(col)]; }
  double Num(std::size_t row, int col) const { return std::strtod(Cell(row, col).c_str(), nullptr); }
  // The first row in `phase`, or -1.
  long FirstPhase(const std::string& phase) const {
    const int c = Col("phase");
    for (std::size_t i = 0; i < rows.size(); ++i) {
      if (Cell(i, c) == phase) return static_cast<long>(i);
    }
    return -1;
  }
};

std::vector<std::string> SplitCsv(const std::string& line) {
  std::vector<std::string> cells;
  std::size_t begin = 0;
  for (;;) {
    const std::size_t comma = line.find(',', begin);
    cells.push_back(line.substr(begin, comma == std::string::npos ? std::string::npos : comma - begin));
    if (comma == std::string::npos) return cells;
    begin = comma + 1;
  }
}

bool ReadLog(const fs::path& path, Log& log) {
  std::istringstream in(ReadText(path));
  std::string line;
  if (!std::getline(in, line)) return false;
  log.header = SplitCsv(line);
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    log.rows.push_back(SplitCsv(line));
    if (log.rows.back().size() != log.header.size()) {
      ADD_FAILURE() << path << ": row " << log.rows.size() << " has " << log.rows.back().size() << " cells, header "
                    << log.header.size() << ": " << line;
      return false;
    }
  }
  return true;
}

constexpr double kVoltageLimit = 10.0;  // table1 (the config's model)
constexpr double kPeriod = 0.002;       // 500 Hz
constexpr int kWatchdogTicks = 25;      // 0.05 s

struct UdpRun {
  bool ok = false;  // both processes ran and the outputs parsed
  Cli cli;
  nlohmann::json summary;
  Log log;
  Exit emulator;
  std::string emulator_err;
};

std::ostream& operator<<(std::ostream& os, const UdpRun& r) {
  return os << r.cli << "\n--- emulator: " << r.emulator << "\n" << r.emulator_err.substr(0, 2000);
}

class UdpLink : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    shared_ = fs::temp_directory_path() / ("brachio_udp_shared_" + std::to_string(::getpid()));
    fs::remove_all(shared_);
    fs::create_directories(shared_);
    const Cli l = RunBrachio(shared_, {"design", "ladder", "--spacing", "0.6", "-o", "l.yaml"});
    ladder_ok_ = l.exit.exited && l.exit.code == 0 && fs::exists(shared_ / "l.yaml");
    if (!ladder_ok_) std::cerr << l << "\n";
  }
  static void TearDownTestSuite() {
    std::error_code ignored;
    fs::remove_all(shared_, ignored);
  }
  void SetUp() override {
    ASSERT_TRUE(ladder_ok_) << "brachio design ladder failed";
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    work_ = fs::temp_directory_path() /
            (std::string("brachio_udp_") + info->name() + "_" + std::to_string(::getpid()));
    fs::remove_all(work_);
    fs::create_directories(work_);
  }
  void TearDown() override {
    if (HasFailure()) {
      std::cerr << "(work dir kept: " << work_ << ")\n";
      return;
    }
    std::error_code ignored;
    fs::remove_all(work_, ignored);
  }
  static std::string Ladder() { return (shared_ / "l.yaml").string(); }

  // One task over UDP: an emulator (lock-step unless `realtime`) with `faults`, and `brachio
  // run` against it, both with `seed` and `rungs` and the config `config` (default: the shared
  // 0.6 m ladder); the emulator is reaped before returning.
  UdpRun RunUdp(const std::string& faults, std::uint64_t seed, int rungs, const Args& extra,
                const std::string& log_name, bool realtime = false, double idle_exit = 1.5,
                const Args& emulator_extra = {}, double connect_delay = 0.0, const std::string& config = "") {
    UdpRun run;
    const std::string cfg = config.empty() ? Ladder() : config;
    Args emulator_args = {"--config", cfg, "--seed", std::to_string(seed), "--rungs", std::to_string(rungs),
                          "--idle-exit", std::to_string(idle_exit)};
    emulator_args.insert(emulator_args.end(), emulator_extra.begin(), emulator_extra.end());
    if (!realtime) emulator_args.push_back("--lockstep");
    if (!faults.empty()) {
      emulator_args.push_back("--faults");
      emulator_args.push_back(faults);
    }
    Emulator emulator(work_, emulator_args);
    std::string why;
    if (!emulator.Start(why)) {
      ADD_FAILURE() << "the emulator did not start: " << why;
      return run;
    }
    // A controller that connects late (in real time the emulator's robot runs from its start).
    if (connect_delay > 0.0) std::this_thread::sleep_for(std::chrono::duration<double>(connect_delay));
    Args args = {"run", cfg, "--robot", emulator.url(), "--seed", std::to_string(seed), "--rungs",
                 std::to_string(rungs), "--json", "--log", log_name, "--max-time", "20"};
    args.insert(args.end(), extra.begin(), extra.end());
    run.cli = RunBrachio(work_, args);
    // The controller has gone quiet: the emulator exits after its idle time.
    run.emulator = emulator.Finish(idle_exit + 10.0);
    run.emulator_err = emulator.err();
    try {
      run.summary = nlohmann::json::parse(run.cli.out);
    } catch (const std::exception& e) {
      ADD_FAILURE() << "stdout is not JSON: " << e.what() << "\n" << run;
      return run;
    }
    if (!ReadLog(work_ / log_name, run.log)) {
      ADD_FAILURE() << "no readable log " << log_name << "\n" << run;
      return run;
    }
    run.ok = true;
    return run;
  }

  // What every run must satisfy, faults or not: both processes ended on their own, normally
  // (no signal, no timeout), the controller with 0 (completed) or 1 (stopped) and the emulator
  // with 0; the outcome is completed or safe_stop; one log row per tick; every commanded
  // voltage is finite and within the limit, and zero from the safe stop on.
  void ExpectCleanEnd(const UdpRun& r) {
    ASSERT_TRUE(r.ok) << r;
    EXPECT_TRUE(r.cli.exit.exited && !r.cli.exit.timed_out) << r;
    EXPECT_TRUE(r.cli.exit.code == 0 || r.cli.exit.code == 1) << r;
    EXPECT_TRUE(r.emulator.exited && !r.emulator.timed_out) << r;
    EXPECT_EQ(r.emulator.code, 0) << r;
    const std::string outcome = r.summary.value("outcome", "");
    EXPECT_TRUE(outcome == "completed" || outcome == "safe_stop") << r;
    EXPECT_EQ(r.cli.exit.code, outcome == "completed" ? 0 : 1) << r;
    EXPECT_EQ(r.summary.value("fallen", true), false) << r;
    EXPECT_LE(r.summary.value("peak_voltage", 99.0), kVoltageLimit) << r;
    EXPECT_EQ(static_cast<long>(r.log.rows.size()), r.summary.value("ticks", -1L)) << r;
    const int cv = r.log.Col("voltage"), cp = r.log.Col("phase"), ct = r.log.Col("t");
    ASSERT_GE(cv, 0);
    ASSERT_GE(cp, 0);
    ASSERT_GE(ct, 0);
    long bad = 0, nonzero_after_stop = 0, bad_dt = 0;
    bool stopped = false;
    for (std::size_t i = 0; i < r.log.rows.size(); ++i) {
      const double v = r.log.Num(i, cv);
      if (!std::isfinite(v) || std::abs(v) > kVoltageLimit) {
        if (++bad <= 5) ADD_FAILURE() << "row " << i << ": voltage '" << r.log.Cell(i, cv) << "'";
      }
      stopped = stopped || r.log.Cell(i, cp) == "safe_stop";
      if (stopped && v != 0.0) ++nonzero_after_stop;
      if (std::abs(r.log.Num(i, ct) - kPeriod * static_cast<double>(i)) > 1e-9) ++bad_dt;
    }
    EXPECT_EQ(bad, 0);
    EXPECT_EQ(nonzero_after_stop, 0);
    EXPECT_EQ(bad_dt, 0);
    const std::string last = r.log.Cell(r.log.rows.size() - 1, cp);
    EXPECT_EQ(last, outcome == "completed" ? "done" : "safe_stop") << r;
  }

  static inline fs::path shared_;
  static inline bool ladder_ok_ = false;
  fs::path work_;
};

}  // namespace
