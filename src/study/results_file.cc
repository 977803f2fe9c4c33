#include "brachio/study/results_file.h"

#include <fmt/format.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <vector>

#include <unistd.h>

#include "brachio/common/error.h"
#include "brachio/io/hash.h"
#include "brachio/study/distributed.h"

namespace brachio::study {
namespace {

// What a results file holds; "" for none, and for a device or FIFO (nothing to resume from).
std::string ReadAll(const std::string& path) {
  if (io::ResolveOutput(path).kind != io::OutputTarget::Kind::kReplace) return "";
  std::ifstream in(path, std::ios::binary);
  if (!in) return "";
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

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

std::map<long, std::string> ResultsFile::Read(const std::string& path, const std::string& header, long count,
                                              const std::string& inputs, const std::string& other,
                                              const std::string& remedy) {
  std::map<long, std::string> items;
  // Rank 0 reads (and alone appends later); every rank parses its bytes, so all agree on what
  // is done, and refuse the same file the same way.
  std::string text, refused;
  if (Place().rank == 0) {
    try {
      text = ReadAll(path);
    } catch (const InputError& e) {
      refused = e.message();
    }
  }
  if (!(refused = FromRank0(refused)).empty()) throw InputError(path, "", refused);
  text = FromRank0(text);
  if (text.empty()) return items;
  const std::size_t first = text.find('\n');
  if (first == std::string::npos || text.compare(0, first, header) != 0) {
    throw InputError(path, "",
                     fmt::format("holds the results of {} ({} differ): {}", other, inputs, remedy));
  }
  long line = 1;
  std::size_t at = first + 1;
  for (std::size_t end = text.find('\n', at); end != std::string::npos; at = end + 1, end = text.find('\n', at)) {
    ++line;
    const std::string entry = text.substr(at, end - at);
    char* rest = nullptr;
    const long position = std::strtol(entry.c_str(), &rest, 10);
    if (rest == entry.c_str() || *rest != ' ' || position < 0 || position >= count) {
      throw InputError(path, fmt::format("line {}", line), fmt::format("expected '<position> <result>' with a position below {}", count));
    }
    items[position] = std::string(rest + 1);
  }
  return items;
}

ResultsFile::ResultsFile(const std::string& path, const std::string& header)
    : path_(path), lock_(path, /*create=*/true) {  // the lock first: another run's file is never touched
  const std::string text = ReadAll(path);
  const std::size_t last = text.rfind('\n');
  const bool whole_header = !text.empty() && last != std::string::npos;
  // A last line cut short by a kill is dropped (and its item run again); a file without even a
  // whole header line starts anew.
  const std::size_t keep = whole_header ? last + 1 : 0;
  if (keep != text.size() && ::truncate(path.c_str(), static_cast<off_t>(keep)) != 0) {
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

bool RunResumable(long count, int threads, const ResultsSpec& file, const std::function<std::string(long)>& run,
                  const std::function<void(long, const std::string&)>& use,
                  const std::function<void(long, long)>& progress, long* resumed) {
  std::vector<char> have(static_cast<std::size_t>(count), 0);
  long from_file = 0;
  std::unique_ptr<ResultsFile> results;
  if (!file.path.empty()) {
    const auto held = ResultsFile::Read(file.path, file.header, count, file.inputs, file.other, file.remedy);
    for (const auto& [i, text] : held) {
      use(i, text);
      have[static_cast<std::size_t>(i)] = 1;
      ++from_file;
    }
    results = ResultsFile::OpenOnRank0(file.path, file.header);
  }
  if (resumed) *resumed = from_file;
  std::vector<long> missing;
  for (long i = 0; i < count; ++i) {
    if (!have[static_cast<std::size_t>(i)]) missing.push_back(i);
  }
  const bool here = RunItems(
      static_cast<long>(missing.size()), threads, [&](long k) { return run(missing[static_cast<std::size_t>(k)]); },
      [&](long k, const std::string& text) {
        const long i = missing[static_cast<std::size_t>(k)];
        use(i, text);
        if (results) results->Append(i, text);
      },
      progress ? std::function<void(long, long)>([&](long done, long) { progress(from_file + done, count); })
               : std::function<void(long, long)>());
  if (results && results->failed()) throw results->Lost(from_file + results->appended(), count);
  return here;
}

}  // namespace brachio::study
