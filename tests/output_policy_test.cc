// Outputs never destroy (io/atomic_file.h): a regular file is replaced whole, a symlink is
// written through and stays a link, a character device or a FIFO is written directly and stays
// what it is, anything else is refused; the same for a command's -o and --plot.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <thread>

#include "brachio/common/error.h"
#include "brachio/io/atomic_file.h"
#include "cli_harness.h"

namespace {

namespace fs = std::filesystem;
using brachio::InputError;
using brachio::io::WriteFileAtomically;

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

}  // namespace
