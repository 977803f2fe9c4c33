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

std::string TemporaryPathFor(const std::string& path) {
  std::random_device device;
  return path + ".tmp-" + std::to_string(::getpid()) + "-" + std::to_string(device() % 1000000);
}

void WriteFileAtomically(const std::string& path, const std::function<void(std::ostream&)>& write) {
  const std::filesystem::path target(path);
  if (target.has_parent_path() && !std::filesystem::is_directory(target.parent_path())) {
    throw InputError(path, "", "the output directory does not exist");
  }
  const std::string temporary = TemporaryPathFor(path);
  try {
    {
      std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
      if (!out) throw InputError(path, "", std::string("cannot write: ") + std::strerror(errno));
      write(out);
      out.flush();
      if (!out) throw InputError(path, "", "write failed (disk full?)");
    }
    if (std::rename(temporary.c_str(), path.c_str()) != 0) {
      throw InputError(path, "", std::string("cannot rename into place: ") + std::strerror(errno));
    }
  } catch (...) {
    std::error_code ignored;
    std::filesystem::remove(temporary, ignored);
    throw;
  }
}

void WriteFileAtomically(const std::string& path, const std::string& content) {
  WriteFileAtomically(path, [&](std::ostream& out) { out << content; });
}

}  // namespace brachio::io
