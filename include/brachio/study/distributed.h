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
/// Only rank 0 gets the results (and writes outputs, shows progress); RunItems returns false on
/// the other ranks, which should then end quietly.

#include <functional>
#include <string>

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

/// Runs items 0 .. count − 1: `run(i)` computes item i's result as bytes (called on worker
/// threads, concurrently: it must be thread-safe); `collect(i, bytes)` receives each result on
/// rank 0's calling thread as it finishes (in no particular order: a caller can write each to a
/// results file as it comes); `progress(done, count)` is called there too. `threads` per rank.
/// Returns true on rank 0, false on the others.
bool RunItems(long count, int threads, const std::function<std::string(long)>& run,
              const std::function<void(long, const std::string&)>& collect,
              const std::function<void(long, long)>& progress = {});

}  // namespace brachio::study
