#include "brachio/study/distributed.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <mutex>
#include <thread>
#include <vector>

#ifdef BRACHIO_HAVE_MPI
#include <mpi.h>
#endif

namespace brachio::study {
namespace {

JobPlace g_place;
bool g_mpi_started = false;

// Indices of items finished on worker threads, for the calling thread to collect as they come.
class Finished {
 public:
  void Push(long i) {
    std::lock_guard<std::mutex> lock(mutex_);
    items_.push_back(i);
  }
  std::vector<long> Take() {
    std::lock_guard<std::mutex> lock(mutex_);
    std::vector<long> out;
    out.swap(items_);
    return out;
  }

 private:
  std::mutex mutex_;
  std::vector<long> items_;
};

// Runs items [begin, end) on `threads` threads into results[i − offset], each announced in
// `finished` (when given) once its result is stored.
void RunRange(long begin, long end, int threads, const std::function<std::string(long)>& run,
              std::vector<std::string>& results, long offset, Finished* finished) {
  std::atomic<long> next{begin};
  const auto worker = [&] {
    for (long i = next++; i < end; i = next++) {
      results[static_cast<std::size_t>(i - offset)] = run(i);
      if (finished) finished->Push(i);
    }
  };
  std::vector<std::thread> pool;
  for (int k = 1; k < threads; ++k) pool.emplace_back(worker);
  worker();
  for (std::thread& t : pool) t.join();
}

#ifdef BRACHIO_HAVE_MPI
constexpr int kTagRequest = 1;  // worker → 0: the results of its last chunk, and a request for more
constexpr int kTagWork = 2;     // 0 → worker: the next chunk [begin, end), or begin < 0: stop

// Results of a chunk as bytes: per item its index and length (8 bytes each), then its bytes.
void Append(std::string& out, long index, const std::string& bytes) {
  const std::int64_t header[2] = {static_cast<std::int64_t>(index), static_cast<std::int64_t>(bytes.size())};
  out.append(reinterpret_cast<const char*>(header), sizeof header);
  out += bytes;
}

template <class F>
void ForEachItem(const std::string& payload, F&& f) {
  std::size_t at = 0;
  while (at + 16 <= payload.size()) {
    std::int64_t header[2];
    std::memcpy(header, payload.data() + at, sizeof header);
    at += sizeof header;
    f(static_cast<long>(header[0]), payload.substr(at, static_cast<std::size_t>(header[1])));
    at += static_cast<std::size_t>(header[1]);
  }
}

bool RunAcrossRanks(long count, int threads, const std::function<std::string(long)>& run,
                    const std::function<void(long, const std::string&)>& collect,
                    const std::function<void(long, long)>& progress) {
  const int size = g_place.size;
  // Chunks small enough that no rank idles long at the end (1/64 of a share), large enough
  // that messages stay few.
  const long chunk = std::max<long>(1, count / (static_cast<long>(size) * std::max(threads, 1) * 64));
  if (g_place.rank != 0) {
    std::string payload;
    for (;;) {
      MPI_Send(payload.data(), static_cast<int>(payload.size()), MPI_BYTE, 0, kTagRequest, MPI_COMM_WORLD);
      long range[2] = {-1, -1};
      MPI_Recv(range, 2, MPI_LONG, 0, kTagWork, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
      if (range[0] < 0) return false;
      std::vector<std::string> results(static_cast<std::size_t>(range[1] - range[0]));
      RunRange(range[0], range[1], threads, run, results, range[0], nullptr);
      payload.clear();
      for (long i = range[0]; i < range[1]; ++i) Append(payload, i, results[static_cast<std::size_t>(i - range[0])]);
    }
  }
  // Rank 0: its threads work through chunks from the same dispenser while this thread serves
  // the other ranks (MPI stays on this thread: MPI_THREAD_FUNNELED).
  std::vector<std::string> results(static_cast<std::size_t>(count));
  std::mutex dispenser;
  long next = 0;
  const auto take = [&](long* begin, long* end) {
    std::lock_guard<std::mutex> lock(dispenser);
    *begin = next;
    *end = std::min(count, next + chunk);
    next = *end;
    return *begin < *end;
  };
  Finished finished;
  long collected = 0;
  const auto local = [&] {
    long begin = 0, end = 0;
    while (take(&begin, &end)) {
      for (long i = begin; i < end; ++i) {
        results[static_cast<std::size_t>(i)] = run(i);
        finished.Push(i);
      }
    }
  };
  std::vector<std::thread> pool;
  for (int k = 0; k < std::max(threads, 1); ++k) pool.emplace_back(local);
  int stopped = 0;
  auto last_progress = std::chrono::steady_clock::now();
  while (stopped < size - 1) {
    int flag = 0;
    MPI_Status status;
    MPI_Iprobe(MPI_ANY_SOURCE, kTagRequest, MPI_COMM_WORLD, &flag, &status);
    if (!flag) {
      std::this_thread::sleep_for(std::chrono::microseconds(200));
    } else {
      int bytes = 0;
      MPI_Get_count(&status, MPI_BYTE, &bytes);
      std::string payload(static_cast<std::size_t>(bytes), '\0');
      MPI_Recv(payload.data(), bytes, MPI_BYTE, status.MPI_SOURCE, kTagRequest, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
      ForEachItem(payload, [&](long i, const std::string& r) {
        collect(i, r);
        ++collected;
      });
      long range[2] = {-1, -1};
      if (!take(&range[0], &range[1])) {
        range[0] = range[1] = -1;
        ++stopped;
      }
      MPI_Send(range, 2, MPI_LONG, status.MPI_SOURCE, kTagWork, MPI_COMM_WORLD);
    }
    for (const long i : finished.Take()) {
      collect(i, results[static_cast<std::size_t>(i)]);
      ++collected;
    }
    const auto now = std::chrono::steady_clock::now();
    if (progress && now - last_progress > std::chrono::milliseconds(100)) {
      progress(collected, count);
      last_progress = now;
    }
  }
  for (std::thread& t : pool) t.join();
  for (const long i : finished.Take()) collect(i, results[static_cast<std::size_t>(i)]);
  if (progress) progress(count, count);
  return true;
}
#endif

}  // namespace

bool MpiAvailable() noexcept {
#ifdef BRACHIO_HAVE_MPI
  return true;
#else
  return false;
#endif
}

JobPlace StartMpi(int* argc, char*** argv) {
#ifdef BRACHIO_HAVE_MPI
  // Only under mpirun with more than one rank: a plain run never touches MPI.
  const char* size = std::getenv("OMPI_COMM_WORLD_SIZE");
  if (size && std::atoi(size) > 1) {
    int provided = 0;
    MPI_Init_thread(argc, argv, MPI_THREAD_FUNNELED, &provided);
    g_mpi_started = true;
    MPI_Comm_rank(MPI_COMM_WORLD, &g_place.rank);
    MPI_Comm_size(MPI_COMM_WORLD, &g_place.size);
  }
#else
  (void)argc;
  (void)argv;
#endif
  return g_place;
}

void EndMpi() {
#ifdef BRACHIO_HAVE_MPI
  if (g_mpi_started) MPI_Finalize();
  g_mpi_started = false;
#endif
}

JobPlace Place() noexcept { return g_place; }

std::string FromRank0(const std::string& text) {
#ifdef BRACHIO_HAVE_MPI
  if (g_place.size > 1) {
    long long size = static_cast<long long>(text.size());
    MPI_Bcast(&size, 1, MPI_LONG_LONG, 0, MPI_COMM_WORLD);
    std::string out = g_place.rank == 0 ? text : std::string(static_cast<std::size_t>(size), '\0');
    if (size > 0) MPI_Bcast(out.data(), static_cast<int>(size), MPI_BYTE, 0, MPI_COMM_WORLD);
    return out;
  }
#endif
  return text;
}

bool RunItems(long count, int threads, const std::function<std::string(long)>& run,
              const std::function<void(long, const std::string&)>& collect, const std::function<void(long, long)>& progress) {
#ifdef BRACHIO_HAVE_MPI
  if (g_place.size > 1) return RunAcrossRanks(count, threads, run, collect, progress);
#endif
  std::vector<std::string> results(static_cast<std::size_t>(count));
  Finished finished;
  std::atomic<bool> all_done{false};
  std::thread runner([&] {
    RunRange(0, count, threads, run, results, 0, &finished);
    all_done = true;
  });
  long collected = 0;
  for (;;) {
    const bool last = all_done.load();
    for (const long i : finished.Take()) {
      collect(i, results[static_cast<std::size_t>(i)]);
      ++collected;
    }
    if (last) break;
    if (progress) progress(collected, count);
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  runner.join();
  if (progress) progress(count, count);
  return true;
}

}  // namespace brachio::study
