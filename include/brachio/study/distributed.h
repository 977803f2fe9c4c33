#pragma once
/// @file Independent work items on this process's threads, or across the ranks of an MPI job.
///
/// Launched by `mpirun -np N` (N > 1; Open MPI from Debian), the ranks share the items
/// dynamically: rank 0 hands out chunks of indices on request and gathers every result, while
/// its own threads work through chunks too; the other ranks run their chunks on their threads
/// and send the results back. Without mpirun (or with -np 1) there is no MPI at all: the items
/// run on the threads. Each item's result depends on its index alone, so the gathered results
/// are the same whatever the number of ranks and threads.
///
/// Only rank 0 gets the results (and writes outputs, shows progress); on the other ranks RunItems
/// returns `here` false, and they should then end quietly.

#include <atomic>
#include <functional>
#include <string>
#include <vector>

namespace brachio::study {

/// This process's place in an MPI job: rank 0 of 1 when not launched by mpirun.
struct JobPlace {
  int rank = 0;
  int size = 1;
};

/// Starts MPI when the process was launched by mpirun with more than one rank, else does
/// nothing. Call once, early in main (before threads start); EndMpi at exit.
JobPlace StartMpi(int* argc, char*** argv);
void EndMpi();
/// The place StartMpi found (rank 0 of 1 before it or without MPI).
JobPlace Place() noexcept;
/// Whether this build can run across MPI ranks.
bool MpiAvailable() noexcept;

/// Rank 0's `text` on every rank of an MPI job (a broadcast every rank must call at the same
/// point); `text` itself without MPI. What only rank 0 may read (a results file, which other
/// machines need not see) reaches the others this way, so that all ranks agree on it.
std::string FromRank0(const std::string& text);

/// The time left, measured on the first items of a run.
struct WorkEstimate {
  long total = 0;      ///< items in all
  long resumed = 0;    ///< items that were done before this run (taken from a results file)
  long measured = 0;   ///< items of this run finished when the estimate was made
  double seconds = 0;  ///< wall time they took, s
  long left = 0;       ///< items of this run still to finish
  int threads = 1;     ///< threads per rank
  int ranks = 1;
  /// Wall time per item with every thread and rank at work, s.
  double SecondsPerItem() const noexcept { return measured > 0 ? seconds / static_cast<double>(measured) : 0.0; }
  double SecondsLeft() const noexcept { return SecondsPerItem() * static_cast<double>(left); }
};

/// What a long run of items is told and tells while it works.
struct WorkHooks {
  /// When it holds a non-zero value (a stop signal's number, common/stop_signals.h), no more
  /// items are handed out; those in flight finish and are collected, then the run returns.
  const std::atomic<int>* stop = nullptr;
  /// Called once on rank 0's calling thread, when the first items have finished (64, or a
  /// tenth of the work when that is less) and items are still left.
  std::function<void(const WorkEstimate&)> estimate;
  /// Asked on rank 0's calling thread after each result is collected: once it returns true
  /// (the collector can keep no more, e.g. its results file failed), no more items are handed
  /// out, on any rank (the other ranks are sent no more chunks and end); those in flight finish
  /// and are collected, then the run returns with `collector_ended` set.
  std::function<bool()> collector_done;
};

/// How a run of items ended on this process.
struct WorkEnd {
  bool here = true;    ///< rank 0, which holds the results (false on the other ranks)
  long resumed = 0;    ///< items done before this run (taken from a results file)
  long run = 0;        ///< items this run finished and collected (rank 0)
  int stopped_by = 0;  ///< the stop flag's value when the run stopped before its end, else 0
  bool collector_ended = false;  ///< WorkHooks::collector_done ended the handing out (rank 0)
  bool stopped() const noexcept { return stopped_by != 0; }
  long done() const noexcept { return resumed + run; }
};

/// Runs the items 0 .. count − 1 that `done` does not mark (`done` empty: all of them), handed
/// out in increasing index order: `run(i)` computes item i's result as bytes (called on worker
/// threads, concurrently: it must be thread-safe); `collect(i, bytes)` receives each result on
/// rank 0's calling thread as it finishes (in about index order, not exactly: a caller can
/// write each to a results file as it comes); `progress(done, count)` is called there too
/// (`done` counts the items `done` marks). `threads` per rank. Memory stays bounded: an item's
/// bytes are held only from its end until collected, and each rank holds at most a chunk of
/// 64 items. An exception thrown by `run` stops the handing out; once the items in flight
/// are in, it is rethrown on the rank it was thrown on. A stop signal (`hooks.stop`) or the
/// collector's end (`hooks.collector_done`) stops it the same way, on every rank, and the run
/// returns.
WorkEnd RunItems(long count, const std::vector<bool>& done, int threads, const std::function<std::string(long)>& run,
                 const std::function<void(long, const std::string&)>& collect,
                 const std::function<void(long, long)>& progress = {}, const WorkHooks& hooks = {});

}  // namespace brachio::study
