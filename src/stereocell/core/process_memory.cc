#include "stereocell/core/process_memory.h"

#include <cstdio>
#include <string>

#ifdef __GLIBC__
#include <malloc.h>
#endif

namespace stereocell {
namespace {

double StatusMb(const char* key) {
  std::FILE* f = std::fopen("/proc/self/status", "r");
  if (f == nullptr) return -1;
  char line[256];
  double kb = -1;
  const std::string format = std::string(key) + ": %lf kB";
  while (std::fgets(line, sizeof(line), f) != nullptr) {
    if (std::sscanf(line, format.c_str(), &kb) == 1) break;
  }
  std::fclose(f);
  return kb < 0 ? -1 : kb / 1024.0;
}

}  // namespace

void ResetPeakResident() {
  if (std::FILE* f = std::fopen("/proc/self/clear_refs", "w")) {
    std::fputs("5", f);
    std::fclose(f);
  }
}

double ResidentMb() { return StatusMb("VmRSS"); }

double PeakResidentMb() { return StatusMb("VmHWM"); }

void KeepFreedMemory() {
#ifdef __GLIBC__
  mallopt(M_MMAP_THRESHOLD, 32 << 20);  // glibc's largest
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
#endif
}

void ReleaseFreedMemory() {
#ifdef __GLIBC__
  malloc_trim(0);
#endif
}

}  // namespace stereocell
