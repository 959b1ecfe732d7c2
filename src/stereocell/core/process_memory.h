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

}  // namespace stereocell
