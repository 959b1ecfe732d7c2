#include "stereocell/io/file_util.h"

#include "stereocell/core/error.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/testing/testing.h"
#include <algorithm>
#include <filesystem>
#include <random>
#include <stdexcept>
#include <string>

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

// A random JSON value that nests exactly `target` deep below `depth`: a
// chain of arrays and objects, with leaves and shallower siblings beside.
nlohmann::json RandomValue(std::mt19937* rng, int depth, int target) {
  if (depth == target) {
    switch ((*rng)() % 4) {
      case 0:
        return static_cast<int>((*rng)() % 1000) - 500;
      case 1:  // brackets, quotes, tags and items inside a string
        return "s[{\"<a>- x'" + std::to_string((*rng)() % 10) + "]}";
      case 2:
        return nullptr;
      default:
        return 0.5;
    }
  }
  // Siblings of the deep child stop at most two levels down.
  const int sibling =
      std::min(target, depth + 1 + static_cast<int>((*rng)() % 2));
  const bool array = (*rng)() % 2 == 0;
  nlohmann::json c = array ? nlohmann::json::array() : nlohmann::json::object();
  for (int k = 0; k < 3; ++k) {
    // One child carries the depth on; the others stop short of it.
    nlohmann::json child =
        k == 1 ? RandomValue(rng, depth + 1, target)
               : RandomValue(rng, depth + 1, std::max(sibling, depth + 1));
    if (array) {
      c.push_back(std::move(child));
    } else {
      c["k" + std::to_string(k)] = std::move(child);
    }
  }
  return c;
}

TEST(NestingDepth, IsTheDepthAJsonValueWasBuiltWith) {
  std::mt19937 rng(7);
  for (int target = 0; target <= 100; ++target) {
    const nlohmann::json value = RandomValue(&rng, 0, target);
    // Strings in the values hold brackets, quotes, tags and "- ": they must
    // not count. Printed compact and indented.
    EXPECT_EQ(NestingDepth(value.dump()), target) << value.dump();
    EXPECT_EQ(NestingDepth(value.dump(2)), target);
  }
}

TEST(NestingDepth, CountsYamlItemsAndXmlApartAndNamesTheFile) {
  EXPECT_EQ(NestingDepth("a: - - - 1\nb: - 2\n"), 3);
  EXPECT_EQ(NestingDepth("- a\n- b\n- c\n"), 1);
  EXPECT_EQ(NestingDepth("x: -1\ny: a - b\n"), 1);  // conservative
  EXPECT_EQ(NestingDepth("<a><b/><c><d></d></c></a>"), 3);
  // Closers of one kind do not hide openers of the other.
  EXPECT_EQ(NestingDepth("[</a>[</a>[</a>["), 4);
  EXPECT_EQ(NestingDepth("<a>]<b>]<c>]"), 3);
  try {
    RequireShallow(std::string(100, '{'), "deep.json");
    ADD_FAILURE() << "no error";
  } catch (const InvalidInput& e) {
    EXPECT_STREQ(e.what(),
                 "'deep.json': nests 100 levels deep; at most 64 are read");
  }
  EXPECT_NO_THROW(RequireShallow(std::string(64, '['), "ok.json"));
}

}  // namespace
}  // namespace stereocell::io
