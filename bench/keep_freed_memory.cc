// Every benchmark binary keeps the memory it frees for reuse, as the
// command-line tool does (see KeepFreedMemory): the timed calls then
// measure the work, not the kernel faulting in fresh pages, whatever ran
// before them in the process (glibc's own threshold moves with earlier
// frees, which made a kernel's time depend on the benchmarks run first).
#include "stereocell/core/process_memory.h"

namespace {

const bool kKept = [] {
  stereocell::KeepFreedMemory();
  return true;
}();

}  // namespace
