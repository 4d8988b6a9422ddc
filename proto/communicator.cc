#include "proto/communicator.h"

#include <unistd.h>

#include <cstring>

#include "common/util/memory.h"

namespace dpba::proto {

std::string DescribeOrigin(int source, Tag tag) {
  return ToString(tag) + " message (tag " +
         std::to_string(static_cast<int>(tag)) + ") from rank " +
         std::to_string(source);
}

void CheckProtocolVersion(uint32_t version, int source, Tag tag) {
  if (version == kProtocolVersion) return;
  throw CommError(DescribeOrigin(source, tag) + ": protocol version " +
                  std::to_string(version) + ", expected " +
                  std::to_string(kProtocolVersion));
}

uint32_t PeekProtocolVersion(const std::string& payload, int source, Tag tag) {
  uint32_t version = 0;
  if (payload.size() < sizeof(version)) {
    throw CommError(DescribeOrigin(source, tag) + ": the " +
                    std::to_string(payload.size()) +
                    "-byte payload is too short for a protocol version (" +
                    std::to_string(sizeof(version)) + " bytes)");
  }
  // cereal's binary archive writes the field's bytes as they are in memory.
  std::memcpy(&version, payload.data(), sizeof(version));
  return version;
}

WorkerReport DescribeRank(const Communicator& comm) {
  WorkerReport report;
  report.rank = comm.rank();
  char hostname[256] = {};
  gethostname(hostname, sizeof(hostname) - 1);
  report.hostname = hostname;
  report.peak_rss_bytes = PeakRssBytes();
  report.bytes_sent = comm.bytes_sent();
  report.bytes_received = comm.bytes_received();
  return report;
}

}  // namespace dpba::proto
