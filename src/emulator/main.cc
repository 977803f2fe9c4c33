// brachio-emulator: a SimulatedRobot served behind the UDP wire protocol (docs/protocol.md).
//
//   brachio-emulator --listen udp://127.0.0.1:PORT --config CONFIG.yaml [--start ceiling|hanging]
//       [--rungs N] [--model MODEL] [--seed S] [--lockstep] [--faults SPEC] [--idle-exit SECONDS]
//
// The task geometry (bars) comes from the config, the start and the rungs, as for
// `brachio run --robot sim`, so that the same seed gives the same robot. --lockstep advances
// one tick per command datagram and answers it (deterministic); otherwise the robot runs on
// the wall clock at the control rate, applies the newest command each tick, sends a reading
// each tick, and zeroes its drive when commands stop for the config's watchdog time (its own
// watchdog). --faults takes comma-separated items: drop=P, dup=P, reorder=P, corrupt=P
// (fractions of replies), stall=MS@T (no replies for MS milliseconds of robot time from T s),
// freeze@T (sensor values frozen from T), nan@T (a NaN gyro rate from T). T counts from the first
// command, so a fault falls at the same point of the task however long the controller took to
// connect (in real time the robot's clock runs from the emulator's start). Faults are seeded.
#include <arpa/inet.h>
#include <fmt/format.h>
#include <poll.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <limits>
#include <optional>
#include <random>
#include <string_view>
#include <thread>

#include "brachio/common/error.h"
#include "brachio/common/exit_status.h"
#include "brachio/common/stop_signals.h"
#include "brachio/io/atomic_file.h"
#include "brachio/config/controller_config.h"
#include "brachio/model/model_io.h"
#include "brachio/runtime/protocol.h"
#include "brachio/runtime/realtime.h"
#include "brachio/runtime/simulated_robot.h"
#include "brachio/runtime/start_pose.h"
#include "brachio/runtime/supervisor.h"
#include "brachio/runtime/udp_link.h"
#include "cli/cli_util.h"

namespace {

using namespace brachio;

struct Faults {
  double drop = 0.0, dup = 0.0, reorder = 0.0, corrupt = 0.0;
  double stall_ms = 0.0, stall_at = -1.0;
  double freeze_at = -1.0, nan_at = -1.0;
};

Faults ParseFaults(const std::string& spec) {
  Faults f;
  if (spec.empty()) return f;
  std::size_t begin = 0;
  while (begin <= spec.size()) {
    const std::size_t end = std::min(spec.find(',', begin), spec.size());
    const std::string item = spec.substr(begin, end - begin);
    auto number = [&](const std::string& text) {
      char* stop = nullptr;
      const double v = std::strtod(text.c_str(), &stop);
      if (text.empty() || *stop != '\0' || !std::isfinite(v) || v < 0.0) {
        throw InputError("--faults", "", fmt::format("'{}': expected drop=P, dup=P, reorder=P, corrupt=P, stall=MS@T, freeze@T or nan@T", item));
      }
      return v;
    };
    const auto eq = item.find('='), at = item.find('@');
    const std::string key = item.substr(0, std::min(eq, at));
    if (key == "drop" || key == "dup" || key == "reorder" || key == "corrupt") {
      if (eq == std::string::npos) throw InputError("--faults", "", fmt::format("'{}': expected {}=P", item, key));
      const double p = number(item.substr(eq + 1));
      if (p > 1.0) throw InputError("--faults", "", fmt::format("'{}': a fraction must be <= 1", item));
      (key == "drop" ? f.drop : key == "dup" ? f.dup : key == "reorder" ? f.reorder : f.corrupt) = p;
    } else if (key == "stall" && eq != std::string::npos && at != std::string::npos && at > eq) {
      f.stall_ms = number(item.substr(eq + 1, at - eq - 1));
      f.stall_at = number(item.substr(at + 1));
    } else if ((key == "freeze" || key == "nan") && at != std::string::npos) {
      (key == "freeze" ? f.freeze_at : f.nan_at) = number(item.substr(at + 1));
    } else {
      throw InputError("--faults", "", fmt::format("'{}': expected drop=P, dup=P, reorder=P, corrupt=P, stall=MS@T, freeze@T or nan@T", item));
    }
    begin = end + 1;
  }
  return f;
}

struct Options {
  std::string listen, config, start = "ceiling", model, faults, fault_log;
  std::optional<int> rungs;  // default: runtime::DefaultRungs of the config, as `brachio run`
  std::int64_t seed = 1;
  bool lockstep = false;
  double idle_exit = 5.0;
  double cable_drag = 0.0;
  double spin = 3e-4;
  int cpu = -1;
  bool allow_cpu_idle = false;
};

// The robot's safe state on a stop signal: the drive zeroed and disabled for a tick, the grippers
// holding, and that reading sent to the controller (if one is connected) flagged kStatusStopping,
// so that it stops safely at once rather than at its watchdog.
void SafeStateOnSignal(runtime::SimulatedRobot& robot, int signal, const sockaddr_in* peer, int fd) {
  runtime::SensorReading reading;
  robot.Exchange(runtime::Command{}, reading);  // zero volts, grippers holding, drive disabled
  reading.status |= runtime::protocol::kStatusStopping;
  if (peer) {
    runtime::protocol::SensorPacket packet;
    runtime::protocol::Encode(reading, packet);
    ::sendto(fd, packet.data(), packet.size(), 0, reinterpret_cast<const sockaddr*>(peer), sizeof *peer);
  }
  std::fprintf(stderr, "brachio-emulator: stopped by %s: drive disabled, grippers holding%s\n", StopSignalName(signal),
               peer ? ", the controller told (status bit 1)" : "");
}

// What became of each reading (the fault log): sent, or why not.
enum class Fate : char { kSent = 's', kDropped = 'd', kCorrupted = 'c', kHeld = 'h', kStalled = 'x' };

// One function over 120 lines on purpose: the emulator is to be rebuilt on the robot-side
// library (socket setup, the session, the 500 Hz exchange and the fault log each become its
// parts), so it is not split twice.
int Serve(const Options& o) {
  const runtime::UdpAddress listen = runtime::ParseUdpAddress(o.listen, "--listen");
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_addr.s_addr = htonl(listen.host);
  address.sin_port = htons(listen.port);
  const config::ControllerConfig cfg = config::LoadConfig(o.config);
  const Faults faults = ParseFaults(o.faults);
  const runtime::StartPose start = runtime::ParseStartPose(o.start, "--start");
  const int rungs = o.rungs ? *o.rungs : runtime::DefaultRungs(cfg);
  if (rungs < 0 || rungs > 10000) throw InputError("--rungs", "", "expected 0 to 10000");
  cli::FieldFlags flags(runtime::kTaskSource);
  flags.Map("rungs", "--rungs");
  flags.Translate([&] { runtime::RequireRungsWithinLadder(cfg, rungs); });
  const model::RobotModel plant = o.model.empty() ? cfg.model : model::LoadModel(o.model);
  // The robot stands on the config's bars: a plant that cannot hold its start pose or reach them
  // is refused before anything moves.
  runtime::RequirePlantFits(cfg, rungs, plant, o.model.empty() ? o.config : "--model");
  runtime::SimulatedRobot robot(plant, runtime::TaskBars(cfg, rungs), start,
                                [&] {
                                  if (!(o.cable_drag >= 0.0 && o.cable_drag <= 10.0)) {
                                    throw InputError("--cable-drag", "", "must be in [0, 10] N*m*s/rad");
                                  }
                                  runtime::SimulatedRobotOptions ro = runtime::SimulatedRobotOptionsFor(cfg, plant, static_cast<std::uint64_t>(o.seed));
                                  ro.cable_drag = o.cable_drag;
                                  return ro;
                                }());
  if (!(o.idle_exit > 0.0 && o.idle_exit <= 3600.0)) {
    throw InputError("--idle-exit", "", fmt::format("{}: expected 0 < seconds <= 3600", FormatNumber(o.idle_exit)));
  }
  if (o.seed < 0) throw InputError("--seed", "", fmt::format("{}: expected an integer >= 0", o.seed));
  const double period = 1.0 / cfg.control_rate;
  if (!(o.spin >= 0.0 && o.spin < period)) throw InputError("--spin", "", "expected 0 <= spin < the control period");
  const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
  if (fd < 0 || ::bind(fd, reinterpret_cast<const sockaddr*>(&address), sizeof address) != 0) {
    throw InputError("--listen", "", fmt::format("'{}': cannot bind: {}", o.listen, std::strerror(errno)));
  }
  // A streamed record output (io/atomic_file.h): locked, in place, whole rows; a full disk ends
  // it on its last whole row, said at the end.
  io::RecordStream fault_log;
  double fault_log_end = 0.0;  // robot time of its last row written whole
  if (!o.fault_log.empty()) {
    fault_log.Open(o.fault_log, io::RecordStream::Start::kNew);
    fault_log.Write("sequence,robot_time,fate\n");
  }
  runtime::RealtimeOptions rt_options;
  rt_options.spin = o.spin;
  rt_options.cpu = o.cpu;
  rt_options.keep_cpus_awake = !o.allow_cpu_idle;
  runtime::RealtimeSetup realtime;  // held while the robot runs
  if (!o.lockstep) realtime = runtime::PrepareRealtime(rt_options);
  const std::string scheduling = o.lockstep ? "lock-step" : "real time, " + realtime.note;
  // SIGINT, SIGTERM, SIGHUP: the robot goes to its safe state (SafeStateOnSignal) and the logs
  // are completed, as when the controller goes quiet.
  const StopOnSignals stop;
  std::fprintf(stderr, "brachio-emulator: %s on %s (%s)\n", plant.name.c_str(), o.listen.c_str(), scheduling.c_str());
  std::mt19937_64 rng(static_cast<std::uint64_t>(o.seed) ^ 0x5eedULL);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  sockaddr_in peer{};
  bool have_peer = false;
  runtime::Command latest;
  bool have_command = false;
  long commands_stale = 0;  // not newer than the last one applied: duplicates, reordered, stale
  double last_command_wall = runtime::MonotonicNow();
  runtime::SensorReading frozen;
  bool have_frozen = false;
  std::optional<runtime::protocol::SensorPacket> held;  // a reply held back to reorder
  std::uint32_t held_sequence = 0;
  long counts[5] = {0, 0, 0, 0, 0};  // sent, dropped, corrupted, held, stalled
  double next_tick = runtime::MonotonicNow();
  double fault_epoch = 0.0;  // robot time of the first command: fault times count from it
  std::uint8_t buffer[512];
  const auto note = [&](std::uint32_t sequence, double robot_time, Fate fate) {
    ++counts[fate == Fate::kSent ? 0 : fate == Fate::kDropped ? 1 : fate == Fate::kCorrupted ? 2 : fate == Fate::kHeld ? 3 : 4];
    if (!fault_log.open()) return;
    char row[64];
    const int n = std::snprintf(row, sizeof row, "%u,%.6f,%c\n", sequence, robot_time, static_cast<char>(fate));
    if (fault_log.Write(std::string_view(row, static_cast<std::size_t>(n)))) fault_log_end = robot_time;
  };
  while (!stop.stopped()) {
    // Receive: lock-step blocks for a command; real time drains what has arrived.
    bool got = false;
    const int wait_ms = o.lockstep ? static_cast<int>(o.idle_exit * 1000.0) : 0;
    for (;;) {
      pollfd p{fd, POLLIN, 0};
      const int ready = ::poll(&p, 1, got ? 0 : wait_ms);
      if (ready <= 0) break;
      sockaddr_in from{};
      socklen_t size = sizeof from;
      const ssize_t n = ::recvfrom(fd, buffer, sizeof buffer, 0, reinterpret_cast<sockaddr*>(&from), &size);
      if (n < 0) continue;
      runtime::Command c;
      if (runtime::protocol::Decode(buffer, static_cast<std::size_t>(n), c) != runtime::protocol::DecodeStatus::kOk) continue;
      if (!have_peer) {
        peer = from;  // the first valid command's sender controls this robot
        have_peer = true;
        fault_epoch = robot.time();
      } else if (from.sin_addr.s_addr != peer.sin_addr.s_addr || from.sin_port != peer.sin_port) {
        continue;
      }
      // Commands as readings: only one newer than the last applied counts (docs/protocol.md).
      if (have_command && static_cast<std::int32_t>(c.sequence - latest.sequence) <= 0) {
        ++commands_stale;  // ignored: it neither moves the robot nor gets a reply
        continue;
      }
      latest = c;
      have_command = true;
      got = true;
      last_command_wall = runtime::MonotonicNow();
      if (o.lockstep) break;
    }
    if (o.lockstep && !got) break;  // the controller has gone quiet: done
    if (!o.lockstep) {
      if (runtime::MonotonicNow() - last_command_wall > o.idle_exit) break;  // no controller (any more)
      // Pace on the wall clock: absolute deadlines, the last stretch spun.
      next_tick += period;
      runtime::SleepUntil(next_tick, o.spin);
    }
    runtime::Command applied = latest;
    // The robot-side watchdog is the config's: no fresh command for that long zeroes the drive.
    if (!o.lockstep && runtime::MonotonicNow() - last_command_wall > cfg.watchdog) applied.enable = false;
    runtime::SensorReading reading;
    robot.Exchange(applied, reading);
    const double t = robot.time() - fault_epoch;
    if (faults.freeze_at >= 0.0 && t >= faults.freeze_at) {
      if (!have_frozen) {
        frozen = reading;
        have_frozen = true;
      }
      const std::uint32_t sequence = reading.sequence, echo = reading.echoed_command;
      const double robot_time = reading.robot_time;
      reading = frozen;
      reading.sequence = sequence;
      reading.echoed_command = echo;
      reading.robot_time = robot_time;
    }
    if (faults.nan_at >= 0.0 && t >= faults.nan_at) reading.gyro_rate = std::numeric_limits<double>::quiet_NaN();
    if (!have_peer) continue;
    if (faults.stall_at >= 0.0 && t >= faults.stall_at && t < faults.stall_at + 1e-3 * faults.stall_ms) {
      // A stall: no replies for the stall's length of robot time (in real time the wall clock
      // and the robot's clock agree; in lock-step the controller times each tick out).
      note(reading.sequence, reading.robot_time, Fate::kStalled);
      continue;
    }
    if (uniform(rng) < faults.drop) {
      note(reading.sequence, reading.robot_time, Fate::kDropped);
      continue;
    }
    runtime::protocol::SensorPacket packet;
    runtime::protocol::Encode(reading, packet);
    const bool corrupted = uniform(rng) < faults.corrupt;
    if (corrupted) packet[static_cast<std::size_t>(uniform(rng) * 51.0)] ^= 0x5A;
    const auto send = [&](const runtime::protocol::SensorPacket& pk) {
      ::sendto(fd, pk.data(), pk.size(), 0, reinterpret_cast<const sockaddr*>(&peer), sizeof peer);
    };
    if (held) {
      send(packet);
      send(*held);  // the held one now arrives after a newer one
      held.reset();
      note(reading.sequence, reading.robot_time, corrupted ? Fate::kCorrupted : Fate::kSent);
    } else if (uniform(rng) < faults.reorder) {
      held = packet;
      held_sequence = reading.sequence;
      note(held_sequence, reading.robot_time, corrupted ? Fate::kCorrupted : Fate::kHeld);
      continue;
    } else {
      send(packet);
      note(reading.sequence, reading.robot_time, corrupted ? Fate::kCorrupted : Fate::kSent);
    }
    if (uniform(rng) < faults.dup) send(packet);
  }
  if (stop.stopped()) SafeStateOnSignal(robot, stop.signal(), have_peer ? &peer : nullptr, fd);
  fault_log.Close();
  std::fprintf(stderr, "brachio-emulator: readings %ld sent, %ld dropped, %ld corrupted, %ld held back (reordered), "
                       "%ld not sent in a stall; %ld stale commands ignored\n",
               counts[0], counts[1], counts[2], counts[3], counts[4], commands_stale);
  ::close(fd);
  std::fprintf(stderr, "brachio-emulator: last command applied #%u: drive %s\n", latest.sequence,
               latest.enable ? "enabled" : "disabled");
  std::fprintf(stderr, "brachio-emulator: done at robot time %.3f s%s\n", robot.time(), robot.fallen() ? " (fallen)" : "");
  if (fault_log.failed()) {  // an output not written whole: as an unwritable output, exit 2
    const long rows = std::max(fault_log.rows() - 1, 0L);  // the header is no row
    const std::string where = rows > 0 ? fmt::format("the fault log ends at robot time {} s", FormatNumber(fault_log_end))
                                       : "the fault log holds no row";
    const std::string lost = fault_log.Lost(rows, "rows", where).text();
    std::fprintf(stderr, "error: %s\n", lost.c_str());
    return kExitBadInput;
  }
  // The exit status of a task (README, "Exit codes"): it failed when it was stopped or the robot fell.
  return stop.stopped() || robot.fallen() ? kExitTaskFailed : kExitCompleted;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"brachio-emulator: a simulated brachiating robot behind the UDP wire protocol", "brachio-emulator"};
  Options o;
  app.add_option("--listen", o.listen, "udp://HOST:PORT to listen on")->required();
  app.add_option("--config", o.config, "the controller config (task geometry, control rate, model)")->required();
  app.add_option("--start", o.start, "ceiling or hanging")->capture_default_str();
  app.add_option("--rungs", o.rungs, "rungs of the task (bars ahead; default: every swing of a listed ladder, 3 of a regular one)");
  app.add_option("--model", o.model, "plant model (default: the config's)");
  app.add_option("--seed", o.seed, "seed of sensors, grippers and faults")->capture_default_str();
  app.add_flag("--lockstep", o.lockstep, "advance one tick per command, as fast as the link allows");
  app.add_option("--faults", o.faults, "drop=P,dup=P,reorder=P,corrupt=P,stall=MS@T,freeze@T,nan@T (T: s of robot time after the first command)");
  brachio::cli::AddQuantityOption(&app, "--idle-exit", o.idle_exit, brachio::Unit::kSecond, "exit after this long without commands, s");
  brachio::cli::AddQuantityOption(&app, "--cable-drag", o.cable_drag, brachio::Unit::kNewtonMeterSecond,
                                  "drag on the pivot the controller does not model, N*m*s/rad");
  app.add_option("--fault-log", o.fault_log, "write what became of each reading (sequence,robot_time,fate) here");
  brachio::cli::AddQuantityOption(&app, "--spin", o.spin, brachio::Unit::kSecond, "real time: busy-wait this long before each tick, s");
  app.add_option("--cpu", o.cpu, "real time: pin to this CPU (-1: no pinning)")->capture_default_str();
  app.add_flag("--allow-cpu-idle", o.allow_cpu_idle,
               "real time: let the CPUs enter idle states (by default they are held off while the robot runs)");
  app.footer("Exit status: 0 served until the controller went quiet; 1 stopped by SIGINT, SIGTERM or SIGHUP\n"
             "(the robot in its safe state) or the robot fell; 2 bad input or an output not written whole; 3 an internal error.");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) {
      std::printf("%s", app.help().c_str());
      return 0;
    }
    std::fprintf(stderr, "error: %s\n", brachio::cli::Printable(brachio::cli::DescribeParseError(app, e)).c_str());
    return kExitBadInput;
  } catch (const brachio::InputError& e) {
    std::fprintf(stderr, "error: %s\n", brachio::cli::Printable(e.text()).c_str());
    return kExitBadInput;
  }
  try {
    return Serve(o);
  } catch (const brachio::InputError& e) {
    std::fprintf(stderr, "error: %s\n", brachio::cli::Printable(e.text()).c_str());
    return kExitBadInput;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: internal: %s\n", e.what());
    return kExitInternal;
  }
}
