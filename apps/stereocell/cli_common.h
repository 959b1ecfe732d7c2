// What every command shares: --quiet / --verbose / --json, printing the
// artifacts it wrote, and writing JSON summaries atomically.
#pragma once

#include "stereocell/calib/board.h"
#include "stereocell/calib/pair_capture.h"
#include "stereocell/io/file_util.h"

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <string>

namespace stereocell::cli {

struct CommonFlags {
  bool quiet = false;     // no progress, no summary on stderr
  bool verbose = false;   // debug logging, file:line in errors
  std::string json_path;  // machine-readable summary, if given
};

// --board-type, --marker-mm and --dictionary: the kind of calibration
// board, beside each command's own --board and --square-mm.
struct BoardTypeFlags {
  std::string type = "chessboard";
  double marker_mm = 0;
  std::string dictionary = "DICT_5X5_100";
};
void AddBoardTypeFlags(CLI::App* command, BoardTypeFlags* flags);
// The board of --board SIZE --square-mm S and these flags.
calib::BoardSpec BoardFromFlags(const BoardTypeFlags& flags,
                                const std::string& size,
                                double square_mm);

// Adds --quiet, --verbose and --json FILE to `command`.
void AddCommonFlags(CLI::App* command, CommonFlags* flags);

// --left-device, --right-device, --side-by-side, --side-by-side-video,
// --left-video, --right-video: where pairs come from (capture, live).
void AddPairSourceFlags(CLI::App* command, calib::PairSourceSpec* spec);

// Applies the flags to the logger and progress bars.
void ApplyCommonFlags(const CommonFlags& flags);

// Prints "wrote '<path>'" on stdout: one line per artifact.
void ReportWritten(const std::string& path);

// Writes `json` into a registered file of `outputs`.
void WriteJson(io::OutputSet* outputs,
               const std::string& path,
               const nlohmann::json& json);

// Commits `outputs` and reports each written file.
void CommitAndReport(io::OutputSet* outputs);

// Human-readable text on stderr unless quiet.
void Say(const CommonFlags& flags, const std::string& text);

}  // namespace stereocell::cli
