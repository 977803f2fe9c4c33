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
/// The output folder receives the table, the plot and `manifest.json` (what produced them: the
/// study file's text, tool version, git revision, date, command line, per-series statistics).

#include <functional>
#include <string>
#include <vector>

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

/// What each point of a study runs (the file's `command`).
enum class StudyKind { kDesignLadder, kMapSwingUp };
/// "design-ladder", "map-swingup".
const char* StudyKindName(StudyKind kind) noexcept;

struct Study {
  std::string name;
  std::string description;
  StudyKind command = StudyKind::kDesignLadder;
  LadderSweep sweep;    ///< for design-ladder
  MapSweep map;         ///< for map-swingup
  std::string table;    ///< output file name (inside the output folder)
  std::string plot;     ///< output file name, may be empty
  std::string source;   ///< the study file's path
  std::string text;     ///< the study file's text (recorded in the manifest)
};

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
  std::vector<std::string> written;  ///< paths of the files written
};

/// The work a study asks for: its rollouts (simulations) and about how long they take, s.
struct StudyWork {
  long rollouts = 0;
  double seconds = 0.0;
};
StudyWork EstimateWork(const Study& study);

/// Runs the study and writes its outputs into `output_dir` (created if missing). Throws
/// InputError for an unwritable folder. `command_line` goes into the manifest. A study that
/// fails removes what it wrote, and the folder if it created it.
StudyResult RunStudy(const Study& study, const std::string& output_dir, const std::string& command_line,
                     const Progress& progress);

}  // namespace brachio::study
