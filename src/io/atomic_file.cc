#include "brachio/io/atomic_file.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <mutex>
#include <random>
#include <sstream>

#include "brachio/common/error.h"

namespace brachio::io {
namespace {

namespace fs = std::filesystem;

// The most links followed before a path is called a loop (as the kernel's ELOOP).
constexpr int kMaxLinks = 40;

std::string Reason(int error) { return std::strerror(error); }

// The standard output's descriptor for an output named `-` (SendSummaryToStderr moves it).
int g_data_stdout = STDOUT_FILENO;

// Writes all of `data` to `fd`; 0, or the errno of the write that failed.
int WriteAll(int fd, const char* data, std::size_t size) noexcept {
  std::size_t done = 0;
  while (done < size) {
    const ssize_t n = ::write(fd, data + done, size - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return n < 0 ? errno : ENOSPC;
    done += static_cast<std::size_t>(n);
  }
  return 0;
}

// Writes `write`'s output to the standard output (`-`); errors name `path`.
void WriteToStdout(const std::string& path, const std::function<void(std::ostream&)>& write) {
  std::ostringstream out;
  write(out);
  const std::string text = std::move(out).str();
  if (const int error = WriteAll(g_data_stdout, text.data(), text.size())) {
    throw InputError(path, "", "cannot write the standard output: " + Reason(error));
  }
}

// --- locks ---------------------------------------------------------------------------------------

// The locks this process holds, by the locked file's device and inode: re-entrant (whatever
// name reached the file), released when the last holder lets go.
struct HeldLock {
  int fd = -1;
  int count = 0;
  dev_t device = 0;
  ino_t inode = 0;
};
std::mutex g_locks_mutex;
std::map<long, HeldLock>& HeldLocks() {
  static std::map<long, HeldLock> locks;
  return locks;
}

// Locks the regular file `file` (made empty first when `create` and it does not exist; `made`
// says so) for the output `path`; returns the key it is held under, 0 for none (a file that
// does not exist, not created).
long AcquireLock(const std::string& file, const std::string& path, bool create, bool& made) {
  const std::lock_guard<std::mutex> guard(g_locks_mutex);
  made = false;
  int fd = ::open(file.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0 && errno == EACCES) fd = ::open(file.c_str(), O_WRONLY | O_CLOEXEC);  // a write-only file: flock takes any
  if (fd < 0 && errno == ENOENT && create) {
    fd = ::open(file.c_str(), O_RDONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
    made = fd >= 0;
    if (fd < 0 && errno == EEXIST) fd = ::open(file.c_str(), O_RDONLY | O_CLOEXEC);  // another made it just now
  }
  if (fd < 0) {
    if (errno == ENOENT && !create) return 0;  // nothing there yet: the rename makes it whole
    throw InputError(path, "", "cannot write: " + Reason(errno));
  }
  struct stat opened {};
  ::fstat(fd, &opened);
  static long next_key = 0;
  for (auto& [key, held] : HeldLocks()) {
    if (held.device == opened.st_dev && held.inode == opened.st_ino) {  // this process holds it already
      ::close(fd);
      ++held.count;
      return key;
    }
  }
  if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    const int error = errno;
    ::close(fd);
    if (error == EWOULDBLOCK) {
      throw InputError(path, "", "another brachio process is writing it; wait for it to end or write elsewhere");
    }
    throw InputError(path, "", "cannot lock it: " + Reason(error));
  }
  HeldLocks()[++next_key] = {fd, 1, opened.st_dev, opened.st_ino};
  return next_key;
}

void ReleaseLock(long key) noexcept {
  const std::lock_guard<std::mutex> guard(g_locks_mutex);
  const auto it = HeldLocks().find(key);
  if (it == HeldLocks().end() || --it->second.count > 0) return;
  ::close(it->second.fd);
  HeldLocks().erase(it);
}

// --- leftover temporaries ------------------------------------------------------------------------

// The pid of a temporary named `<prefix><pid>-<n>...`, or 0 when `name` is not one.
long TemporaryOwner(const std::string& name, const std::string& prefix) {
  if (name.compare(0, prefix.size(), prefix) != 0) return 0;
  std::size_t at = prefix.size(), digits = 0;
  long pid = 0;
  for (; at < name.size() && std::isdigit(static_cast<unsigned char>(name[at])) && digits < 10; ++at, ++digits) {
    pid = pid * 10 + (name[at] - '0');
  }
  const bool then_n = at + 1 < name.size() && name[at] == '-' && std::isdigit(static_cast<unsigned char>(name[at + 1]));
  if (digits == 0 || !then_n) return 0;
  return pid;
}

// Removes the temporaries `<prefix><pid>-<n>...` in `folder` whose process has ended.
void RemoveLeftovers(const fs::path& folder, const std::string& prefix) noexcept {
  std::error_code ec;
  for (fs::directory_iterator it(folder.empty() ? fs::path(".") : folder, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    const long pid = TemporaryOwner(name, prefix);
    if (pid <= 0 || pid == ::getpid()) continue;
    if (::kill(static_cast<pid_t>(pid), 0) == 0 || errno != ESRCH) continue;  // alive (or not ours to ask)
    std::error_code ignored;
    if (it->is_regular_file(ignored)) fs::remove(it->path(), ignored);
  }
}

// Writes `write`'s output into `file` (a temporary, a device or a FIFO); errors name `path`,
// the user's output.
void WriteInto(const std::string& file, const std::string& path, const std::function<void(std::ostream&)>& write) {
  if (file == "-") return WriteToStdout(path, write);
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
  if (target.kind == OutputTarget::Kind::kReplace) {
    const fs::path file(target.path);
    RemoveLeftovers(file.parent_path(), file.filename().string() + ".tmp-");
    return target.path + suffix;
  }
  std::error_code ec;
  const fs::path folder = fs::temp_directory_path(ec);
  const std::string name =
      "brachio-" + (target.kind == OutputTarget::Kind::kStdout ? std::string("stdout") : fs::path(path).filename().string());
  RemoveLeftovers(ec ? fs::path("/tmp") : folder, name + ".tmp-");
  return ((ec ? fs::path("/tmp") : folder) / (name + suffix)).string();
}

// Moves the finished `temporary` to `target`: renamed over the file, or copied into the device
// or FIFO. The temporary is gone afterwards, whatever happened.
void Commit(const std::string& temporary, const OutputTarget& target, const std::string& path) {
  try {
    if (target.kind != OutputTarget::Kind::kReplace) {
      std::ifstream in(temporary, std::ios::binary);
      WriteInto(target.path, path, [&](std::ostream& out) { out << in.rdbuf(); });
    } else {
      const OutputLock lock(path);
      if (std::rename(temporary.c_str(), target.path.c_str()) != 0) {
        throw InputError(path, "", "cannot rename into place: " + Reason(errno));
      }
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
  if (path == "-") return {OutputTarget::Kind::kStdout, path};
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
    return TemporaryFor(target, path);
  }
  // The work's files (a figure's data, a streamed CSV) go where this temporary goes: a folder
  // that takes no file is said now, naming the user's output, not a temporary of ours.
  const std::string temporary = TemporaryFor(target, path);
  const int fd = ::open(temporary.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0600);
  if (fd < 0) {
    const std::string folder = fs::path(temporary).parent_path().string();
    throw InputError(path, "", fmt::format("cannot write into '{}': {}", folder.empty() ? "." : folder, Reason(errno)));
  }
  ::close(fd);
  ::unlink(temporary.c_str());
  return temporary;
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
  if (target.kind != OutputTarget::Kind::kReplace) return WriteInto(target.path, path, write);
  const OutputLock lock(path);  // held from the temporary's first byte to the rename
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

OutputLock::OutputLock(const std::string& path, bool create) {
  const OutputTarget target = ResolveOutput(path);
  if (target.kind == OutputTarget::Kind::kReplace) key_ = AcquireLock(target.path, path, create, created_);
}

OutputLock::~OutputLock() {
  if (key_ != 0) ReleaseLock(key_);
}

OutputLock::OutputLock(OutputLock&& other) noexcept : key_(other.key_), created_(other.created_) { other.key_ = 0; }

OutputLock& OutputLock::operator=(OutputLock&& other) noexcept {
  if (this != &other) {
    if (key_ != 0) ReleaseLock(key_);
    key_ = other.key_;
    created_ = other.created_;
    other.key_ = 0;
  }
  return *this;
}

void RecordStream::Open(const std::string& path, Start start) {
  path_ = path;
  const OutputTarget target = ResolveOutput(path);
  kind_ = target.kind;
  if (kind_ == OutputTarget::Kind::kStdout) {
    fd_ = g_data_stdout;
    return;
  }
  int flags = O_WRONLY | O_CREAT | O_CLOEXEC;
  if (kind_ == OutputTarget::Kind::kReplace) {
    lock_ = OutputLock(path, /*create=*/true);  // before the file is touched: another writer's rows stay theirs
    if (start == Start::kAppend) flags |= O_APPEND;
  }
  fd_ = ::open(target.path.c_str(), flags, 0644);
  if (fd_ < 0) throw InputError(path, "", "cannot write: " + Reason(errno));
  own_fd_ = true;
  if (kind_ == OutputTarget::Kind::kReplace && start == Start::kNew && ::ftruncate(fd_, 0) != 0) {
    throw InputError(path, "", "cannot write: " + Reason(errno));
  }
  if (kind_ == OutputTarget::Kind::kReplace) offset_ = ::lseek(fd_, 0, SEEK_END);
}

RecordStream::~RecordStream() { Close(); }

void RecordStream::Close() noexcept {
  if (own_fd_ && fd_ >= 0) ::close(fd_);
  fd_ = -1;
  own_fd_ = false;
  lock_ = OutputLock();
}

bool RecordStream::Write(std::string_view rows) noexcept {
  if (fd_ < 0 || error_ != 0) return false;
  if (const int error = WriteAll(fd_, rows.data(), rows.size())) {
    error_ = error;
    // Whole rows only: what part of this write landed is taken back.
    if (kind_ == OutputTarget::Kind::kReplace) (void)::ftruncate(fd_, static_cast<off_t>(offset_));
    return false;
  }
  offset_ += static_cast<long long>(rows.size());
  rows_ += static_cast<long>(std::count(rows.begin(), rows.end(), '\n'));
  return true;
}

bool RecordStream::Sync() noexcept {
  if (fd_ < 0 || error_ != 0 || kind_ != OutputTarget::Kind::kReplace) return error_ == 0;
  if (::fsync(fd_) != 0 && errno != EINVAL) error_ = errno;
  return error_ == 0;
}

std::string RecordStream::FailureReason() const {
  std::string reason;
  switch (error_) {
    case 0: break;
    case ENOSPC: reason = "disk full"; break;
    case EFBIG: reason = "the file size limit was reached"; break;
    case EDQUOT: reason = "disk quota exceeded"; break;
    default:
      reason = Reason(error_);
      if (!reason.empty()) reason[0] = static_cast<char>(std::tolower(static_cast<unsigned char>(reason[0])));
  }
  return reason;
}

OutputLost RecordStream::Lost(long count, const std::string& what, const std::string& detail) const {
  const std::string more = detail.empty() ? "" : "; " + detail;
  return OutputLost(path_, "", fmt::format("{} after {} {}{}", FailureReason(), count, what, more));
}

void SendSummaryToStderr() {
  static std::once_flag once;
  std::call_once(once, [] {
    std::fflush(stdout);
    std::cout.flush();
    const int data = ::fcntl(STDOUT_FILENO, F_DUPFD_CLOEXEC, 3);
    if (data < 0 || ::dup2(STDERR_FILENO, STDOUT_FILENO) < 0) return;
    g_data_stdout = data;
  });
}

void WriteFileAtomically(const std::string& path, const std::string& content) {
  WriteFileAtomically(path, [&](std::ostream& out) { out << content; });
}

}  // namespace brachio::io
