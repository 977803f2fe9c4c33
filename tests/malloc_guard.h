#pragma once
/// @file A malloc guard for tests: counts heap allocations made while it is armed.
///
/// malloc_guard.cc replaces the global malloc, calloc, realloc, free (and the memalign family)
/// with functions that forward to glibc's __libc_* entry points, and replaces every form of
/// operator new/delete so that they go through the counting malloc. Link it into a test
/// executable of its own: it changes the allocator of the whole process.
///
///     brachio::testing::AllocationCounter counter;   // armed from here
///     ... code that must not allocate ...
///     const long n = counter.Stop();                 // disarmed; n allocations happened
///     EXPECT_EQ(n, 0);
///
/// Counting is process-wide (all threads) while any counter is armed.

namespace brachio::testing {

/// Allocations (malloc, calloc, realloc, aligned allocation, operator new) counted so far
/// while armed, since the process started.
long CountedAllocations() noexcept;

/// True once the replacement allocator has been called at least once (it is really linked in).
bool GuardInstalled() noexcept;

/// RAII: arms the guard on construction and disarms it on Stop() or destruction.
class AllocationCounter {
 public:
  AllocationCounter() noexcept;
  ~AllocationCounter();
  AllocationCounter(const AllocationCounter&) = delete;
  AllocationCounter& operator=(const AllocationCounter&) = delete;

  /// Disarms (once) and returns the allocations counted since construction.
  long Stop() noexcept;
  /// Allocations counted so far (while still armed, or up to Stop()).
  long count() const noexcept;

 private:
  long start_ = 0;
  long end_ = -1;
  bool armed_ = false;
};

}  // namespace brachio::testing
