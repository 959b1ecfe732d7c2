// The viewer's request checks, apart from the server so that they can be
// fuzzed and tested without a socket.
#pragma once

#include "stereocell/stereo/matcher.h"

#include <string>

namespace stereocell::cli {

// `relative` as a path inside `root`, or "" when it names anything
// outside it (absolute, "..", a link out, a NUL).
std::string InsideRunFolder(const std::string& root,
                            const std::string& relative);

// The matcher a POST /api/disparity body asks for. Returns the HTTP
// status: 200, 400 (not a JSON object) or 422 (a value out of range, an
// unknown matcher or setting), with *error set when not 200.
int ParseDisparityRequest(const std::string& body,
                          stereo::MatcherSpec* spec,
                          std::string* error);

}  // namespace stereocell::cli
