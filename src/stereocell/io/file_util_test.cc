#include "stereocell/io/file_util.h"

#include "stereocell/core/error.h"

#include <gtest/gtest.h>

#include "tests/testing/testing.h"
#include <filesystem>
#include <stdexcept>

namespace stereocell::io {
namespace {
namespace fs = std::filesystem;

TEST(FileUtil, GlobIsSortedAndSkipsFolders) {
  testing::TempDir dir;
  for (const char* name : {"b2.png", "a1.png", "c3.jpg"}) {
    WriteFileAtomically(dir / name, "x");
  }
  fs::create_directory(dir / "d4.png");
  const auto paths = ExpandGlob(dir.path() + "/*.png");
  ASSERT_EQ(paths.size(), 2u);
  EXPECT_EQ(fs::path(paths[0]).filename(), "a1.png");
  EXPECT_EQ(fs::path(paths[1]).filename(), "b2.png");
}

TEST(FileUtil, GlobMatchingNothingNamesThePattern) {
  testing::TempDir dir;
  try {
    ExpandGlob(dir.path() + "/left*.png");
    FAIL();
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("left*.png"), std::string::npos);
  }
}

TEST(FileUtil, FailedAtomicWriteLeavesNoFileAndKeepsTheOld) {
  testing::TempDir dir;
  const std::string target = dir / "out.yaml";
  EXPECT_THROW(WriteAtomically(target,
                               [](const std::string& temp) {
                                 WriteFileAtomically(temp, "half");
                                 throw std::runtime_error("interrupted");
                               }),
               std::runtime_error);
  EXPECT_FALSE(fs::exists(target));
  EXPECT_TRUE(fs::is_empty(dir.path())) << "temporary file left behind";

  WriteFileAtomically(target, "old");
  EXPECT_THROW(WriteAtomically(target,
                               [](const std::string&) {
                                 throw std::runtime_error("interrupted");
                               }),
               std::runtime_error);
  EXPECT_EQ(ReadFile(target), "old");
}

TEST(FileUtil, TemporaryKeepsTheExtension) {
  testing::TempDir dir;
  std::string seen;
  WriteAtomically(dir / "rig.yaml", [&](const std::string& temp) {
    seen = temp;
    WriteFileAtomically(temp, "a: 1\n");
  });
  EXPECT_EQ(fs::path(seen).extension(), ".yaml");
  EXPECT_EQ(ReadFile(dir / "rig.yaml"), "a: 1\n");
}

TEST(FileUtil, MissingAndEmptyFilesAreNamed) {
  testing::TempDir dir;
  EXPECT_THROW(RequireReadableFile(dir / "nope.png"), IoError);
  WriteFileAtomically(dir / "empty.png", "");
  try {
    RequireReadableFile(dir / "empty.png");
    FAIL();
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("empty.png': file is empty"),
              std::string::npos)
        << e.what();
  }
  EXPECT_THROW(RequireReadableFile(dir.path()), InvalidInput);
}

TEST(OutputSet, NothingIsWrittenUnlessCommitted) {
  testing::TempDir dir;
  WriteFileAtomically(dir / "input.png", "x");
  {
    OutputSet outputs({dir / "input.png"});
    outputs.Add(dir / "new/a.json");
    outputs.Add(dir / "b.json");
    outputs.Write(dir / "new/a.json",
                  [](const std::string& t) { WriteFileAtomically(t, "a"); });
    // Destroyed without Commit: as if the run failed after the first file.
  }
  EXPECT_FALSE(fs::exists(dir / "new")) << "created folder left behind";
  EXPECT_FALSE(fs::exists(dir / "b.json"));
  OutputSet outputs({dir / "input.png"});
  outputs.Add(dir / "new/a.json");
  outputs.Write(dir / "new/a.json",
                [](const std::string& t) { WriteFileAtomically(t, "a"); });
  EXPECT_FALSE(fs::exists(dir / "new/a.json"));
  EXPECT_EQ(outputs.Commit(), std::vector<std::string>{dir / "new/a.json"});
  EXPECT_EQ(ReadFile(dir / "new/a.json"), "a");
}

TEST(OutputSet, RefusesInputsDuplicatesAndFolders) {
  testing::TempDir dir;
  WriteFileAtomically(dir / "input.png", "x");
  OutputSet outputs({dir / "input.png"});
  EXPECT_THROW(outputs.Add(dir / "input.png"), InvalidInput);
  EXPECT_THROW(outputs.Add(dir.path() + "/./input.png"), InvalidInput);
  EXPECT_THROW(outputs.Add(dir.path()), InvalidInput);
  EXPECT_THROW(outputs.Add(""), InvalidInput);
  outputs.Add(dir / "out.json");
  EXPECT_THROW(outputs.Add(dir / "out.json"), InvalidInput);
  // Below a file, not a folder.
  EXPECT_THROW(outputs.Add(dir / "input.png/out.json"), IoError);
  EXPECT_EQ(ReadFile(dir / "input.png"), "x");
}

}  // namespace
}  // namespace stereocell::io
