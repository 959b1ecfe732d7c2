// What each fuzz target feeds its input to: the readers of every file a
// user hands stereocell and the viewer's request checks. Shared by the
// libFuzzer targets (fuzz_<target>.cc) and by the test that replays the
// committed seeds and regressions under tests/fuzz/ on every build.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace stereocell::fuzz {

// The targets: point_cloud, pfm, calib_txt, rig_yaml, json_config,
// http_request.
const std::vector<std::string>& Targets();

// Feeds `data` to `target`. A clean stereocell error is a pass; anything
// else (a crash, another exception, a hang) is a finding.
void FuzzInput(const std::string& target,
               const std::uint8_t* data,
               std::size_t size);

}  // namespace stereocell::fuzz
