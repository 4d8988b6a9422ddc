#include "common/util/memory.h"

#include <malloc.h>

#include <algorithm>
#include <atomic>
#include <fstream>
#include <string>

namespace dpba {
namespace {

// Reads a "Key:   1234 kB" line of /proc/self/status.
int64_t ReadStatusKilobytes(const std::string& key) {
  std::ifstream status("/proc/self/status");
  std::string line;
  while (std::getline(status, line)) {
    if (line.compare(0, key.size(), key) == 0 && line[key.size()] == ':') {
      return std::stoll(line.substr(key.size() + 1)) * 1024;
    }
  }
  return 0;
}

// The largest VmHWM seen before a reset.
std::atomic<int64_t> peak_before_reset{0};

}  // namespace

int64_t PeakRssBytes() {
  return std::max(peak_before_reset.load(), PeakRssSinceResetBytes());
}
int64_t CurrentRssBytes() { return ReadStatusKilobytes("VmRSS"); }
int64_t PeakRssSinceResetBytes() { return ReadStatusKilobytes("VmHWM"); }

bool ResetPeakRss() {
  peak_before_reset = PeakRssBytes();
  std::ofstream clear_refs("/proc/self/clear_refs");
  clear_refs << "5";
  clear_refs.flush();
  return static_cast<bool>(clear_refs);
}

void ReleaseFreedMemory() { malloc_trim(0); }

}  // namespace dpba
