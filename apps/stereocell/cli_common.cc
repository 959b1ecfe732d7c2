#include "apps/stereocell/cli_common.h"

#include "stereocell/core/log.h"
#include "stereocell/io/file_util.h"

#include <cstdio>

namespace stereocell::cli {

void AddPairSourceFlags(CLI::App* cmd, calib::PairSourceSpec* spec) {
  cmd->add_option("--left-device", spec->left_device, "Left camera");
  cmd->add_option("--right-device", spec->right_device, "Right camera");
  cmd->add_option("--side-by-side",
                  spec->side_by_side_device,
                  "One stereo device giving both images side by side");
  cmd->add_option("--side-by-side-video",
                  spec->side_by_side_video,
                  "A side-by-side video file");
  cmd->add_option("--left-video", spec->left_video, "Left video file");
  cmd->add_option("--right-video", spec->right_video, "Right video file");
}

void AddCommonFlags(CLI::App* command, CommonFlags* flags) {
  command->add_flag(
      "-q,--quiet", flags->quiet, "No progress bars or summary on stderr");
  command->add_flag("-v,--verbose",
                    flags->verbose,
                    "Debug logging; errors show where they were raised");
  command->add_option("--json",
                      flags->json_path,
                      "Also write a machine-readable summary to this file");
}

void AddBoardTypeFlags(CLI::App* command, BoardTypeFlags* flags) {
  command
      ->add_option("--board-type",
                   flags->type,
                   "chessboard, charuco (--board counts its squares), circles "
                   "or acircles (--board counts circles per row and column "
                   "as OpenCV does, --square-mm is their spacing)")
      ->check(CLI::IsMember({"chessboard", "charuco", "circles", "acircles"}))
      ->capture_default_str();
  command
      ->add_option("--marker-mm",
                   flags->marker_mm,
                   "ChArUco: the side of its markers (smaller than "
                   "--square-mm)")
      ->check(CLI::PositiveNumber);
  command
      ->add_option("--dictionary",
                   flags->dictionary,
                   "ChArUco: the ArUco dictionary of its markers, by "
                   "OpenCV's name")
      ->capture_default_str();
}

calib::BoardSpec BoardFromFlags(const BoardTypeFlags& flags,
                                const std::string& size,
                                double square_mm) {
  return calib::MakeBoardSpec(calib::ParseBoardType(flags.type),
                              size,
                              square_mm,
                              flags.marker_mm,
                              flags.dictionary);
}

void ApplyCommonFlags(const CommonFlags& flags) {
  SetLogLevel(flags.quiet     ? LogLevel::kQuiet
              : flags.verbose ? LogLevel::kVerbose
                              : LogLevel::kNormal);
}

void ReportWritten(const std::string& path) {
  std::printf("wrote '%s'\n", path.c_str());
  std::fflush(stdout);
}

void WriteJson(io::OutputSet* outputs,
               const std::string& path,
               const nlohmann::json& json) {
  outputs->Write(path, [&](const std::string& temp) {
    io::WriteFileAtomically(temp, json.dump(2) + "\n");
  });
}

void CommitAndReport(io::OutputSet* outputs) {
  for (const auto& path : outputs->Commit()) ReportWritten(path);
}

void Say(const CommonFlags& flags, const std::string& text) {
  if (flags.quiet) return;
  std::fputs(text.c_str(), stderr);
  if (!text.empty() && text.back() != '\n') std::fputc('\n', stderr);
  std::fflush(stderr);
}

}  // namespace stereocell::cli
