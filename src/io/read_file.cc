#include "brachio/io/read_file.h"

#include <fmt/format.h>
#include <sys/stat.h>

#include <cerrno>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <sstream>

#include "brachio/common/error.h"

namespace brachio::io {

std::string ReadRegularFile(const std::string& path, const std::string& what) {
  return ReadRegularFile(path, what, UINT64_MAX);
}

std::string ReadRegularFile(const std::string& path, const std::string& what, std::uint64_t max_bytes) {
  struct stat info {};
  if (::stat(path.c_str(), &info) != 0) {
    throw InputError(path, "", fmt::format("cannot open {} ({})", what, std::strerror(errno)));
  }
  if (S_ISDIR(info.st_mode)) throw InputError(path, "", fmt::format("is a directory (expected a {} file)", what));
  if (!S_ISREG(info.st_mode)) {
    throw InputError(path, "", fmt::format("is not a regular file (a FIFO, socket or device; expected a {} file)", what));
  }
  if (static_cast<std::uint64_t>(info.st_size) > max_bytes) {
    throw InputError(path, "", fmt::format("{} bytes: larger than a {} file may be ({} MiB)", info.st_size, what,
                                           max_bytes >> 20));
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, "", fmt::format("cannot open {} ({})", what, std::strerror(errno)));
  std::stringstream buffer;
  buffer << in.rdbuf();
  return buffer.str();
}

}  // namespace brachio::io
