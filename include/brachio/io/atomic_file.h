#pragma once
/// @file File output that never destroys: one policy for every output of every command.
///
/// A regular file (or a path that does not exist yet) is written whole or not at all: content
/// goes to a temporary file beside it, flushed and renamed over it only when complete; on any
/// failure the temporary is removed and the target untouched. A symlink is written through to
/// its target, atomically in the target's folder, and stays a link (as `cp` and a shell
/// redirect do). A character device or a FIFO (`/dev/null`, a pipe) is written directly and
/// stays what it is. `-` is the standard output, written directly. Anything else (a directory,
/// a socket, a block device) is refused.
///
/// Streamed records (a run log, a fault log, a results file: RecordStream) follow the same
/// resolution, but a regular file is written in place as the rows come (a kill leaves the rows
/// so far), in whole rows only, never replaced whole.
///
/// One writer at a time: while this process writes a regular-file output (whole or streamed) it
/// holds an advisory lock (flock) on the file the output resolves to; an output another
/// process holds is refused before it is touched (OutputLock). The lock goes with the process,
/// however it ends: nothing is left behind. A whole-file output that does not exist yet has
/// nothing to lock (two such writers each write a whole file; the last rename wins). Devices,
/// FIFOs and the standard output are not locked.
///
/// Temporaries are `<file>.tmp-<pid>-<n>` (with a suffix of their own after that, when a
/// command needs several); making one removes the leftovers of that pattern, for the same file,
/// whose process is no longer alive (a run killed during its final write).

#include <cstddef>
#include <functional>
#include <ostream>
#include <string>
#include <string_view>

#include "brachio/common/error.h"

namespace brachio::io {

/// Where an output named `path` goes.
struct OutputTarget {
  enum class Kind {
    kReplace,  ///< a regular file, or none yet: replaced atomically
    kStream,   ///< a character device or a FIFO: written directly
    kStdout,   ///< `-`: the standard output (see SendSummaryToStderr), written directly
  };
  Kind kind = Kind::kReplace;
  std::string path;  ///< the file written: `path` itself, or the file a symlink at `path` leads to
};

/// An output that could not be written whole (a full disk, a file size limit), after part of it
/// was: the message says what was kept. An InputError naming the user's path, so that commands
/// report it as one `error:` line.
class OutputLost : public InputError {
 public:
  using InputError::InputError;
};

/// The output policy above for `path`. Throws InputError(path, ...) for a path that cannot be
/// an output (a directory, a socket, a block device, a missing folder, a symlink loop).
OutputTarget ResolveOutput(const std::string& path);

/// The exclusive, advisory lock of a regular-file output while this process writes it (see the
/// file comment); nothing for a device, FIFO or `-`, nor for a file that does not exist unless
/// `create` (then it is made, empty, to be locked; created() says so). Re-entrant within a
/// process (a file locked twice, by any name, is held until both are released). Throws
/// InputError(path, ...) naming the user's path when another process holds it.
class OutputLock {
 public:
  OutputLock() = default;
  explicit OutputLock(const std::string& path, bool create = false);
  ~OutputLock();
  OutputLock(OutputLock&& other) noexcept;
  OutputLock& operator=(OutputLock&& other) noexcept;
  OutputLock(const OutputLock&) = delete;
  OutputLock& operator=(const OutputLock&) = delete;
  /// This lock made the file (it did not exist).
  bool created() const noexcept { return created_; }

 private:
  long key_ = 0;  ///< 0 when nothing is held
  bool created_ = false;
};

/// A streamed record output: rows written as they come, whole rows only. Opened by the policy
/// above (a regular file, or a symlink's target, written in place and locked; a device, FIFO or
/// `-` written directly). When a write fails (a full disk, a file size limit) a regular file is
/// cut back to the end of the last whole write, nothing more is written, and failed() says so;
/// the caller reports what was lost (Lost()).
class RecordStream {
 public:
  enum class Start {
    kNew,     ///< a regular file is emptied first
    kAppend,  ///< a regular file keeps what it holds; rows go after it
  };
  RecordStream() = default;
  /// Throws InputError(path, ...) naming the user's path when the output is refused or locked
  /// by another process, or cannot be opened.
  RecordStream(const std::string& path, Start start) { Open(path, start); }
  ~RecordStream();
  /// Opens the stream (one not open yet), as the constructor does.
  void Open(const std::string& path, Start start);
  RecordStream(const RecordStream&) = delete;
  RecordStream& operator=(const RecordStream&) = delete;

  bool open() const noexcept { return fd_ >= 0; }
  /// Writes `rows` (whole rows, each ending in a newline) at once. False when it failed, now or
  /// before: then nothing of it is kept. Allocates nothing.
  bool Write(std::string_view rows) noexcept;
  bool failed() const noexcept { return error_ != 0; }
  /// Rows written whole by this stream (newlines in the successful writes).
  long rows() const noexcept { return rows_; }
  /// True for a regular file (a symlink's target): the records can sit beside a manifest.
  bool regular() const noexcept { return kind_ == OutputTarget::Kind::kReplace; }
  /// Flushes a regular file to its disk (fsync); false when that failed (then failed()).
  bool Sync() noexcept;
  /// Why the write failed, in words ("disk full"); "" while none did.
  std::string FailureReason() const;
  /// The error for a failed stream: "<path>: <disk full> after <count> <what>[; <detail>]"
  /// (`count`: what the caller counts as written, a log's rows without its header).
  OutputLost Lost(long count, const std::string& what, const std::string& detail = "") const;
  /// Closes the file and releases the lock (the destructor does too).
  void Close() noexcept;

 private:
  std::string path_;  ///< the user's name for the output
  OutputTarget::Kind kind_ = OutputTarget::Kind::kReplace;
  OutputLock lock_;
  int fd_ = -1;
  bool own_fd_ = false;  ///< false for the standard output
  long long offset_ = 0;  ///< bytes of whole writes (a regular file is cut back here on failure)
  long rows_ = 0;
  int error_ = 0;  ///< errno of the failed write, 0 while none failed
};

/// Routes the command's own messages (what it prints on stdout) to stderr, and keeps the real
/// standard output for an output named `-`, so that stdout holds only that output's data.
/// Called once, before the command prints anything; harmless to call again.
void SendSummaryToStderr();

/// Writes `content` to `path` by the policy above. Throws InputError(path, ...) if it cannot.
void WriteFileAtomically(const std::string& path, const std::string& content);

/// Calls `write` with a stream to the output's temporary file (or to the device or FIFO
/// itself), then moves it into place. If `write` throws, the temporary is removed and the
/// exception propagates.
void WriteFileAtomically(const std::string& path, const std::function<void(std::ostream&)>& write);

/// A temporary path for work towards the output `path`: beside the file it resolves to (same
/// folder, so a rename is atomic), or in the system's temporary folder for a device or FIFO.
/// Throws InputError(path, ...) naming the user's output when that folder takes no file.
std::string TemporaryPathFor(const std::string& path);

/// Moves a finished `temporary` (from TemporaryPathFor) to the output `path` by the policy
/// above: renamed over the file, or copied into the device or FIFO and removed. Throws
/// InputError(path, ...) naming the user's path, never the temporary.
void CommitOutput(const std::string& temporary, const std::string& path);

}  // namespace brachio::io
