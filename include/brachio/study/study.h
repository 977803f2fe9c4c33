#pragma once
/// @file Studies: sweeps described as data in studies/*.yaml, run by `brachio study FILE`.
///
///     study: omega-vs-spacing
///     description: "..."
///     command: design-ladder            # what each point runs
///     parameters:
///       spacing: {from: 0.3 m, to: 0.95 m, count: 66}
///       models: [table1, ladder-tuned, point-mass]
///       condition: symmetric            # optional, default symmetric
///     outputs:
///       table: omega-vs-spacing.csv     # written into the output folder
///       plot: omega-vs-spacing.svg      # optional
///
/// or a swing-up capture map:
///
///     study: swingup-capture-map
///     command: map-swingup
///     parameters:
///       spacing: 0.6 m
///       model: swingup-tuned
///       ke: {from: 0.01, to: 1.5, count: 60}
///       energy_ratio: {from: 0.9, to: 1.3, count: 40}
///       kick_speed: 0.5 rad/s
///       tolerance: 0.02 m
///       threads: 2
///     outputs: {table: map.csv, plot: map.png}
///
/// or the success probability of controller configs against the size of the robot's error
/// (each config through `study::Verify`'s runtime stack, on robots whose m1 and m2 are uniform
/// within ±mass_error and whose c2 is uniform within ±c2_error of the config's robot model:
/// the provenance's nominal_robot, else the config's model):
///
///     study: robustness
///     command: verify
///     parameters:
///       configs:                          # paths relative to the current folder
///         - {name: nominal-ladder, file: out/robustness-configs/nominal-ladder.yaml, start: ceiling}
///         - {name: robust-swingup, file: out/robustness-configs/robust-swingup.yaml, start: hanging}
///       c2_error: [0 %, 10 %, 20 %, 30 %, 40 %]
///       mass_error: [0 %, 5 %, 10 %]
///       samples: 200                      # per (config, c2_error, mass_error)
///       first_sample: 100000              # optional (default 100000): sample indices from here
///       rungs: 3                          # optional (default 3)
///       seed: 1                           # optional (default 1): the uncertainty's seed
///       threads: 2                        # optional (default 2), per process
///     outputs: {table: robustness.csv, plot: robustness.svg}
///
/// whose table has one row per (config, c2_error, mass_error): config, c2_error and mass_error
/// (%), samples, successes, p, ci_low, ci_high (95 % Wilson). Sample i of a cell is the sample
/// i of `brachio verify --first-sample F` with an uncertainty file of the same seed listing m1,
/// m2 and c2 in that order (problems/uncertainty-paper.yaml at 30 % and 5 %).
///
/// The output folder receives the table, the plot and `manifest.json` (what produced them: the
/// study file's text, tool version, git revision, date, command line, per-series statistics).
///
/// **Distributed and resumable.** A study's work items (a design-ladder study's: one model's
/// family each, since each spacing starts from the last one's ω; a capture map's: one cell; a
/// verify study's: one sample of one config at one error size) run on the process's threads and,
/// under `mpirun -np N`, across the ranks (study/distributed.h); rank 0 writes the outputs and
/// shows progress. Each finished item is appended to `results.txt` in the output folder
/// (study/results_file.h) under a header hashing the study file's text and what it names (the
/// models' parameters, the configs' text). The same command started again (after a kill, or
/// after it finished) skips what that file holds, and writes the same table and plot, byte for
/// byte; a results file of another study is refused (InputError naming it).

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "brachio/common/fields.h"
#include "brachio/runtime/start_pose.h"
#include "brachio/study/distributed.h"

namespace brachio::study {

struct LadderSweep {
  double spacing_from = 0.0;  ///< m
  double spacing_to = 0.0;    ///< m
  int count = 0;
  std::vector<std::string> models;
  std::string condition = "symmetric";
};

struct MapSweep {
  double spacing = 0.6;  ///< m
  std::string model;
  double ke_from = 0.0, ke_to = 0.0;
  int ke_count = 0;
  double ratio_from = 0.0, ratio_to = 0.0;
  int ratio_count = 0;
  double kick_speed = 0.5;  ///< rad/s
  double tolerance = 0.02;  ///< m
  int threads = 2;
};

/// One controller config of a verify study.
struct VerifyStudyConfig {
  std::string name;      ///< its name in the table
  std::string file;      ///< the config's path
  runtime::StartPose start = runtime::StartPose::kCeiling;  ///< hanging for a swing-up config
};

struct VerifySweep {
  std::vector<VerifyStudyConfig> configs;
  std::vector<double> c2_errors;    ///< half-widths of c2's uniform error, fractions (0.3: ±30 %)
  std::vector<double> mass_errors;  ///< half-widths of m1's and m2's, fractions
  int samples = 100;                ///< per (config, c2 error, mass error)
  std::uint64_t first_sample = 100000;
  int rungs = 3;
  std::uint64_t seed = 1;
  int threads = 2;
};

/// What each point of a study runs (the file's `command`).
enum class StudyKind { kDesignLadder, kMapSwingUp, kVerify };
inline constexpr ChoiceName<StudyKind> kStudyKindNames[] = {{"design-ladder", StudyKind::kDesignLadder},
                                                            {"map-swingup", StudyKind::kMapSwingUp},
                                                            {"verify", StudyKind::kVerify}};
constexpr NameList<StudyKind> Names(StudyKind) noexcept { return kStudyKindNames; }
/// "design-ladder", "map-swingup", "verify".
inline const char* StudyKindName(StudyKind kind) noexcept { return NameOf(kind, ""); }

struct Study {
  std::string name;
  std::string description;
  StudyKind command = StudyKind::kDesignLadder;
  LadderSweep sweep;    ///< for design-ladder
  MapSweep map;         ///< for map-swingup
  VerifySweep verify;   ///< for verify
  std::string table;    ///< output file name (inside the output folder)
  std::string plot;     ///< output file name, may be empty
  std::string source;   ///< the study file's path
  std::string text;     ///< the study file's text (recorded in the manifest)

  /// The fields every study file has; its `parameters` are its command's (study.cc).
  template <class Self, class V>
  static void VisitFields(Self& s, V& v) {
    v.Text("study", s.name, "a plain name: it names the output folder");
    v.Text("description", s.description, "", /*optional=*/true);
    v.Choice("command", s.command, kStudyKindNames, "what each point runs");
    v.Group("outputs", "written into the output folder", [&] {
      v.Text("table", s.table, "the table's file name (CSV)");
      v.Text("plot", s.plot, "the figure's file name, its terminal by extension", /*optional=*/true);
    });
  }
};

/// The study file format as a Markdown table, from its descriptions (docs/formats.md).
std::string StudyFormatReference();

/// Reads and validates a study file; every model is loaded to check it exists. Throws InputError.
Study LoadStudy(const std::string& path);

/// Parses and validates study text; `source` names it in errors and becomes the study's source.
/// Every model is loaded to check it exists. Throws InputError.
Study ParseStudy(const std::string& text, const std::string& source);

/// Progress callback: points done, points in all, a short label.
using Progress = std::function<void(int, int, const std::string&)>;

struct StudyResult {
  int points = 0;
  int converged = 0;
  double wall_seconds = 0.0;
  long items = 0;                    ///< work items in all
  std::vector<std::string> written;  ///< paths of the files written
  /// How the work ended: `here` false on the MPI ranks other than 0, which ran items but wrote
  /// nothing; `resumed` work items taken from the results file, not run; `stopped_by` a stop
  /// signal, after which only the results file was written (nothing else: run again to resume).
  WorkEnd work;
};

/// The work a study asks for: its rollouts (simulations) and about how long they take, s.
struct StudyWork {
  long rollouts = 0;
  double seconds = 0.0;
  std::string fields;  ///< the fields whose product the rollouts are ("parameters.ke.count * ...")
};
StudyWork EstimateWork(const Study& study);

/// The results file a study keeps in its output folder.
constexpr const char* kResultsName = "results.txt";

/// Runs the study and writes its outputs into `output_dir` (created if missing), resuming from
/// the results file there. Throws InputError for an unwritable folder or a results file of
/// another study. `command_line` goes into the manifest. `threads` (> 0) overrides the file's
/// threads per process (1 for design-ladder); the results do not depend on it. A study that
/// fails (an error it reports) removes what it wrote, the results file too when this run
/// created it, and the folder if it created it; a killed one leaves its results file to resume
/// from, as does one stopped by `hooks.stop` (study/distributed.h). Under MPI every rank calls
/// it; only rank 0 writes.
StudyResult RunStudy(const Study& study, const std::string& output_dir, const std::string& command_line,
                     const Progress& progress, int threads = 0, const WorkHooks& hooks = {});

}  // namespace brachio::study
