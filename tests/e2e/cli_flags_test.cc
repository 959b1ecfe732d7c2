// One vocabulary of flags over every command, read off the binary itself
// (`stereocell flags --format json`), and docs/FLAGS.md the table that
// `stereocell flags` prints, so it cannot drift.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/testing/cli_runner.h"
#include "tests/testing/testing.h"
#include <fstream>
#include <map>
#include <set>
#include <sstream>

namespace stereocell {
namespace {

nlohmann::json Flags() {
  const auto r = testing::RunCli({"flags", "--format", "json"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  return nlohmann::json::parse(r.out);
}

// "FLOAT:POSITIVE" -> "FLOAT": the checks (ranges) may differ by command.
std::string BaseType(const std::string& type) {
  return type.substr(0, type.find(':'));
}

TEST(CliFlags, OneNameIsOneKindOfValueInEveryCommand) {
  std::map<std::string, std::map<std::string, std::string>> seen;
  for (const auto& row : Flags()) {
    if (row["kind"] == "positional") continue;
    seen[row["name"]]
        [row["kind"].get<std::string>() + " " + BaseType(row["type"])] +=
        row["command"].get<std::string>() + "; ";
  }
  EXPECT_GT(seen.size(), 50u);
  for (const auto& [name, kinds] : seen) {
    std::string all;
    for (const auto& [kind, commands] : kinds) all += kind + " in " + commands;
    EXPECT_EQ(kinds.size(), 1u) << name << ": " << all;
  }
}

// Spellings of one thing: at most one of each group may appear anywhere
// (the first is the one the commands use).
TEST(CliFlags, NoThingIsSpelledTwoWays) {
  const std::vector<std::vector<std::string>> synonyms = {
      {"--rig", "--calib", "--calibration", "--rig-file", "--camera"},
      {"--out", "--output", "--out-dir", "--output-dir"},
      {"--json", "--json-out", "--summary", "--report"},
      {"--rectified", "--already-rectified", "--is-rectified", "--no-rectify"},
      {"--table", "--table-file", "--table-yaml"},
      {"--board", "--chessboard", "--pattern", "--board-size"},
      {"--square-mm", "--square", "--square-size", "--spacing"},
      {"--num-disparities",
       "--ndisp",
       "--disparities",
       "--num-disp",
       "--max-disparity"},
      {"--min-disparity", "--min-disp"},
      {"--matcher-config", "--matcher-file", "--config"},
      {"--threads", "--num-threads", "--jobs"},
      {"--quiet", "--silent"},
      {"--seed", "--random-seed"},
      {"--stage-distance-mm", "--table-distance-mm", "--distance-mm"},
  };
  std::set<std::string> used;  // flags (positional arguments have no dash)
  for (const auto& row : Flags()) {
    if (row["kind"] != "positional") used.insert(row["name"]);
  }
  for (const auto& group : synonyms) {
    std::string found;
    for (const auto& name : group) {
      if (used.count(name)) found += name + " ";
    }
    EXPECT_LE(std::count(found.begin(), found.end(), ' '), 1) << found;
    for (std::size_t k = 1; k < group.size(); ++k) {
      EXPECT_EQ(used.count(group[k]), 0u)
          << group[k] << " is spelled " << group[0] << " elsewhere";
    }
  }
  // Names that differ only in their separators ("--voxel-mm", "--voxelmm").
  std::map<std::string, std::string> squeezed;
  for (const auto& name : used) {
    std::string key;
    for (char c : name) {
      if (c != '-' && c != '_') key += static_cast<char>(std::tolower(c));
    }
    const auto [it, fresh] = squeezed.emplace(key, name);
    EXPECT_TRUE(fresh || it->second == name) << it->second << " and " << name;
  }
}

// The shared flags have one short form and appear wherever they apply:
// every command -q, -v and --json; every writer -o,--out; every command
// that reads a pair with --rig also --rectified (rectify excepted: it is
// the one that rectifies).
TEST(CliFlags, TheSharedFlagsAreEverywhereTheyApply) {
  std::map<std::string, std::map<std::string, nlohmann::json>> by_command;
  for (const auto& row : Flags()) by_command[row["command"]][row["name"]] = row;
  EXPECT_GE(by_command.size(), 20u);
  for (const auto& [command, flags] : by_command) {
    if (command == "synth" || command == "eval") continue;  // groups
    for (const char* name : {"--quiet", "--verbose", "--json"}) {
      EXPECT_TRUE(flags.count(name)) << command << " lacks " << name;
    }
    if (flags.count("--quiet")) {
      EXPECT_EQ(flags.at("--quiet")["names"], "-q,--quiet") << command;
    }
    if (flags.count("--out")) {
      EXPECT_EQ(flags.at("--out")["names"], "-o,--out") << command;
    }
    const bool reads_pair = flags.count("left") && flags.count("right");
    if (reads_pair && flags.count("--rig") && command != "rectify") {
      EXPECT_TRUE(flags.count("--rectified"))
          << command << " lacks --rectified";
      EXPECT_EQ(flags.at("--rectified")["description"],
                by_command["cloud"]["--rectified"]["description"])
          << command;
    }
    if (flags.count("--num-disparities")) {
      for (const char* name :
           {"--matcher", "--min-disparity", "--matcher-config"}) {
        EXPECT_TRUE(flags.count(name)) << command << " lacks " << name;
      }
    }
  }
}

TEST(CliFlags, TheFlagsPageIsWhatTheBinaryPrints) {
  const auto r = testing::RunCli({"flags", "--format", "markdown"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::ifstream in(testing::SourceDir() + "/docs/FLAGS.md");
  ASSERT_TRUE(in) << "docs/FLAGS.md is missing: make flags-doc";
  std::stringstream page;
  page << in.rdbuf();
  EXPECT_TRUE(page.str() == r.out)
      << "docs/FLAGS.md differs from 'stereocell flags': run make flags-doc";
}

}  // namespace
}  // namespace stereocell
