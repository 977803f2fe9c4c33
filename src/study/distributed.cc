#include "brachio/study/distributed.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <exception>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <mutex>
#include <utility>
#include <thread>
#include <vector>

#ifdef BRACHIO_HAVE_MPI
#include <mpi.h>
#endif

namespace brachio::study {
namespace {

JobPlace g_place;
bool g_mpi_started = false;

// Hands out the items not yet done in increasing index order, until none is left, a stop is
// asked or an item failed (the first failure is kept, to be rethrown once the others are in).
class Dispenser {
 public:
  Dispenser(long count, const std::vector<bool>& done, const std::atomic<int>* stop)
      : count_(count), done_(done), stop_(stop) {}

  // Up to `most` next items into `out`; false when none is handed out.
  bool Take(long most, std::vector<long>& out) {
    std::lock_guard<std::mutex> lock(mutex_);
    out.clear();
    while (static_cast<long>(out.size()) < most && Next()) out.push_back(next_++);
    return !out.empty();
  }
  bool TakeOne(long& item) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!Next()) return false;
    item = next_++;
    return true;
  }
  void Fail(std::exception_ptr e) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!failure_) failure_ = std::move(e);
  }
  // No more items (the collector ended early).
  void Close() {
    std::lock_guard<std::mutex> lock(mutex_);
    closed_ = true;
  }
  void RethrowFailure() {
    if (failure_) std::rethrow_exception(failure_);
  }
  // The stop flag's value if it ended the handing out before the last item, else 0.
  int StoppedBy() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return stopped_by_;
  }

 private:
  // Moves past the items done before; whether the next one may be handed out (mutex held).
  bool Next() {
    while (next_ < count_ && !done_.empty() && done_[static_cast<std::size_t>(next_)]) ++next_;
    if (next_ >= count_ || failure_ || closed_) return false;
    const int stop = stop_ ? stop_->load() : 0;
    if (stop != 0) stopped_by_ = stop;
    return stop == 0;
  }

  mutable std::mutex mutex_;
  const long count_;
  const std::vector<bool>& done_;
  const std::atomic<int>* const stop_;
  long next_ = 0;
  std::exception_ptr failure_;
  bool closed_ = false;
  int stopped_by_ = 0;
};

// Results finished on worker threads, for the calling thread to collect as they come.
class Finished {
 public:
  using Batch = std::vector<std::pair<long, std::string>>;
  void Push(long i, std::string text) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      items_.emplace_back(i, std::move(text));
    }
    ready_.notify_one();
  }
  // One worker fewer; the last one's end wakes the collector.
  void WorkerEnded() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      --workers_;
    }
    ready_.notify_one();
  }
  void SetWorkers(int n) { workers_ = n; }
  // The results in (waiting up to `wait` for one); false once every worker ended and all are taken.
  bool Take(Batch& out, std::chrono::milliseconds wait) {
    std::unique_lock<std::mutex> lock(mutex_);
    ready_.wait_for(lock, wait, [this] { return !items_.empty() || workers_ == 0; });
    out.clear();
    out.swap(items_);
    return !out.empty() || workers_ > 0;
  }

 private:
  std::mutex mutex_;
  std::condition_variable ready_;
  Batch items_;
  int workers_ = 0;
};

// Hands each result to rank 0's collector, counts them, shows the progress and makes the
// estimate once; closes the handing out once the collector is done (WorkHooks::collector_done).
class Tally {
 public:
  Tally(long count, long todo, int threads, const std::function<void(long, const std::string&)>& collect,
        const std::function<void(long, long)>& progress, const WorkHooks& hooks, Dispenser& dispenser)
      : count_(count), todo_(todo), threads_(threads), collect_(collect), progress_(progress), hooks_(hooks),
        dispenser_(dispenser), measure_at_(std::min<long>(64, std::max<long>(1, todo / 10))),
        start_(std::chrono::steady_clock::now()) {}

  void Collect(long i, const std::string& result) {
    collect_(i, result);
    ++run_;
    if (!collector_ended_ && hooks_.collector_done && hooks_.collector_done()) {
      collector_ended_ = true;
      dispenser_.Close();
    }
    if (run_ == measure_at_ && run_ < todo_ && hooks_.estimate) {
      WorkEstimate e;
      e.total = count_;
      e.resumed = count_ - todo_;
      e.measured = run_;
      e.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
      e.left = todo_ - run_;
      e.threads = threads_;
      e.ranks = g_place.size;
      hooks_.estimate(e);
    }
  }
  // The progress, at most every 50 ms (and always at the end).
  void Show(bool last = false) {
    const auto now = std::chrono::steady_clock::now();
    if (!progress_ || (!last && now - shown_ < std::chrono::milliseconds(50))) return;
    shown_ = now;
    progress_(count_ - todo_ + run_, count_);
  }
  WorkEnd End() const {
    WorkEnd end;
    end.resumed = count_ - todo_;
    end.run = run_;
    end.stopped_by = dispenser_.StoppedBy();
    end.collector_ended = collector_ended_;
    return end;
  }

 private:
  const long count_, todo_;
  const int threads_;
  const std::function<void(long, const std::string&)>& collect_;
  const std::function<void(long, long)>& progress_;
  const WorkHooks& hooks_;
  Dispenser& dispenser_;
  const long measure_at_;
  const std::chrono::steady_clock::time_point start_;
  std::chrono::steady_clock::time_point shown_{};
  long run_ = 0;
  bool collector_ended_ = false;
};

// `threads` workers taking items one at a time from `dispenser` into `finished`; a failing item
// stops the handing out. Ended however the collector ends: the handing out closed, every
// worker joined (after the item it is on).
class Workers {
 public:
  Workers(int threads, Dispenser& dispenser, Finished& finished, const std::function<std::string(long)>& run)
      : dispenser_(dispenser) {
    finished.SetWorkers(threads);
    for (int k = 0; k < threads; ++k) {
      pool_.emplace_back([&dispenser, &finished, &run] {
        long i = 0;
        while (dispenser.TakeOne(i)) {
          try {
            finished.Push(i, run(i));
          } catch (...) {
            dispenser.Fail(std::current_exception());
          }
        }
        finished.WorkerEnded();
      });
    }
  }
  ~Workers() {
    dispenser_.Close();
    Join();
  }
  void Join() {
    for (std::thread& t : pool_) {
      if (t.joinable()) t.join();
    }
  }

 private:
  Dispenser& dispenser_;
  std::vector<std::thread> pool_;
};

long Remaining(long count, const std::vector<bool>& done) {
  return done.empty() ? count : static_cast<long>(std::count(done.begin(), done.end(), false));
}

#ifdef BRACHIO_HAVE_MPI
constexpr int kTagRequest = 1;  // worker → 0: the results of its last chunk, and a request for more
constexpr int kTagWork = 2;     // 0 → worker: the indices of its next chunk, none: stop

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

// A rank other than 0: asks rank 0 for chunks, runs each on its threads and sends the results
// back with the next request, until rank 0 sends none.
void ServeRank0(int threads, const std::function<std::string(long)>& run) {
  std::string payload;
  std::vector<long> items;
  for (;;) {
    MPI_Send(payload.data(), static_cast<int>(payload.size()), MPI_BYTE, 0, kTagRequest, MPI_COMM_WORLD);
    MPI_Status status;
    MPI_Probe(0, kTagWork, MPI_COMM_WORLD, &status);
    int n = 0;
    MPI_Get_count(&status, MPI_LONG, &n);
    items.resize(static_cast<std::size_t>(n));
    MPI_Recv(items.data(), n, MPI_LONG, 0, kTagWork, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
    if (items.empty()) return;
    std::vector<std::string> results(items.size());
    std::atomic<std::size_t> next{0};
    std::exception_ptr failure;
    std::mutex failed;
    const auto worker = [&] {
      for (std::size_t k = next++; k < items.size(); k = next++) {
        try {
          results[k] = run(items[k]);
        } catch (...) {
          std::lock_guard<std::mutex> lock(failed);
          if (!failure) failure = std::current_exception();
        }
      }
    };
    std::vector<std::thread> pool;
    for (int k = 1; k < threads; ++k) pool.emplace_back(worker);
    worker();
    for (std::thread& t : pool) t.join();
    if (failure) std::rethrow_exception(failure);  // this rank ends; mpirun ends the job
    payload.clear();
    for (std::size_t k = 0; k < items.size(); ++k) Append(payload, items[k], results[k]);
  }
}

WorkEnd RunAcrossRanks(long count, const std::vector<bool>& done, int threads, const std::function<std::string(long)>& run,
                       const std::function<void(long, const std::string&)>& collect,
                       const std::function<void(long, long)>& progress, const WorkHooks& hooks) {
  if (g_place.rank != 0) {
    ServeRank0(threads, run);
    WorkEnd end;
    end.here = false;
    return end;
  }
  // Rank 0: its threads take items from the same dispenser while this thread serves the other
  // ranks chunks (MPI stays on this thread: MPI_THREAD_FUNNELED). Chunks small enough that no
  // rank idles long at the end (1/64 of a share) and that a chunk's results stay small (at most
  // 64 items), large enough that messages stay few.
  const int size = g_place.size;
  const long todo = Remaining(count, done);
  const long chunk = std::clamp<long>(todo / (static_cast<long>(size) * threads * 64), 1, 64);
  Dispenser dispenser(count, done, hooks.stop);
  Finished finished;
  Tally tally(count, todo, threads, collect, progress, hooks, dispenser);
  Workers workers(threads, dispenser, finished, run);
  int stopped = 0;
  bool local = true;
  Finished::Batch batch;
  std::vector<long> items;
  while (stopped < size - 1 || local) {
    int flag = 0;
    MPI_Status status;
    if (stopped < size - 1) MPI_Iprobe(MPI_ANY_SOURCE, kTagRequest, MPI_COMM_WORLD, &flag, &status);
    if (flag) {
      int bytes = 0;
      MPI_Get_count(&status, MPI_BYTE, &bytes);
      std::string payload(static_cast<std::size_t>(bytes), '\0');
      MPI_Recv(payload.data(), bytes, MPI_BYTE, status.MPI_SOURCE, kTagRequest, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
      ForEachItem(payload, [&](long i, const std::string& r) { tally.Collect(i, r); });
      if (!dispenser.Take(chunk, items)) ++stopped;  // none: that rank stops
      MPI_Send(items.data(), static_cast<int>(items.size()), MPI_LONG, status.MPI_SOURCE, kTagWork, MPI_COMM_WORLD);
    }
    local = finished.Take(batch, std::chrono::milliseconds(flag ? 0 : 1));
    for (const auto& [i, r] : batch) tally.Collect(i, r);
    tally.Show();
    if (!flag && !local) std::this_thread::sleep_for(std::chrono::microseconds(200));  // only the other ranks work
  }
  workers.Join();
  tally.Show(true);
  dispenser.RethrowFailure();
  return tally.End();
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

WorkEnd RunItems(long count, const std::vector<bool>& done, int threads, const std::function<std::string(long)>& run,
                 const std::function<void(long, const std::string&)>& collect, const std::function<void(long, long)>& progress,
                 const WorkHooks& hooks) {
  threads = std::max(threads, 1);
#ifdef BRACHIO_HAVE_MPI
  if (g_place.size > 1) return RunAcrossRanks(count, done, threads, run, collect, progress, hooks);
#endif
  Dispenser dispenser(count, done, hooks.stop);
  Finished finished;
  Tally tally(count, Remaining(count, done), threads, collect, progress, hooks, dispenser);
  Workers workers(threads, dispenser, finished, run);
  Finished::Batch batch;
  while (finished.Take(batch, std::chrono::milliseconds(50))) {
    for (const auto& [i, r] : batch) tally.Collect(i, r);
    tally.Show();
  }
  workers.Join();
  tally.Show(true);
  dispenser.RethrowFailure();
  return tally.End();
}

}  // namespace brachio::study
