// This process's resident memory, for benchmarks and memory tests (Linux:
// /proc/self/status; elsewhere every figure is -1).
#pragma once

namespace stereocell {

// Starts a new peak: PeakResidentMb() then reports the highest resident
// memory since this call (writes "5" to /proc/self/clear_refs).
void ResetPeakResident();

// Resident memory now (VmRSS) and its peak (VmHWM), in MB; -1 when the
// system does not tell.
double ResidentMb();
double PeakResidentMb();

// Tells the C library to keep the memory this process frees for its next
// allocations instead of handing it back to the system (glibc: large blocks
// from the heap, not fresh mappings, and no trimming; elsewhere nothing).
// Each fresh page is faulted in and zeroed by the kernel at its first
// touch: on the 2-core machine of docs/BENCHMARKS.md that was 10 % of a
// live frame's time, and three quarters of the disparity hole filling's
// (16 ms of 20 on a 718 x 496 map). For processes that allocate the same
// large images again and again (the command-line tool, the live cell).
void KeepFreedMemory();

// Hands the memory freed so far back to the system (glibc: malloc_trim),
// so that a following peak measures what a call really adds.
void ReleaseFreedMemory();

}  // namespace stereocell
