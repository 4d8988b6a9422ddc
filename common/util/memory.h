// Process memory figures from /proc (Linux).
#pragma once

#include <cstdint>

namespace dpba {

// Peak resident set size of this process (VmHWM), in bytes; 0 if unknown.
int64_t PeakRssBytes();
// Current resident set size (VmRSS), in bytes; 0 if unknown.
int64_t CurrentRssBytes();

}  // namespace dpba
