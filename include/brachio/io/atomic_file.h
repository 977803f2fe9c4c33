#pragma once
/// @file Atomic file output: a file is either written whole or not at all.
///
/// Content goes to a temporary file beside the target, which is flushed and renamed over the
/// target only when complete; on any failure the temporary is removed and the target untouched.

#include <functional>
#include <ostream>
#include <string>

namespace brachio::io {

/// Writes `content` to `path` atomically. Throws InputError(path, ...) if it cannot.
void WriteFileAtomically(const std::string& path, const std::string& content);

/// Calls `write` with a stream to a temporary file, then renames it to `path`. If `write`
/// throws, the temporary is removed and the exception propagates.
void WriteFileAtomically(const std::string& path, const std::function<void(std::ostream&)>& write);

/// A temporary path beside `path` (same directory, so rename is atomic).
std::string TemporaryPathFor(const std::string& path);

}  // namespace brachio::io
