#include "brachio/io/atomic_file.h"

#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>

#include "brachio/common/error.h"

namespace brachio::io {
namespace {

namespace fs = std::filesystem;

// The most links followed before a path is called a loop (as the kernel's ELOOP).
constexpr int kMaxLinks = 40;

std::string Reason(int error) { return std::strerror(error); }

// Writes `write`'s output into `file` (a temporary, a device or a FIFO); errors name `path`,
// the user's output.
void WriteInto(const std::string& file, const std::string& path, const std::function<void(std::ostream&)>& write) {
  std::ofstream out(file, std::ios::binary | std::ios::trunc);
  if (!out) throw InputError(path, "", "cannot write: " + Reason(errno));
  write(out);
  out.flush();
  if (!out) throw InputError(path, "", "write failed (disk full?)");
}

// A temporary path for `target`: beside the file it replaces, or in the temporary folder for a
// device or FIFO. `path` is the user's name for the output.
std::string TemporaryFor(const OutputTarget& target, const std::string& path) {
  std::random_device device;
  const std::string suffix = ".tmp-" + std::to_string(::getpid()) + "-" + std::to_string(device() % 1000000);
  if (target.kind == OutputTarget::Kind::kReplace) return target.path + suffix;
  std::error_code ec;
  const fs::path folder = fs::temp_directory_path(ec);
  return ((ec ? fs::path("/tmp") : folder) / ("brachio-" + fs::path(path).filename().string() + suffix)).string();
}

// Moves the finished `temporary` to `target`: renamed over the file, or copied into the device
// or FIFO. The temporary is gone afterwards, whatever happened.
void Commit(const std::string& temporary, const OutputTarget& target, const std::string& path) {
  try {
    if (target.kind == OutputTarget::Kind::kStream) {
      std::ifstream in(temporary, std::ios::binary);
      WriteInto(target.path, path, [&](std::ostream& out) { out << in.rdbuf(); });
    } else if (std::rename(temporary.c_str(), target.path.c_str()) != 0) {
      throw InputError(path, "", "cannot rename into place: " + Reason(errno));
    }
  } catch (...) {
    std::error_code ignored;
    fs::remove(temporary, ignored);
    throw;
  }
  std::error_code ignored;
  fs::remove(temporary, ignored);  // a copied temporary (a renamed one is already gone)
}

}  // namespace

OutputTarget ResolveOutput(const std::string& path) {
  if (path.empty()) throw InputError(path, "", "empty output path");
  fs::path at(path);
  for (int links = 0;; ++links) {
    std::error_code ec;
    const fs::file_status status = fs::symlink_status(at, ec);
    if (fs::is_symlink(status)) {
      if (links == kMaxLinks) throw InputError(path, "", "too many symbolic links (a loop?)");
      const fs::path next = fs::read_symlink(at, ec);
      if (ec) throw InputError(path, "", "cannot read the symbolic link: " + ec.message());
      at = next.is_absolute() ? next : at.parent_path() / next;
      continue;
    }
    if (fs::is_character_file(status) || fs::is_fifo(status)) return {OutputTarget::Kind::kStream, at.string()};
    if (fs::is_directory(status)) throw InputError(path, "", "is a directory (expected a file to write)");
    if (fs::exists(status) && !fs::is_regular_file(status)) {
      throw InputError(path, "", "is not a regular file, a character device or a FIFO (cannot write it)");
    }
    if (at.has_parent_path() && !fs::is_directory(at.parent_path())) {
      throw InputError(path, "", "the output directory does not exist");
    }
    return {OutputTarget::Kind::kReplace, at.string()};
  }
}

std::string TemporaryPathFor(const std::string& path) {
  OutputTarget target{OutputTarget::Kind::kReplace, path};
  try {
    target = ResolveOutput(path);
  } catch (const InputError&) {
    // Refused when the output itself is written (CommitOutput), with the same reason.
  }
  return TemporaryFor(target, path);
}

void CommitOutput(const std::string& temporary, const std::string& path) {
  OutputTarget target;
  try {
    target = ResolveOutput(path);
  } catch (...) {
    std::error_code ignored;
    fs::remove(temporary, ignored);
    throw;
  }
  Commit(temporary, target, path);
}

void WriteFileAtomically(const std::string& path, const std::function<void(std::ostream&)>& write) {
  const OutputTarget target = ResolveOutput(path);
  if (target.kind == OutputTarget::Kind::kStream) return WriteInto(target.path, path, write);
  const std::string temporary = TemporaryFor(target, path);
  try {
    WriteInto(temporary, path, write);
  } catch (...) {
    std::error_code ignored;
    fs::remove(temporary, ignored);
    throw;
  }
  Commit(temporary, target, path);
}

void WriteFileAtomically(const std::string& path, const std::string& content) {
  WriteFileAtomically(path, [&](std::ostream& out) { out << content; });
}

}  // namespace brachio::io
