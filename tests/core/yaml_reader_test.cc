// Strict YAML reading: typed reads, defaults, unused keys, and the file:line:key messages.
#include "sparksim/core/yaml_reader.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

namespace sparksim {
namespace {

TEST(YamlReaderTest, ReadsTypedValuesAndDefaults) {
  YamlFile file = YamlFile::FromString(
      "a: 3\nb: 2.5\nc: text\nd: [1, 2, 3]\ne: true\nangle_deg: 90\nsub:\n  x: 1\n", "t.yaml");
  YamlMap root = file.Root();
  EXPECT_EQ(root.Get<int>("a", 0), 3);
  EXPECT_DOUBLE_EQ(root.Get<double>("b", 0.0), 2.5);
  EXPECT_EQ(root.Get<std::string>("c", ""), "text");
  EXPECT_EQ(root.Get<std::vector<double>>("d", {}).size(), 3u);
  EXPECT_TRUE(root.Get<bool>("e", false));
  EXPECT_NEAR(root.GetAngleDeg("angle_deg", 0.0), M_PI / 2, 1e-15);
  EXPECT_EQ(root.Get<int>("missing", 7), 7);
  EXPECT_EQ(root.Map("sub").Require<int>("x"), 1);
  EXPECT_NO_THROW(file.Finish());
}

TEST(YamlReaderTest, UnusedKeyIsAnErrorWithLineAndPath) {
  YamlFile file = YamlFile::FromString("a: 1\nlist:\n  - x: 1\n  - x: 2\n    y: 3\n", "t.yaml");
  YamlMap root = file.Root();
  root.Get<int>("a", 0);
  for (const YamlMap& item : root.MapList("list")) item.Get<int>("x", 0);
  try {
    file.Finish();
    FAIL() << "expected an error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.line(), 5);
    EXPECT_EQ(e.key(), "list[1].y");
    EXPECT_EQ(e.file(), "t.yaml");
  }
}

TEST(YamlReaderTest, WrongTypeAndMissingKeyAreErrors) {
  YamlFile file = YamlFile::FromString("a: [1, 2]\nb: .nan\n", "t.yaml");
  YamlMap root = file.Root();
  EXPECT_THROW(root.Get<double>("a", 0.0), InputError);
  EXPECT_THROW(root.Get<double>("b", 0.0), InputError);  // not finite
  EXPECT_THROW(root.Require<int>("c"), InputError);
  EXPECT_THROW(YamlFile::FromString("a: [1, 2\n", "t.yaml"), InputError);
  EXPECT_THROW(YamlFile::Load("/nonexistent.yaml"), InputError);
}

}  // namespace
}  // namespace sparksim

namespace sparksim {
namespace {

TEST(YamlReaderTest, DuplicateKeysAreAnErrorNamingBothLines) {
  try {
    YamlFile::FromString("a: 1\nb:\n  c: 2\n  d: 3\n  c: 4\n", "dup.yaml");
    ADD_FAILURE() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "dup.yaml");
    EXPECT_EQ(e.line(), 5);
    EXPECT_EQ(e.key(), "b.c");
    EXPECT_NE(std::string(e.what()).find("first at line 3"), std::string::npos) << e.what();
  }
  // Inside lists of mappings too, with the list index in the path.
  try {
    YamlFile::FromString("cars:\n  - {s: 1, s: 2}\n", "dup.yaml");
    ADD_FAILURE() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.key(), "cars[0].s");
  }
  // The same key in two mappings is fine.
  EXPECT_NO_THROW(YamlFile::FromString("a: {x: 1}\nb: {x: 2}\n", "ok.yaml"));
}

}  // namespace
}  // namespace sparksim

namespace sparksim {
namespace {

TEST(YamlReaderTest, AFileBeyondTheSizeBoundIsRefusedBeforeParsing) {
  const std::string path = (std::filesystem::temp_directory_path() /
                            ("sparksim_big." + std::to_string(::getpid()) + ".yaml"))
                               .string();
  {
    std::ofstream out(path);
    const std::string line = "- {type: gantry, s: 10}\n";
    for (int i = 0; i < (5 << 20) / static_cast<int>(line.size()) + 1; ++i) out << line;
  }
  try {
    YamlFile::Load(path);
    ADD_FAILURE() << "a 5 MB YAML file was parsed";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), path);
    EXPECT_NE(std::string(e.what()).find("at most 4 MB"), std::string::npos) << e.what();
  }
  std::filesystem::remove(path);
}

// Fuzzing found both (fuzz/corpus/scene/regression-*): a key that is a list or a mapping made
// yaml-cpp throw its own conversion error out of every lookup, and a directory given as a file
// a stream error; each is an InputError naming the file and line.
TEST(YamlReaderTest, AKeyThatIsNotANameAndADirectoryAreInputErrors) {
  for (const char* text : {"a: 1\n? [x, y]\n: 2\n", "a: 1\nb:\n  ? {c: 1}\n  : 2\n", "a: 1\n: 2\n"}) {
    try {
      YamlFile file = YamlFile::FromString(text, "k.yaml");
      file.Root().Get<int>("a", 0);
      ADD_FAILURE() << "accepted: " << text;
    } catch (const InputError& e) {
      EXPECT_EQ(e.file(), "k.yaml");
      EXPECT_GE(e.line(), 2) << text;
      EXPECT_NE(std::string(e.what()).find("a key must be a plain name"), std::string::npos);
    }
  }
  // An alias inside the node it names is a cycle (fuzzing: a stack overflow); so is nesting
  // beyond 64 levels.
  for (const std::string& text :
       {std::string("a: 1\nb: &x\n  c: 2\n  d: *x\n"), std::string(70, '[') + std::string(70, ']')}) {
    try {
      YamlFile::FromString(text, "deep.yaml");
      ADD_FAILURE() << "accepted: " << text;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("nested more than 64 levels"), std::string::npos)
          << e.what();
    }
  }
  const std::string dir = std::filesystem::temp_directory_path().string();
  try {
    YamlFile::Load(dir);
    ADD_FAILURE() << "a directory was loaded";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), dir);
    EXPECT_NE(std::string(e.what()).find("is a directory"), std::string::npos);
  }
}

}  // namespace
}  // namespace sparksim
