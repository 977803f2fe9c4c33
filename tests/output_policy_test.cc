// Outputs never destroy (io/atomic_file.h): a regular file is replaced whole, a symlink is
// written through and stays a link, a character device or a FIFO is written directly and stays
// what it is, anything else is refused; the same for a command's -o and --plot. One writer at a
// time (a lock beside the file), streamed records ending on whole rows when a write fails, and
// the leftover temporaries of a killed run removed by the next.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <thread>

#include "brachio/common/error.h"
#include "brachio/io/atomic_file.h"
#include "brachio/study/results_file.h"
#include "cli_harness.h"

namespace {

namespace fs = std::filesystem;
using brachio::InputError;
using brachio::io::OutputLock;
using brachio::io::RecordStream;
using brachio::io::WriteFileAtomically;

// A child process that runs `hold` (taking a lock), says so through a pipe, and waits until the
// parent closes its end; Release() lets it end and reaps it.
class Holder {
 public:
  explicit Holder(const std::function<void()>& hold) {
    int ready[2], release[2];
    if (::pipe(ready) != 0 || ::pipe(release) != 0) return;
    pid_ = ::fork();
    if (pid_ == 0) {
      ::close(ready[0]);
      ::close(release[1]);
      char ok = 1;
      try {
        hold();
      } catch (...) {
        ok = 0;
      }
      (void)!::write(ready[1], &ok, 1);
      char c;
      (void)!::read(release[0], &c, 1);  // until the parent closes it
      ::_exit(0);
    }
    ::close(ready[1]);
    ::close(release[0]);
    release_ = release[1];
    char ok = 0;
    held_ = ::read(ready[0], &ok, 1) == 1 && ok == 1;
    ::close(ready[0]);
  }
  ~Holder() { Release(); }
  bool held() const { return held_; }
  void Release() {
    if (release_ >= 0) ::close(release_);
    release_ = -1;
    if (pid_ > 0) ::waitpid(pid_, nullptr, 0);
    pid_ = -1;
  }

 private:
  pid_t pid_ = -1;
  int release_ = -1;
  bool held_ = false;
};

// A pid that was a process's and is no longer (a child that ended and was reaped).
pid_t EndedPid() {
  const pid_t pid = ::fork();
  if (pid == 0) ::_exit(0);
  ::waitpid(pid, nullptr, 0);
  return pid;
}

class OutputPolicy : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("brachio-output-" + std::to_string(::getpid()) + "-" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_ / "elsewhere");
  }
  void TearDown() override { fs::remove_all(dir_); }
  // The folder holds only `names` (no temporary left behind).
  void ExpectOnly(const fs::path& folder, std::vector<std::string> names) {
    std::vector<std::string> found;
    for (const auto& e : fs::directory_iterator(folder)) found.push_back(e.path().filename().string());
    std::sort(found.begin(), found.end());
    std::sort(names.begin(), names.end());
    EXPECT_EQ(found, names);
  }
  // A character device like /dev/null (1, 3), made in the test's folder; false where the
  // process may not make one (not root).
  bool MakeNullDevice(const fs::path& path) { return ::mknod(path.c_str(), S_IFCHR | 0666, makedev(1, 3)) == 0; }
  fs::path dir_;
};

TEST_F(OutputPolicy, ARegularFileIsReplacedWhole) {
  brachio::testing::WriteText(dir_ / "out.csv", "old\n");
  WriteFileAtomically((dir_ / "out.csv").string(), "new\n");
  EXPECT_EQ(brachio::testing::ReadText(dir_ / "out.csv"), "new\n");
  ExpectOnly(dir_, {"elsewhere", "out.csv"});
}

TEST_F(OutputPolicy, ASymlinkIsWrittenThroughAndStaysALink) {
  brachio::testing::WriteText(dir_ / "elsewhere/target.csv", "old\n");
  fs::create_symlink("elsewhere/target.csv", dir_ / "link.csv");  // relative, into another folder
  WriteFileAtomically((dir_ / "link.csv").string(), "new\n");
  EXPECT_TRUE(fs::is_symlink(fs::symlink_status(dir_ / "link.csv")));
  EXPECT_EQ(brachio::testing::ReadText(dir_ / "elsewhere/target.csv"), "new\n");
  ExpectOnly(dir_ / "elsewhere", {"target.csv"});
  // A dangling link: the file is made where it points, the link kept.
  fs::create_symlink(dir_ / "elsewhere/made.csv", dir_ / "dangling.csv");
  WriteFileAtomically((dir_ / "dangling.csv").string(), "made\n");
  EXPECT_TRUE(fs::is_symlink(fs::symlink_status(dir_ / "dangling.csv")));
  EXPECT_EQ(brachio::testing::ReadText(dir_ / "elsewhere/made.csv"), "made\n");
}

TEST_F(OutputPolicy, ACharacterDeviceIsWrittenDirectlyAndStaysADevice) {
  const fs::path node = dir_ / "null";
  if (!MakeNullDevice(node)) GTEST_SKIP() << "mknod needs root";
  WriteFileAtomically(node.string(), "discarded\n");
  EXPECT_TRUE(fs::is_character_file(fs::symlink_status(node)));
  ExpectOnly(dir_, {"elsewhere", "null"});
}

TEST_F(OutputPolicy, AFifoIsWrittenDirectlyToItsReader) {
  const fs::path fifo = dir_ / "pipe";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  std::string received;
  std::thread reader([&] {
    std::ifstream in(fifo, std::ios::binary);
    received.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  });
  WriteFileAtomically(fifo.string(), "through the pipe\n");
  reader.join();
  EXPECT_EQ(received, "through the pipe\n");
  EXPECT_TRUE(fs::is_fifo(fs::symlink_status(fifo)));
  ExpectOnly(dir_, {"elsewhere", "pipe"});
}

TEST_F(OutputPolicy, ADirectoryOrAMissingFolderIsRefusedNamingThePath) {
  try {
    WriteFileAtomically((dir_ / "elsewhere").string(), "x");
    ADD_FAILURE() << "a directory was written";
  } catch (const InputError& e) {
    EXPECT_EQ(e.source(), (dir_ / "elsewhere").string());
    EXPECT_NE(e.message().find("is a directory"), std::string::npos) << e.what();
  }
  EXPECT_THROW(WriteFileAtomically((dir_ / "none/out.csv").string(), "x"), InputError);
  fs::create_symlink("loop-b", dir_ / "loop-a");
  fs::create_symlink("loop-a", dir_ / "loop-b");
  EXPECT_THROW(WriteFileAtomically((dir_ / "loop-a").string(), "x"), InputError);
}

// The user's report: `simulate -o NODE --plot NODE.png` with NODE a device replaced it by a file.
TEST_F(OutputPolicy, SimulateIntoADeviceAndThroughALinkKeepsThem) {
  const fs::path node = dir_ / "null";
  if (!MakeNullDevice(node)) GTEST_SKIP() << "mknod needs root";
  fs::create_symlink(dir_ / "elsewhere/plot.svg", dir_ / "plot.svg");
  const brachio::testing::CliResult r = brachio::testing::RunBrachio(
      dir_, dir_ / "elsewhere",
      {"simulate", "--config", brachio::testing::Data("config_valid.yaml"), "-o", node.string(), "--plot",
       (dir_ / "plot.svg").string()});
  ASSERT_EQ(r.exit_code, 0) << r;
  EXPECT_TRUE(fs::is_character_file(fs::symlink_status(node)));
  EXPECT_TRUE(fs::is_symlink(fs::symlink_status(dir_ / "plot.svg")));
  EXPECT_NE(brachio::testing::ReadText(dir_ / "elsewhere/plot.svg").find("<svg"), std::string::npos);
}

// An output into a folder that takes no file (/proc, on every Linux) is refused with one line that
// names the user's path, never a temporary of ours, for the trajectory CSV, a figure and an
// animation alike; nothing is written.
TEST_F(OutputPolicy, AnUnwritableFolderIsNamedByTheUsersPath) {
  const std::string trajectory = (dir_ / "trajectory.csv").string();
  ASSERT_EQ(brachio::testing::RunBrachio(dir_, dir_, {"simulate", "--voltage", "sin:1,1", "--duration", "0.5", "-o", trajectory})
                .exit_code,
            0);
  const std::vector<std::vector<std::string>> commands = {
      {"simulate", "--voltage", "zero", "--duration", "0.1", "-o", "/proc/brachio-out.csv"},
      {"simulate", "--voltage", "zero", "--duration", "0.1", "--plot", "/proc/brachio-out.svg"},
      {"animate", trajectory, "-o", "/proc/brachio-out.gif"},
      {"animate", trajectory, "-o", "/proc/brachio-out.svg"},
  };
  for (const auto& args : commands) {
    const std::string output = args.back();
    const brachio::testing::CliResult r = brachio::testing::RunBrachio(dir_, dir_, args);
    EXPECT_EQ(r.exit_code, 2) << r;
    EXPECT_EQ(r.err.rfind("error: " + output + ": ", 0), 0u) << r;
    EXPECT_EQ(r.err.find(".tmp-"), std::string::npos) << r;
    EXPECT_FALSE(fs::exists(output)) << r;
  }
}

// One writer at a time: while another process holds a regular file's lock, a whole-file write to
// it and a streamed one are refused naming the user's path, and the file is left untouched; a
// holder that ended without releasing it (as a killed one) leaves nothing behind and stops no
// one; the same process may take a lock twice, by two names.
TEST_F(OutputPolicy, AFileAnotherProcessWritesIsRefusedUntouched) {
  const fs::path out = dir_ / "out.csv";
  brachio::testing::WriteText(out, "theirs\n");
  {
    Holder other([&] { static OutputLock theirs(out.string()); });
    ASSERT_TRUE(other.held());
    try {
      WriteFileAtomically(out.string(), "mine\n");
      ADD_FAILURE() << "written while another process held it";
    } catch (const InputError& e) {
      EXPECT_EQ(e.source(), out.string());
      EXPECT_NE(e.message().find("another brachio process"), std::string::npos) << e.what();
    }
    EXPECT_THROW(RecordStream(out.string(), RecordStream::Start::kNew), InputError);
    EXPECT_THROW(brachio::study::ResultsFile((dir_ / "out.csv").string(), "# header"), InputError);
    EXPECT_EQ(brachio::testing::ReadText(out), "theirs\n");
  }
  {
    const OutputLock first(out.string());
    const OutputLock again((dir_ / "." / "out.csv").string());  // the same file by another name
    WriteFileAtomically(out.string(), "mine\n");
  }
  EXPECT_EQ(brachio::testing::ReadText(out), "mine\n");
  ExpectOnly(dir_, {"elsewhere", "out.csv"});
}

// A link's target is locked where it is (in the target's folder); a FIFO is not locked at all.
TEST_F(OutputPolicy, ALinkIsLockedAtItsTargetAndAFifoNotAtAll) {
  brachio::testing::WriteText(dir_ / "elsewhere/target.csv", "theirs\n");
  fs::create_symlink("elsewhere/target.csv", dir_ / "link.csv");
  {
    // (Locks are taken in the child: a forked child shares its parent's.)
    Holder other([&] { static OutputLock theirs((dir_ / "link.csv").string()); });
    ASSERT_TRUE(other.held());
    EXPECT_THROW(OutputLock((dir_ / "elsewhere/target.csv").string()), InputError);
    EXPECT_THROW(RecordStream((dir_ / "link.csv").string(), RecordStream::Start::kNew), InputError);
  }
  { const OutputLock mine((dir_ / "elsewhere/target.csv").string()); }  // free again once the holder ended
  EXPECT_EQ(brachio::testing::ReadText(dir_ / "elsewhere/target.csv"), "theirs\n");
  ASSERT_EQ(::mkfifo((dir_ / "pipe").c_str(), 0600), 0);
  Holder other([&] { static OutputLock theirs((dir_ / "pipe").string()); });
  EXPECT_TRUE(other.held());
  const OutputLock mine((dir_ / "pipe").string());
  ExpectOnly(dir_, {"elsewhere", "link.csv", "pipe"});
}

// At a file size limit (RLIMIT_FSIZE in a child, SIGXFSZ ignored: writes fail with EFBIG), a
// streamed record ends on the last whole write: 30-byte rows written 7 at a time (210 bytes)
// under a 1000-byte limit keep 4 writes (840 bytes, 28 rows) and take back the part of the fifth
// that landed.
TEST_F(OutputPolicy, AStreamEndsOnWholeRowsWhenAWriteFails) {
  const fs::path out = dir_ / "rows.csv";
  const std::string row = std::string(29, 'x') + "\n", batch = [&] {
    std::string b;
    for (int i = 0; i < 7; ++i) b += row;
    return b;
  }();
  int report[2];
  ASSERT_EQ(::pipe(report), 0);
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::signal(SIGXFSZ, SIG_IGN);
    const rlimit limit{1000, 1000};
    ::setrlimit(RLIMIT_FSIZE, &limit);
    RecordStream stream(out.string(), RecordStream::Start::kNew);
    int writes = 0;
    while (stream.Write(batch) && writes < 100) ++writes;
    const std::string said = std::to_string(writes) + " " + std::to_string(stream.rows()) + " " + stream.Lost(stream.rows(), "rows").text();
    (void)!::write(report[1], said.data(), said.size());
    stream.Close();
    ::_exit(0);
  }
  ::close(report[1]);
  std::string said;
  char buffer[512];
  for (ssize_t n; (n = ::read(report[0], buffer, sizeof buffer)) > 0;) said.append(buffer, static_cast<std::size_t>(n));
  ::close(report[0]);
  ::waitpid(pid, nullptr, 0);
  EXPECT_EQ(said, "4 28 " + out.string() + ": the file size limit was reached after 28 rows");
  EXPECT_EQ(fs::file_size(out), 840u);
  const std::string text = brachio::testing::ReadText(out);
  EXPECT_EQ(std::count(text.begin(), text.end(), '\n'), 28);
  EXPECT_EQ(text.back(), '\n');
  ExpectOnly(dir_, {"elsewhere", "rows.csv"});
}

// A full device (/dev/full: every write fails with ENOSPC) is written directly and said full.
TEST_F(OutputPolicy, AFullDeviceIsSaidFull) {
  if (!fs::is_character_file("/dev/full")) GTEST_SKIP() << "no /dev/full";
  RecordStream stream("/dev/full", RecordStream::Start::kNew);
  EXPECT_FALSE(stream.Write("a,b\n"));
  EXPECT_TRUE(stream.failed());
  EXPECT_FALSE(stream.Write("1,2\n"));
  EXPECT_EQ(stream.Lost(0, "rows", "the log holds no row").text(), "/dev/full: disk full after 0 rows; the log holds no row");
}

// A run killed during its final write leaves `<file>.tmp-<pid>-<n>...`: the next write into the
// same place removes those whose process has ended, and nothing else (a live process's, another
// file's, a name not of that pattern).
TEST_F(OutputPolicy, LeftoverTemporariesOfAnEndedRunAreRemoved) {
  const std::string ended = std::to_string(EndedPid());
  for (const std::string& name : std::vector<std::string>{"out.csv.tmp-" + ended + "-123", "out.csv.tmp-" + ended + "-7.gp",
                                  "out.csv.tmp-" + ended + "-9-0.csv", "out.csv.tmp-1-5", "other.csv.tmp-" + ended + "-1",
                                  "out.csv.tmp-" + ended, "out.csv.tmp-x-1"}) {
    brachio::testing::WriteText(dir_ / name, "left\n");
  }
  WriteFileAtomically((dir_ / "out.csv").string(), "new\n");
  EXPECT_EQ(brachio::testing::ReadText(dir_ / "out.csv"), "new\n");
  ExpectOnly(dir_, {"elsewhere", "out.csv", "out.csv.tmp-1-5", "other.csv.tmp-" + ended + "-1", "out.csv.tmp-" + ended,
                    "out.csv.tmp-x-1"});
}

// A results file another process appends to is refused before it is touched, even its last
// line cut short by that writer.
TEST_F(OutputPolicy, AResultsFileInUseIsNotCutBack) {
  const fs::path results = dir_ / "results.txt";
  brachio::testing::WriteText(results, "# header\n0 a\n1 b");
  Holder other([&] { static OutputLock theirs(results.string()); });
  ASSERT_TRUE(other.held());
  EXPECT_THROW(brachio::study::ResultsFile(results.string(), "# header"), InputError);
  EXPECT_EQ(brachio::testing::ReadText(results), "# header\n0 a\n1 b");
  other.Release();
  {
    brachio::study::ResultsFile file(results.string(), "# header");
    file.Append(2, "c");
  }
  EXPECT_EQ(brachio::testing::ReadText(results), "# header\n0 a\n2 c\n");
}

}  // namespace
