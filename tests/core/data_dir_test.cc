#include "sparksim/core/data_dir.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

namespace sparksim {
namespace {

namespace fs = std::filesystem;

// Each test runs in an empty temporary directory, with SPARKSIM_DATA_DIR unset.
class FindDataTest : public ::testing::Test {
 protected:
  void SetUp() override {
    old_cwd_ = fs::current_path();
    dir_ = fs::temp_directory_path() /
           ("sparksim_data_dir." + std::to_string(::getpid()) + "." +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_ / "cwd");
    fs::current_path(dir_ / "cwd");
    if (const char* env = std::getenv("SPARKSIM_DATA_DIR")) old_env_ = env;
    ::unsetenv("SPARKSIM_DATA_DIR");
  }
  void TearDown() override {
    if (!old_env_.empty()) ::setenv("SPARKSIM_DATA_DIR", old_env_.c_str(), 1);
    fs::current_path(old_cwd_);
    fs::remove_all(dir_);
  }
  static void Touch(const fs::path& file) {
    fs::create_directories(file.parent_path());
    std::ofstream(file) << "x\n";
  }
  fs::path old_cwd_, dir_;
  std::string old_env_;
};

constexpr const char* kScene = "scenes/yas_marina_straight.yaml";

// The test binary is build/tests/sparksim_tests: the source tree is two levels up when the
// build tree is the source tree's build/.
bool BuildTreeInSource() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  return !ec && fs::exists(exe.parent_path().parent_path() / "CMakeCache.txt") &&
         fs::equivalent(exe.parent_path().parent_path().parent_path(), SPARKSIM_SOURCE_DIR);
}

TEST_F(FindDataTest, EmptyAndAbsolutePathsAreUnchanged) {
  EXPECT_EQ(FindData(""), "");
  EXPECT_EQ(FindData("/nonexistent/scene.yaml"), "/nonexistent/scene.yaml");
}

TEST_F(FindDataTest, APathThatExistsAsGivenWins) {
  Touch(dir_ / "cwd" / kScene);
  EXPECT_EQ(FindData(kScene), kScene);
  ::setenv("SPARKSIM_DATA_DIR", (dir_ / "data").c_str(), 1);
  Touch(dir_ / "data" / kScene);
  EXPECT_EQ(FindData(kScene), kScene);
}

TEST_F(FindDataTest, APathFoundNowhereIsUnchanged) {
  EXPECT_EQ(FindData("scenes/no_such_scene.yaml"), "scenes/no_such_scene.yaml");
  ::setenv("SPARKSIM_DATA_DIR", (dir_ / "data").c_str(), 1);
  EXPECT_EQ(FindData("scenes/no_such_scene.yaml"), "scenes/no_such_scene.yaml");
}

TEST_F(FindDataTest, TheEnvironmentsDataDirComesBeforeTheSourceTree) {
  Touch(dir_ / "data" / kScene);
  ::setenv("SPARKSIM_DATA_DIR", (dir_ / "data").c_str(), 1);
  EXPECT_EQ(FindData(kScene), (dir_ / "data" / kScene).string());
  // Only what it holds: the rest falls through to the source tree.
  if (BuildTreeInSource()) {
    const std::string camera = FindData("assets/cameras/eav24_front_left.yaml");
    EXPECT_TRUE(fs::equivalent(camera,
                               fs::path(SPARKSIM_SOURCE_DIR) / "assets/cameras/eav24_front_left.yaml"))
        << camera;
  }
}

TEST_F(FindDataTest, ABuildTreesBinaryFindsTheSourceTree) {
  if (!BuildTreeInSource()) GTEST_SKIP() << "the build tree is not SOURCE/BUILD";
  const std::string found = FindData(kScene);
  EXPECT_TRUE(fs::path(found).is_absolute()) << found;
  EXPECT_TRUE(fs::equivalent(found, fs::path(SPARKSIM_SOURCE_DIR) / kScene)) << found;
}

}  // namespace
}  // namespace sparksim
