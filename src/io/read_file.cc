#include "brachio/io/read_file.h"

#include <fmt/format.h>
#include <sys/stat.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>

#include "brachio/common/error.h"

namespace brachio::io {

std::string ReadRegularFile(const std::string& path, const std::string& what) {
  struct stat info {};
  if (::stat(path.c_str(), &info) != 0) {
    throw InputError(path, "", fmt::format("cannot open {} ({})", what, std::strerror(errno)));
  }
  if (S_ISDIR(info.st_mode)) throw InputError(path, "", fmt::format("is a directory (expected a {} file)", what));
  if (!S_ISREG(info.st_mode)) {
    throw InputError(path, "", fmt::format("is not a regular file (a FIFO, socket or device; expected a {} file)", what));
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, "", fmt::format("cannot open {} ({})", what, std::strerror(errno)));
  std::stringstream buffer;
  buffer << in.rdbuf();
  return buffer.str();
}

}  // namespace brachio::io
