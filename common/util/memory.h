// Process memory figures from /proc (Linux).
#pragma once

#include <cstdint>

namespace dpba {

// Peak resident set size of this process, in bytes (VmHWM, and the peaks
// before each ResetPeakRss); 0 if unknown.
int64_t PeakRssBytes();
// Current resident set size (VmRSS), in bytes; 0 if unknown.
int64_t CurrentRssBytes();
// Resets VmHWM to the current RSS (writes 5 to /proc/self/clear_refs, Linux
// 4.0 and later), so that PeakRssSinceResetBytes() gives the peak from here
// on; false when the kernel refuses (it then keeps the process's peak).
bool ResetPeakRss();
// VmHWM: the peak since the last ResetPeakRss that worked, in bytes.
int64_t PeakRssSinceResetBytes();
// Gives the heap's free memory back to the system (glibc's malloc_trim), so
// that the RSS falls after large structures are freed.
void ReleaseFreedMemory();

}  // namespace dpba
