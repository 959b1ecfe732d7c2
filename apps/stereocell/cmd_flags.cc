#include "apps/stereocell/cmd_flags.h"

#include "stereocell/core/error.h"

#include <nlohmann/json.hpp>

#include <cstdio>
#include <memory>
#include <string>
#include <vector>

namespace stereocell::cli {
// Named: this file shares a unity translation unit with other commands.
namespace flags_table {

struct FlagRow {
  std::string command;  // "calibrate", "synth boards"
  std::string names;    // "-o,--out" or "LEFT" for a positional
  std::string name;     // the long name ("--out"), or the positional's
  std::string kind;     // "flag" (no value), "option" or "positional"
  std::string type;     // CLI11's type name: TEXT, FLOAT, INT, ...
  std::string default_value;
  bool required = false;
  std::string description;
};

void Collect(const CLI::App* app,
             const std::string& path,
             std::vector<FlagRow>* rows) {
  for (const CLI::Option* opt : app->get_options()) {
    if (path.empty()) break;  // the root's --help and --version
    if (opt->get_lnames().empty() && opt->get_snames().empty() &&
        !opt->get_positional()) {
      continue;
    }
    FlagRow row;
    row.command = path;
    if (opt->get_positional()) {
      row.kind = "positional";
      row.name = opt->get_name(true, false);
      row.names = row.name;
    } else {
      row.kind = opt->get_expected_max() == 0 ? "flag" : "option";
      for (const auto& s : opt->get_snames()) {
        row.names += (row.names.empty() ? "-" : ",-") + s;
      }
      for (const auto& l : opt->get_lnames()) {
        row.names += (row.names.empty() ? "--" : ",--") + l;
      }
      row.name = opt->get_lnames().empty() ? "-" + opt->get_snames().front()
                                           : "--" + opt->get_lnames().front();
    }
    if (row.name == "--help") continue;
    row.type = row.kind == "flag" ? "" : opt->get_type_name();
    row.default_value = opt->get_default_str();
#ifdef STEREOCELL_WEB_ROOT
    // The one default that names this build's folder: the page shows it
    // as any build has it.
    if (row.default_value == STEREOCELL_WEB_ROOT) {
      row.default_value = "<build folder>/web";
    }
#endif
    row.required = opt->get_required();
    row.description = opt->get_description();
    rows->push_back(row);
  }
  for (const CLI::App* sub : app->get_subcommands({})) {
    if (sub->get_name() == "flags" && path.empty()) continue;
    Collect(sub,
            path.empty() ? sub->get_name() : path + " " + sub->get_name(),
            rows);
  }
}

std::string Cell(const std::string& text) {
  std::string out;
  for (char c : text) {
    if (c == '|') {
      out += "\\|";
    } else if (c == '\n') {
      out += ' ';
    } else {
      out += c;
    }
  }
  return out;
}

std::string Markdown(const std::vector<FlagRow>& rows) {
  std::string out =
      "# Every command's flags\n\n"
      "Generated from the command line itself by `stereocell flags "
      "--format markdown`; a test fails when this page and the binary "
      "differ (regenerate it with `make flags-doc`), and another when two "
      "commands spell one thing two ways. What each command does, with "
      "examples: [CLI.md](CLI.md).\n\n"
      "The shared vocabulary: `--rig FILE` (rig.yaml or a Middlebury "
      "calib.txt), `--rectified` (the pair is already rectified: no "
      "rectification), `--table FILE` (a registered table.yaml), `-o,--out` "
      "(the output folder or file), `--json FILE` (a machine-readable "
      "summary), `-q,--quiet`, `-v,--verbose`, and the matcher's flags "
      "(`--matcher`, `--num-disparities`, `--min-disparity`, "
      "`--matcher-config`) wherever a command matches a pair.\n";
  std::string command;
  for (const FlagRow& row : rows) {
    if (row.command != command) {
      command = row.command;
      out += "\n## " + command +
             "\n\n| flag | value | default | what |\n"
             "|---|---|---|---|\n";
    }
    std::string value = row.kind == "flag" ? "(flag)" : row.type;
    if (row.required) value += ", required";
    out +=
        "| `" + Cell(row.names) + "` | " + Cell(value) + " | " +
        Cell(row.default_value.empty() ? "" : "`" + row.default_value + "`") +
        " | " + Cell(row.description) + " |\n";
  }
  return out;
}

nlohmann::json Json(const std::vector<FlagRow>& rows) {
  nlohmann::json out = nlohmann::json::array();
  for (const FlagRow& row : rows) {
    out.push_back({{"command", row.command},
                   {"names", row.names},
                   {"name", row.name},
                   {"kind", row.kind},
                   {"type", row.type},
                   {"default", row.default_value},
                   {"required", row.required},
                   {"description", row.description}});
  }
  return out;
}

}  // namespace flags_table

void SetupFlags(CLI::App* root) {
  auto format = std::make_shared<std::string>("markdown");
  CLI::App* cmd = root->add_subcommand(
      "flags", "Every command's flags, as docs/FLAGS.md's table or JSON");
  cmd->group("");  // not listed in --help
  cmd->add_option("--format", *format, "markdown or json")
      ->capture_default_str()
      ->check(CLI::IsMember({"markdown", "json"}));
  cmd->callback([root, format] {
    std::vector<flags_table::FlagRow> rows;
    flags_table::Collect(root, "", &rows);
    const std::string text = *format == "json"
                                 ? flags_table::Json(rows).dump(1) + "\n"
                                 : flags_table::Markdown(rows);
    std::fputs(text.c_str(), stdout);
  });
}

}  // namespace stereocell::cli
