// Where benchmarks find the real data ($STEREOCELL_DATA or
// <source>/../shared/data); empty if absent.
#pragma once

#include <string>

namespace stereocell::bench {
std::string DataDir();
}  // namespace stereocell::bench
