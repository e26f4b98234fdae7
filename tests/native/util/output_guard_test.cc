#include "util/output_guard.h"

#include <gtest/gtest.h>

#include <fstream>

namespace lumitree {
namespace {

namespace fs = std::filesystem;

class InputFilesTest : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = fs::temp_directory_path() /
            ("lumitree_output_guard_" +
             std::to_string(::testing::UnitTest::GetInstance()->random_seed()) + "_" +
             ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(root_);
    fs::create_directories(root_ / "ds" / "train");
    std::ofstream(root_ / "ds" / "train" / "000.exr") << "x";
    std::ofstream(root_ / "other.exr") << "y";
  }
  void TearDown() override { fs::remove_all(root_); }
  fs::path root_;
};

// Another spelling, a symbolic link to the folder and a hard link all name the input; a file
// beside it and an output that does not exist yet elsewhere do not.
TEST_F(InputFilesTest, FindsEverySpellingOfAnInputAndNothingElse) {
  const fs::path input = root_ / "ds" / "train" / "000.exr";
  const std::vector<fs::path> paths = {input, root_ / "ds" / "transforms.json"};  // one missing
  const InputFiles inputs(paths);
  fs::create_directory_symlink(root_ / "ds", root_ / "link");
  fs::create_hard_link(input, root_ / "hard.exr");

  for (const fs::path& same : {input, root_ / "ds" / "train" / ".." / "train" / "000.exr",
                               root_ / "link" / "train" / "000.exr", root_ / "hard.exr"}) {
    const fs::path* found = inputs.Find(same);
    ASSERT_NE(found, nullptr) << same;
    EXPECT_EQ(*found, input) << same;
  }
  // A missing input is matched by its resolved path, as the output it would become.
  const fs::path* missing = inputs.Find(root_ / "link" / "transforms.json");
  ASSERT_NE(missing, nullptr);
  EXPECT_EQ(*missing, root_ / "ds" / "transforms.json");

  EXPECT_EQ(inputs.Find(root_ / "other.exr"), nullptr);
  EXPECT_EQ(inputs.Find(root_ / "out" / "train" / "000.exr"), nullptr);
  EXPECT_EQ(inputs.Find(root_ / "ds" / "train" / "001.exr"), nullptr);
}

TEST_F(InputFilesTest, TheErrorNamesTheOptionTheOutputAndTheInput) {
  const fs::path input = root_ / "ds" / "train" / "000.exr";
  const std::vector<fs::path> paths = {input};
  const Status s = CheckNotAnInput(root_ / "link_free" / ".." / "ds" / "train" / "000.exr",
                                   InputFiles(paths), "-o");
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("-o "), std::string::npos) << s.message();
  EXPECT_NE(s.message().find("is an input of this command (" + input.string() + ")"),
            std::string::npos)
      << s.message();
  EXPECT_TRUE(CheckNotAnInput(root_ / "other.exr", InputFiles(paths), "-o").ok());
}

}  // namespace
}  // namespace lumitree
