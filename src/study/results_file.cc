#include "brachio/study/results_file.h"

#include <fmt/format.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <vector>

#include <sys/file.h>

#include "brachio/common/error.h"
#include "brachio/io/hash.h"
#include "brachio/study/distributed.h"

namespace brachio::study {
namespace {

std::string ReadAll(const std::string& path) {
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

ResultsFile::ResultsFile(const std::string& path, const std::string& header) {
  const std::string text = ReadAll(path);
  const std::size_t last = text.rfind('\n');
  const std::string keep = text.empty() || last == std::string::npos ? header + "\n" : text.substr(0, last + 1);
  if (keep != text) {
    std::FILE* f = std::fopen(path.c_str(), "wb");
    if (!f) throw InputError(path, "", fmt::format("cannot write the results file: {}", std::strerror(errno)));
    std::fputs(keep.c_str(), f);
    std::fclose(f);
  }
  file_ = std::fopen(path.c_str(), "ab");
  if (!file_) throw InputError(path, "", fmt::format("cannot append to the results file: {}", std::strerror(errno)));
  // One writer at a time: a run still going (an MPI rank left over when mpirun was killed, a
  // second terminal) holds the lock until it ends, however it ends.
  if (::flock(::fileno(file_), LOCK_EX | LOCK_NB) != 0) {
    std::fclose(file_);
    file_ = nullptr;
    throw InputError(path, "", "another run is appending to this results file; wait for it to end or stop it");
  }
}

ResultsFile::~ResultsFile() {
  if (file_) std::fclose(file_);
}

void ResultsFile::Append(long position, const std::string& text) {
  std::fputs(fmt::format("{} {}\n", position, text).c_str(), file_);
  std::fflush(file_);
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
  return RunItems(
      static_cast<long>(missing.size()), threads, [&](long k) { return run(missing[static_cast<std::size_t>(k)]); },
      [&](long k, const std::string& text) {
        const long i = missing[static_cast<std::size_t>(k)];
        use(i, text);
        if (results) results->Append(i, text);
      },
      progress ? std::function<void(long, long)>([&](long done, long) { progress(from_file + done, count); })
               : std::function<void(long, long)>());
}

}  // namespace brachio::study
