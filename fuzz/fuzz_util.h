#pragma once
// Shared by the libFuzzer targets (fuzz/fuzz_*.cc): the contract every parser of user input
// keeps, and a file to hand path-taking readers their input.
//
// The contract: any input either parses or throws brachio::InputError. Another exception type,
// a crash, a sanitizer report or a hang is a bug; so is a broken invariant of an accepted value
// (Require), which aborts so that libFuzzer reports it and saves the input.

#include <sys/mman.h>
#include <unistd.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>
#include <typeinfo>

#include "brachio/common/error.h"

namespace brachio::fuzz {

[[noreturn]] inline void Fail(const char* what, const std::string& detail = "") {
  std::fprintf(stderr, "\n==brachio-fuzz== invariant broken: %s%s%s\n", what, detail.empty() ? "" : ": ",
               detail.c_str());
  std::fflush(stderr);
  std::abort();
}

/// Aborts with `what` unless `condition` holds.
inline void Require(bool condition, const char* what, const std::string& detail = "") {
  if (!condition) Fail(what, detail);
}

inline void RequireFinite(double value, const char* what) {
  if (!std::isfinite(value)) Fail("an accepted number is not finite", std::string(what) + " = " + std::to_string(value));
}

/// Runs `parse`. Returns true when it returned, false when it threw InputError (bad input);
/// any other exception aborts, naming its type and message.
template <class F>
bool ParsesOrRefuses(F&& parse, const char* what) {
  try {
    parse();
    return true;
  } catch (const InputError&) {
    return false;
  } catch (const std::exception& e) {
    Fail(what, std::string("threw ") + typeid(e).name() + " (not brachio::InputError): " + e.what());
  } catch (...) {
    Fail(what, "threw a non-std::exception");
  }
}

/// Runs `f`, which must not throw at all (an accepted value re-checked, re-written, re-read).
template <class F>
void MustNotThrow(F&& f, const char* what) {
  try {
    f();
  } catch (const std::exception& e) {
    Fail(what, std::string("threw ") + typeid(e).name() + ": " + e.what());
  } catch (...) {
    Fail(what, "threw a non-std::exception");
  }
}

/// An in-memory file (memfd) holding one input at a time, for readers that take a path. Opening
/// its path gives a fresh read position each time.
class InputFile {
 public:
  InputFile() {
    fd_ = static_cast<int>(::memfd_create("brachio-fuzz-input", 0));
    if (fd_ < 0) Fail("memfd_create failed");
    path_ = "/proc/self/fd/" + std::to_string(fd_);
  }
  InputFile(const InputFile&) = delete;
  InputFile& operator=(const InputFile&) = delete;

  /// Replaces the file's bytes with `data`; returns its path.
  const std::string& Write(const std::uint8_t* data, std::size_t size) {
    if (::ftruncate(fd_, 0) != 0) Fail("ftruncate failed");
    std::size_t done = 0;
    while (done < size) {
      const ssize_t n = ::pwrite(fd_, data + done, size - done, static_cast<off_t>(done));
      if (n <= 0) Fail("pwrite failed");
      done += static_cast<std::size_t>(n);
    }
    return path_;
  }

 private:
  int fd_ = -1;
  std::string path_;
};

}  // namespace brachio::fuzz
