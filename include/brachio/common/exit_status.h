#pragma once
/// @file The exit status of every brachio command and of brachio-emulator (README, "Exit codes").
///
/// A script reads the task's verdict from it and can tell a failed task from bad input and both
/// from a fault of the tool itself.

namespace brachio {

enum ExitStatus : int {
  kExitCompleted = 0,   ///< the task completed (a bar captured, every rung, a design found, a check passed)
  kExitTaskFailed = 1,  ///< the task failed: a missed bar, a safe stop, a stop signal, no design, a numerical failure
  kExitBadInput = 2,    ///< bad input, or an output that could not be written whole (a full disk): one line
                        ///< `error: <file or flag>: <field>: ...`
  kExitInternal = 3,    ///< an internal error (`error: internal: ...`): a bug or an exhausted resource
};

/// The table as each --help ends with it.
inline constexpr const char* kExitStatusHelp =
    "Exit status: 0 the task completed; 1 the task failed (a missed bar, a safe stop, a stop signal\n"
    "(SIGINT, SIGTERM, SIGHUP), a lost link, no design found, a failed check, a numerical failure);\n"
    "2 bad input or an output not written whole (a full disk); 3 an internal error.";

}  // namespace brachio
