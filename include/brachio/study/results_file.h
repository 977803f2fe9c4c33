#pragma once
/// @file Append-only results files, for work that can be killed and resumed: a header line
/// naming what the results are of (a hash of every input), then one line per finished item,
/// "<position> <text>", appended and flushed as each item finishes. Started again with the same
/// inputs, the work reads the file, skips the items it holds (a last line cut short by a kill
/// is not one, and is run again) and appends the rest; the results, gathered by position, are
/// then the same as an uninterrupted run's. A file of other inputs is refused.

#include <cstdio>
#include <functional>
#include <map>
#include <memory>
#include <string>

namespace brachio::study {

class ResultsFile {
 public:
  /// The items of `path`'s complete lines, by position (none if the file does not exist).
  /// Throws InputError(path) if its header is not `header` (`inputs` says what the hash covers,
  /// for the message) or a position is outside [0, count). Under MPI every rank must call it
  /// at the same point: rank 0 reads the file and the others receive its bytes.
  /// `other` and `remedy` word the refusal ("holds the results of <other> (<inputs> differ):
  /// <remedy>").
  static std::map<long, std::string> Read(const std::string& path, const std::string& header, long count,
                                          const std::string& inputs, const std::string& other = "other work",
                                          const std::string& remedy = "remove it or name another results file");

  /// Opens `path` for appending, cut back to its last complete line, or new with `header`.
  /// Throws InputError(path) with the OS reason when it cannot be written, or when another
  /// process holds it open for appending (an exclusive lock, released however that one ends).
  ResultsFile(const std::string& path, const std::string& header);
  ~ResultsFile();
  ResultsFile(const ResultsFile&) = delete;
  ResultsFile& operator=(const ResultsFile&) = delete;

  /// Opens the file on rank 0 (the only writer), null on the other ranks. Every rank must call
  /// it at the same point: when rank 0 cannot open the file, every rank throws the same
  /// InputError(path), so that no rank is left waiting for a rank that stopped.
  static std::unique_ptr<ResultsFile> OpenOnRank0(const std::string& path, const std::string& header);

  /// Appends one finished item and flushes it.
  void Append(long position, const std::string& text);

 private:
  std::FILE* file_ = nullptr;
};

/// "# brachio <what> results <sha256 of key>".
std::string ResultsHeader(const std::string& what, const std::string& key);

/// The results file of resumable work, and how its refusal words what differs (ResultsFile::Read).
struct ResultsSpec {
  std::string path;    ///< "" for none: every item runs and nothing is kept
  std::string header;  ///< ResultsHeader of the work's inputs
  std::string inputs;  ///< what the header's hash covers
  std::string other = "other work";
  std::string remedy = "remove it or name another results file";
};

/// Items 0 .. count − 1 on the threads and ranks (RunItems), resumed from and appended to the
/// results file `file`: `use(i, text)` takes on rank 0 first each item the file holds, then each
/// item run as it finishes (appended to the file as it comes); `progress(done, count)` counts
/// the items taken from the file as done. `resumed` (when given) receives how many the file
/// held. Returns true on rank 0, false on the others. Throws InputError(file.path) as
/// ResultsFile::Read and OpenOnRank0 do. Under MPI every rank must call it at the same point.
bool RunResumable(long count, int threads, const ResultsSpec& file, const std::function<std::string(long)>& run,
                  const std::function<void(long, const std::string&)>& use,
                  const std::function<void(long, long)>& progress = {}, long* resumed = nullptr);

}  // namespace brachio::study
