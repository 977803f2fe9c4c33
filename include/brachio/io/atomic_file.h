#pragma once
/// @file File output that never destroys: one policy for every output of every command.
///
/// A regular file (or a path that does not exist yet) is written whole or not at all: content
/// goes to a temporary file beside it, flushed and renamed over it only when complete; on any
/// failure the temporary is removed and the target untouched. A symlink is written through to
/// its target, atomically in the target's folder, and stays a link (as `cp` and a shell
/// redirect do). A character device or a FIFO (`/dev/null`, a pipe) is written directly and
/// stays what it is. Anything else (a directory, a socket, a block device) is refused.

#include <functional>
#include <ostream>
#include <string>

namespace brachio::io {

/// Where an output named `path` goes.
struct OutputTarget {
  enum class Kind {
    kReplace,  ///< a regular file, or none yet: replaced atomically
    kStream,   ///< a character device or a FIFO: written directly
  };
  Kind kind = Kind::kReplace;
  std::string path;  ///< the file written: `path` itself, or the file a symlink at `path` leads to
};

/// The output policy above for `path`. Throws InputError(path, ...) for a path that cannot be
/// an output (a directory, a socket, a block device, a missing folder, a symlink loop).
OutputTarget ResolveOutput(const std::string& path);

/// Writes `content` to `path` by the policy above. Throws InputError(path, ...) if it cannot.
void WriteFileAtomically(const std::string& path, const std::string& content);

/// Calls `write` with a stream to the output's temporary file (or to the device or FIFO
/// itself), then moves it into place. If `write` throws, the temporary is removed and the
/// exception propagates.
void WriteFileAtomically(const std::string& path, const std::function<void(std::ostream&)>& write);

/// A temporary path for work towards the output `path`: beside the file it resolves to (same
/// folder, so a rename is atomic), or in the system's temporary folder for a device or FIFO.
std::string TemporaryPathFor(const std::string& path);

/// Moves a finished `temporary` (from TemporaryPathFor) to the output `path` by the policy
/// above: renamed over the file, or copied into the device or FIFO and removed. Throws
/// InputError(path, ...) naming the user's path, never the temporary.
void CommitOutput(const std::string& temporary, const std::string& path);

}  // namespace brachio::io
