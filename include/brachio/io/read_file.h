#pragma once
/// @file Reading an input file whole, refusing what is not a regular file: a directory, a FIFO
/// or a device would make `open` block or read forever, and is named as such instead.

#include <cstdint>
#include <string>

namespace brachio::io {

/// The bytes of the regular file at `path`. Throws InputError(path, "", ...) naming what it is
/// when it is not a regular file, and the OS reason when it cannot be read; `what` says what
/// the file should have been ("model", "controller config").
std::string ReadRegularFile(const std::string& path, const std::string& what);

/// The same, refusing a file larger than `max_bytes` before reading it (naming the file and
/// both sizes).
std::string ReadRegularFile(const std::string& path, const std::string& what, std::uint64_t max_bytes);

}  // namespace brachio::io
