// Global allocator replacement that counts allocations while armed (see malloc_guard.h).
//
// malloc and friends forward to glibc's internal entry points (__libc_malloc etc.), which are
// exported for exactly this purpose, so there is no dlsym bootstrapping and no recursion.
// operator new/delete are replaced too and go through the counting malloc, so a C++
// allocation is counted once.

#include "malloc_guard.h"

#include <atomic>
#include <cerrno>
#include <cstddef>
#include <cstdlib>
#include <new>

extern "C" {
void* __libc_malloc(std::size_t size);
void __libc_free(void* ptr);
void* __libc_calloc(std::size_t count, std::size_t size);
void* __libc_realloc(void* ptr, std::size_t size);
void* __libc_memalign(std::size_t alignment, std::size_t size);
}

namespace {

std::atomic<int> g_armed{0};
std::atomic<long> g_count{0};
std::atomic<bool> g_called{false};

inline void Note() noexcept {
  g_called.store(true, std::memory_order_relaxed);
  if (g_armed.load(std::memory_order_relaxed) > 0) g_count.fetch_add(1, std::memory_order_relaxed);
}

void* AlignedAllocate(std::size_t alignment, std::size_t size) noexcept {
  Note();
  return __libc_memalign(alignment, size);
}

void* NewOrThrow(std::size_t size) {
  if (size == 0) size = 1;
  for (;;) {
    void* p = std::malloc(size);  // the counting malloc below
    if (p) return p;
    std::new_handler handler = std::get_new_handler();
    if (!handler) throw std::bad_alloc();
    handler();
  }
}

void* AlignedNewOrThrow(std::size_t size, std::align_val_t alignment) {
  if (size == 0) size = 1;
  const auto a = static_cast<std::size_t>(alignment);
  for (;;) {
    void* p = AlignedAllocate(a < sizeof(void*) ? sizeof(void*) : a, size);
    if (p) return p;
    std::new_handler handler = std::get_new_handler();
    if (!handler) throw std::bad_alloc();
    handler();
  }
}

}  // namespace

// --- C allocator ------------------------------------------------------------------------------
extern "C" {

void* malloc(std::size_t size) {
  Note();
  return __libc_malloc(size);
}

void free(void* ptr) { __libc_free(ptr); }

void* calloc(std::size_t count, std::size_t size) {
  Note();
  return __libc_calloc(count, size);
}

void* realloc(void* ptr, std::size_t size) {
  Note();
  return __libc_realloc(ptr, size);
}

void* memalign(std::size_t alignment, std::size_t size) { return AlignedAllocate(alignment, size); }

void* aligned_alloc(std::size_t alignment, std::size_t size) {
  return AlignedAllocate(alignment, size);
}

int posix_memalign(void** out, std::size_t alignment, std::size_t size) {
  if (alignment < sizeof(void*) || (alignment & (alignment - 1)) != 0) return EINVAL;
  void* p = AlignedAllocate(alignment, size);
  if (!p && size != 0) return ENOMEM;
  *out = p;
  return 0;
}

}  // extern "C"

// --- C++ allocator ----------------------------------------------------------------------------
void* operator new(std::size_t size) { return NewOrThrow(size); }
void* operator new[](std::size_t size) { return NewOrThrow(size); }
void* operator new(std::size_t size, const std::nothrow_t&) noexcept {
  try {
    return NewOrThrow(size);
  } catch (...) {
    return nullptr;
  }
}
void* operator new[](std::size_t size, const std::nothrow_t&) noexcept {
  try {
    return NewOrThrow(size);
  } catch (...) {
    return nullptr;
  }
}
void* operator new(std::size_t size, std::align_val_t a) { return AlignedNewOrThrow(size, a); }
void* operator new[](std::size_t size, std::align_val_t a) { return AlignedNewOrThrow(size, a); }
void* operator new(std::size_t size, std::align_val_t a, const std::nothrow_t&) noexcept {
  try {
    return AlignedNewOrThrow(size, a);
  } catch (...) {
    return nullptr;
  }
}
void* operator new[](std::size_t size, std::align_val_t a, const std::nothrow_t&) noexcept {
  try {
    return AlignedNewOrThrow(size, a);
  } catch (...) {
    return nullptr;
  }
}

void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t, const std::nothrow_t&) noexcept { std::free(p); }

// --- Counter API ------------------------------------------------------------------------------
namespace brachio::testing {

long CountedAllocations() noexcept { return g_count.load(); }

bool GuardInstalled() noexcept { return g_called.load(); }

AllocationCounter::AllocationCounter() noexcept : start_(g_count.load()), armed_(true) {
  g_armed.fetch_add(1);
}

AllocationCounter::~AllocationCounter() { Stop(); }

long AllocationCounter::Stop() noexcept {
  if (armed_) {
    g_armed.fetch_sub(1);
    end_ = g_count.load();
    armed_ = false;
  }
  return end_ - start_;
}

long AllocationCounter::count() const noexcept { return (armed_ ? g_count.load() : end_) - start_; }

}  // namespace brachio::testing
