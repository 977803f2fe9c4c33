#include "brachio/study/results_file.h"

#include <fmt/format.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <vector>

#include <unistd.h>

#include "brachio/common/error.h"
#include "brachio/io/hash.h"
#include "brachio/study/distributed.h"

namespace brachio::study {
namespace {

// The size of the file at `path`, 0 when there is none.
std::uintmax_t SizeOf(const std::string& path) {
  std::error_code ec;
  const std::uintmax_t size = std::filesystem::file_size(path, ec);
  return ec ? 0 : size;
}

// The length of `path` (of `size` bytes) up to and with its last newline, 0 when it has none:
// read backwards from its end a block at a time.
std::uintmax_t CompleteLength(const std::string& path, std::uintmax_t size) {
  std::ifstream in(path, std::ios::binary);
  std::string block(4096, '\0');
  for (std::uintmax_t end = size; end > 0 && in;) {
    const std::uintmax_t begin = end > block.size() ? end - block.size() : 0;
    in.seekg(static_cast<std::streamoff>(begin));
    in.read(block.data(), static_cast<std::streamsize>(end - begin));
    const std::size_t last = block.rfind('\n', static_cast<std::size_t>(end - begin - 1));
    if (last != std::string::npos) return begin + last + 1;
    end = begin;
  }
  return 0;
}

// The items of `path`'s complete lines, one line at a time (ResultsFile::ForEach on rank 0).
long ForEachLine(const std::string& path, const std::string& header, long count, const std::string& inputs,
                 const std::string& other, const std::string& remedy, const std::function<void(long, std::string)>& each) {
  if (io::ResolveOutput(path).kind != io::OutputTarget::Kind::kReplace) return 0;  // a device or FIFO: nothing to resume from
  std::ifstream in(path, std::ios::binary);
  std::string entry;
  if (!in || !std::getline(in, entry)) return 0;
  if (in.eof() || entry != header) {
    throw InputError(path, "", fmt::format("holds the results of {} ({} differ): {}", other, inputs, remedy));
  }
  long line = 1, items = 0;
  while (std::getline(in, entry) && !in.eof()) {  // a last line without its newline was cut short: not an item
    ++line;
    char* rest = nullptr;
    const long position = std::strtol(entry.c_str(), &rest, 10);
    if (rest == entry.c_str() || *rest != ' ' || position < 0 || position >= count) {
      throw InputError(path, fmt::format("line {}", line), fmt::format("expected '<position> <result>' with a position below {}", count));
    }
    each(position, std::string(rest + 1));
    ++items;
  }
  return items;
}

// Items handed on in index order: each waits until those before it are in.
class InOrder {
 public:
  explicit InOrder(const std::function<void(long, const std::string&)>& use) : use_(use) {}
  void Add(long i, std::string text) {
    if (i != next_) {
      waiting_.emplace(i, std::move(text));
      return;
    }
    use_(next_++, text);
    for (auto it = waiting_.begin(); it != waiting_.end() && it->first == next_; it = waiting_.erase(it)) {
      use_(next_++, it->second);
    }
  }

 private:
  const std::function<void(long, const std::string&)>& use_;
  std::map<long, std::string> waiting_;
  long next_ = 0;
};

}  // namespace

std::string ResultsHeader(const std::string& what, const std::string& key) {
  return fmt::format("# brachio {} results {}", what, io::Sha256Hex(key));
}

std::unique_ptr<ResultsFile> ResultsFile::OpenOnRank0(const std::string& path, const std::string& header) {
  std::unique_ptr<ResultsFile> file;
  std::string refused;  // rank 0's reason, shared: no rank may be left waiting for it
  if (Place().rank == 0) {
    try {
      file = std::make_unique<ResultsFile>(path, header);
    } catch (const InputError& e) {
      refused = e.message();
    }
  }
  if (!(refused = FromRank0(refused)).empty()) throw InputError(path, "", refused);
  return file;
}

long ResultsFile::ForEach(const std::string& path, const std::string& header, long count, const std::string& inputs,
                          const std::string& other, const std::string& remedy,
                          const std::function<void(long, std::string)>& each) {
  // Rank 0 reads (and alone appends later) and hands out the work: the other ranks need only
  // its verdict, so that all refuse the same file the same way.
  long items = 0;
  std::string field, refused;
  if (Place().rank == 0) {
    try {
      items = ForEachLine(path, header, count, inputs, other, remedy, each);
    } catch (const InputError& e) {
      field = e.field();
      refused = e.message();
    }
  }
  if (!(refused = FromRank0(refused)).empty()) throw InputError(path, FromRank0(field), refused);
  return items;
}

ResultsFile::ResultsFile(const std::string& path, const std::string& header)
    : path_(path), lock_(path, /*create=*/true) {  // the lock first: another run's file is never touched
  // Cut back to the last complete line, found from the file's end (the file can be large): a
  // last line cut short by a kill is dropped (and its item run again), and a file without even a
  // whole header line starts anew. A device or FIFO holds nothing to cut or resume from.
  const bool regular = io::ResolveOutput(path).kind == io::OutputTarget::Kind::kReplace;
  const std::uintmax_t size = regular ? SizeOf(path) : 0;
  const std::uintmax_t keep = size == 0 ? 0 : CompleteLength(path, size);
  const bool whole_header = keep > 0;
  if (keep != size && ::truncate(path.c_str(), static_cast<off_t>(keep)) != 0) {
    throw InputError(path, "", fmt::format("cannot write the results file: {}", std::strerror(errno)));
  }
  stream_.Open(path, io::RecordStream::Start::kAppend);
  if (!whole_header && !stream_.Write(header + "\n")) {
    throw InputError(path, "", fmt::format("cannot write the results file: {}", std::strerror(ENOSPC)));
  }
}

ResultsFile::~ResultsFile() = default;

void ResultsFile::Append(long position, const std::string& text) {
  if (stream_.Write(fmt::format("{} {}\n", position, text))) ++appended_;
}

io::OutputLost ResultsFile::Lost(long stored, long count) const {
  return io::OutputLost(path_, "", fmt::format("{}: {} of {} results are stored in it; run again with room to resume from them",
                                               stream_.FailureReason(), stored, count));
}

WorkEnd RunResumable(long count, int threads, const ResultsSpec& file, const std::function<std::string(long)>& run,
                     const std::function<void(long, const std::string&)>& use,
                     const std::function<void(long, long)>& progress, const WorkHooks& hooks) {
  std::vector<bool> done;  // one bit an item: the items the file holds
  long from_file = 0;
  InOrder in_order(use);
  std::unique_ptr<ResultsFile> results;
  if (!file.path.empty()) {
    done.assign(static_cast<std::size_t>(count), false);
    ResultsFile::ForEach(file.path, file.header, count, file.inputs, file.other, file.remedy,
                         [&](long i, std::string text) {
                           if (done[static_cast<std::size_t>(i)]) return;  // a repeated item: the first counts
                           done[static_cast<std::size_t>(i)] = true;
                           ++from_file;
                           in_order.Add(i, std::move(text));
                         });
    results = ResultsFile::OpenOnRank0(file.path, file.header);
  }
  WorkHooks stop_when_lost = hooks;  // a failed file takes no more: the work stops at once
  stop_when_lost.collector_done = [&] {
    return (results && results->failed()) || (hooks.collector_done && hooks.collector_done());
  };
  const WorkEnd end = RunItems(
      count, done, threads, run,
      [&](long i, const std::string& text) {
        if (results) results->Append(i, text);
        in_order.Add(i, text);
      },
      progress, stop_when_lost);
  if (results && results->failed()) throw results->Lost(results->appended() + from_file, count);
  return end;
}

}  // namespace brachio::study
