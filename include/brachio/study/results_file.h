#pragma once
/// @file Append-only results files, for work that can be killed and resumed: a header line
/// naming what the results are of (a hash of every input), then one line per finished item,
/// "<position> <text>", appended and flushed as each item finishes. Started again with the same
/// inputs, the work reads the file, skips the items it holds (a last line cut short by a kill
/// is not one, and is run again) and appends the rest; the results, gathered by position, are
/// then the same as an uninterrupted run's. A file of other inputs is refused.
///
/// The file is a streamed record output (io/atomic_file.h): a regular file (or a symlink's
/// target) written in place under its lock, so that a second run into it is refused before it
/// touches it; a device or FIFO written directly (nothing to resume from). When the disk fills,
/// the file ends on its last whole line and the work says how many results it holds.

#include <functional>
#include <memory>
#include <string>

#include "brachio/io/atomic_file.h"
#include "brachio/study/distributed.h"

namespace brachio::study {

class ResultsFile {
 public:
  /// Calls `each(position, text)` for the items of `path`'s complete lines, in the file's order,
  /// reading it line by line (none if the file does not exist); returns how many. Throws
  /// InputError(path) if its header is not `header` (`inputs` says what the hash covers, for
  /// the message) or a position is outside [0, count). Under MPI every rank must call it at the
  /// same point: rank 0 reads the file and alone calls `each`; every rank throws its refusal.
  /// `other` and `remedy` word the refusal ("holds the results of <other> (<inputs> differ):
  /// <remedy>").
  static long ForEach(const std::string& path, const std::string& header, long count, const std::string& inputs,
                      const std::string& other, const std::string& remedy,
                      const std::function<void(long, std::string)>& each);

  /// Opens `path` for appending, cut back to its last complete line, or new with `header`.
  /// Throws InputError(path) with the OS reason when it cannot be written, or when another
  /// process is writing it (io::OutputLock, released however that one ends), before touching it.
  ResultsFile(const std::string& path, const std::string& header);
  ~ResultsFile();
  ResultsFile(const ResultsFile&) = delete;
  ResultsFile& operator=(const ResultsFile&) = delete;

  /// Opens the file on rank 0 (the only writer), null on the other ranks. Every rank must call
  /// it at the same point: when rank 0 cannot open the file, every rank throws the same
  /// InputError(path), so that no rank is left waiting for a rank that stopped.
  static std::unique_ptr<ResultsFile> OpenOnRank0(const std::string& path, const std::string& header);

  /// Appends one finished item, written whole at once. After a failed write (a full disk)
  /// nothing more is appended and failed() says so.
  void Append(long position, const std::string& text);
  bool failed() const noexcept { return stream_.failed(); }
  /// Items appended whole by this object.
  long appended() const noexcept { return appended_; }
  /// The error for a failed file: "<path>: disk full after <stored> of <count> results were
  /// stored; ...".
  io::OutputLost Lost(long stored, long count) const;

 private:
  std::string path_;
  io::OutputLock lock_;
  io::RecordStream stream_;
  long appended_ = 0;
};

/// "# brachio <what> results <sha256 of key>".
std::string ResultsHeader(const std::string& what, const std::string& key);

/// The results file of resumable work, and how its refusal words what differs (ResultsFile::ForEach).
struct ResultsSpec {
  std::string path;    ///< "" for none: every item runs and nothing is kept
  std::string header;  ///< ResultsHeader of the work's inputs
  std::string inputs;  ///< what the header's hash covers
  std::string other = "other work";
  std::string remedy = "remove it or name another results file";
};

/// Items 0 .. count − 1 on the threads and ranks (RunItems), resumed from and appended to the
/// results file `file`: on rank 0 `use(i, text)` takes every item in index order, each from the
/// file or as it is run (each run item is appended to the file as it finishes, before it is
/// used); `progress(done, count)` counts the items taken from the file as done. Memory stays
/// bounded whatever `count`: the file is read line by line and items wait to be used only
/// while an item before them is still running (or missing from the file). `hooks` as RunItems:
/// stopped, the items in flight are appended and the run returns with `stopped_by` set (the
/// items after the first missing one are then in the file, not used). Returns `here` true on
/// rank 0. Throws InputError(file.path) as ResultsFile::ForEach and OpenOnRank0 do. Under MPI
/// every rank must call it at the same point. When the file fails (a full disk or a file size
/// limit), the work stops at once (WorkHooks::collector_done): no more items are handed out on
/// any rank, those in flight finish but their results are lost with the file, and rank 0 throws
/// io::OutputLost(file.path) saying how many results the file holds (whole lines: a run with
/// room resumes from them).
WorkEnd RunResumable(long count, int threads, const ResultsSpec& file, const std::function<std::string(long)>& run,
                     const std::function<void(long, const std::string&)>& use,
                     const std::function<void(long, long)>& progress = {}, const WorkHooks& hooks = {});

}  // namespace brachio::study
