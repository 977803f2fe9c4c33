// The resumable work items every study, verification and capture map runs through
// (study::RunResumable, study/results_file.h), and the uncertainty file's plant quantities,
// which are the model's own parameters (model::ParameterFields), each with its unit.

#include <gtest/gtest.h>

#include <fmt/format.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <string>
#include <vector>

#include <unistd.h>

#include "brachio/common/error.h"
#include "brachio/common/quantity.h"
#include "brachio/model/model_io.h"
#include "brachio/study/results_file.h"
#include "brachio/study/uncertainty.h"

namespace {

namespace fs = std::filesystem;
using brachio::InputError;
using brachio::study::ResultsSpec;
using brachio::study::RunResumable;

std::string ReadAll(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

void WriteAll(const fs::path& path, const std::string& text) { std::ofstream(path, std::ios::binary) << text; }

std::string ItemText(long i) { return fmt::format("item {}", i * i); }

class Resumable : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* test = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() / fmt::format("study_runner_test_{}_{}", test->name(), ::getpid());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    spec_.path = (dir_ / "results.txt").string();
    spec_.header = "# brachio test results 0123";
    spec_.inputs = "the inputs";
    spec_.other = "other test work";
    spec_.remedy = "remove it";
  }
  void TearDown() override { fs::remove_all(dir_); }

  fs::path dir_;
  ResultsSpec spec_;
};

// Without a results file every item runs once and is used once; nothing is written.
TEST_F(Resumable, WithoutAFileEveryItemRunsOnce) {
  ResultsSpec none;
  std::map<long, std::string> used;
  std::vector<long> ran;
  long last_done = -1;
  const auto end = RunResumable(
      6, 1, none,
      [&](long i) {
        ran.push_back(i);
        return ItemText(i);
      },
      [&](long i, const std::string& text) { used[i] = text; }, [&](long done, long) { last_done = done; });
  ASSERT_TRUE(end.here);
  EXPECT_EQ(ran, (std::vector<long>{0, 1, 2, 3, 4, 5}));
  ASSERT_EQ(used.size(), 6u);
  for (long i = 0; i < 6; ++i) EXPECT_EQ(used[i], ItemText(i));
  EXPECT_EQ(last_done, 6);
  EXPECT_EQ(end.resumed, 0);
  EXPECT_EQ(end.run, 6);
  EXPECT_FALSE(end.stopped());
  EXPECT_FALSE(fs::exists(spec_.path));
}

// The file of the test below once every item is in: the file's two, then the three run.
const std::string kCompleted = "\n0 from the file 0\n2 from the file 2\n1 item 1\n3 item 9\n4 item 16\n";

// A file left by a killed run (items 0 and 2, and a line cut short): those two are taken from
// it, the rest run and are appended, the cut line is dropped, and progress counts the two.
TEST_F(Resumable, AKilledRunsFileIsResumedAndCompleted) {
  WriteAll(spec_.path, spec_.header + "\n0 from the file 0\n2 from the file 2\n3 cut sh");
  std::map<long, std::string> used;
  std::vector<long> ran;
  std::vector<long> progress;
  auto end = RunResumable(
      5, 1, spec_,
      [&](long i) {
        ran.push_back(i);
        return ItemText(i);
      },
      [&](long i, const std::string& text) { used[i] = text; }, [&](long done, long) { progress.push_back(done); });
  ASSERT_TRUE(end.here);
  EXPECT_EQ(end.resumed, 2);
  EXPECT_EQ(ran, (std::vector<long>{1, 3, 4}));
  EXPECT_EQ(used[0], "from the file 0");
  EXPECT_EQ(used[2], "from the file 2");
  EXPECT_EQ(used[1], "item 1");
  EXPECT_EQ(used[3], "item 9");
  EXPECT_EQ(used[4], "item 16");
  ASSERT_FALSE(progress.empty());
  for (const long done : progress) EXPECT_GE(done, 2);
  EXPECT_EQ(progress.back(), 5);
  EXPECT_EQ(ReadAll(spec_.path), spec_.header + kCompleted);
  // Started again: everything from the file, nothing run, the file unchanged.
  ran.clear();
  end = RunResumable(
      5, 2, spec_,
      [&](long i) {
        ran.push_back(i);
        return ItemText(i);
      },
      [&](long i, const std::string& text) { used[i] = text; });
  EXPECT_TRUE(ran.empty());
  EXPECT_EQ(end.resumed, 5);
  EXPECT_EQ(ReadAll(spec_.path), spec_.header + kCompleted);
}

// A file of other work is refused in the spec's words, and left as it was.
TEST_F(Resumable, AnotherWorksFileIsRefused) {
  const std::string other = "# brachio test results 4567\n0 x\n";
  WriteAll(spec_.path, other);
  bool ran = false;
  try {
    RunResumable(
        3, 1, spec_,
        [&](long i) {
          ran = true;
          return ItemText(i);
        },
        [](long, const std::string&) {});
    ADD_FAILURE() << "accepted another work's results file";
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(spec_.path), std::string::npos) << what;
    EXPECT_NE(what.find("holds the results of other test work (the inputs differ): remove it"), std::string::npos)
        << what;
  }
  EXPECT_FALSE(ran);
  EXPECT_EQ(ReadAll(spec_.path), other);
}

// Every model parameter but g may be uncertain, in the unit model files give it: a fixed value
// lands in that parameter of the sample; another unit is refused, naming the entry.
TEST(UncertaintyPlant, EveryModelParameterButGravityInItsOwnUnit) {
  namespace model = brachio::model;
  const model::Parameters nominal = model::LoadModel("table1").parameters;
  int named = 0;
  for (const model::ParameterField& f : model::ParameterFields()) {
    const std::string field = std::string("plant.") + f.name;
    // Longer links keep each centre of mass on its link; every other value a little smaller.
    const bool length = f.member == &model::Parameters::l1 || f.member == &model::Parameters::l2;
    const double value = nominal.*f.member * (length ? 1.1 : 0.9);
    const std::string text = fmt::format("uncertainty: t\nplant:\n  {}: {{fixed: {:.17g} {}}}\n", f.name, value,
                                         brachio::UnitName(f.unit));
    if (f.member == &model::Parameters::g) {
      try {
        brachio::study::ParseUncertainty(text, "u.yaml");
        ADD_FAILURE() << "g accepted as uncertain";
      } catch (const InputError& e) {
        EXPECT_EQ(e.field(), field) << e.what();
      }
      continue;
    }
    ++named;
    const brachio::study::Uncertainty u = brachio::study::ParseUncertainty(text, "u.yaml");
    ASSERT_EQ(u.quantities.size(), 1u);
    EXPECT_EQ(u.quantities[0].group, "plant");
    EXPECT_EQ(u.quantities[0].name, f.name);
    const brachio::study::Sample s = brachio::study::DrawSample(u, 3, nominal, {}, nullptr);
    EXPECT_EQ(s.plant.*f.member, value) << f.name;
    model::Parameters others = s.plant;
    others.*f.member = nominal.*f.member;
    EXPECT_EQ(others, nominal) << f.name << ": another parameter changed";
    const brachio::Unit wrong = f.unit == brachio::Unit::kSecond ? brachio::Unit::kMeter : brachio::Unit::kSecond;
    try {
      brachio::study::ParseUncertainty(
          fmt::format("uncertainty: t\nplant:\n  {}: {{fixed: 1 {}}}\n", f.name, brachio::UnitName(wrong)), "u.yaml");
      ADD_FAILURE() << f.name << " accepted in " << brachio::UnitName(wrong);
    } catch (const InputError& e) {
      EXPECT_EQ(e.field(), field + ".fixed") << e.what();
    }
  }
  EXPECT_EQ(named, static_cast<int>(model::ParameterFields().size()) - 1);  // all but g
}

}  // namespace
