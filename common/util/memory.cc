#include "common/util/memory.h"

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

}  // namespace

int64_t PeakRssBytes() { return ReadStatusKilobytes("VmHWM"); }
int64_t CurrentRssBytes() { return ReadStatusKilobytes("VmRSS"); }

}  // namespace dpba
