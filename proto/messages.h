// Messages between the master (rank 0) and the workers, as
// cereal-serialisable structs (docs/design.md "Messages"). Every message
// carries the protocol version; a receiver rejects any other version.
#pragma once

#include <cstdint>
#include <string>

#include <cereal/types/string.hpp>

namespace dpba::proto {

constexpr uint32_t kProtocolVersion = 2;

// MPI tags, one per message type.
enum class Tag : int {
  kControl = 1,
  kWorkerReport = 2,
};
// "control", "worker_report", ...; "unknown" for a value without a name.
std::string ToString(Tag tag);

// What the master tells a worker to do next.
enum class Command : uint8_t {
  kFinish = 0,     // report and exit normally
  kAbort = 1,      // the run failed on the master; exit without output
  kConfigure = 2,  // apply `log_level`, then wait for the next command
};

struct ControlMessage {
  uint32_t version = kProtocolVersion;
  Command command = Command::kFinish;
  std::string reason;     // for kAbort: the master's error message
  std::string log_level;  // for kConfigure: the run's logging.level

  template <class Archive>
  void serialize(Archive& ar) {
    ar(version, command, reason, log_level);
  }
};

// A worker's account of itself, sent in reply to kFinish, or instead of it
// when the worker failed (`error` non-empty).
struct WorkerReport {
  uint32_t version = kProtocolVersion;
  int32_t rank = 0;
  std::string hostname;
  int64_t peak_rss_bytes = 0;
  int64_t bytes_sent = 0;
  int64_t bytes_received = 0;
  std::string error;

  template <class Archive>
  void serialize(Archive& ar) {
    ar(version, rank, hostname, peak_rss_bytes, bytes_sent, bytes_received,
       error);
  }
};

}  // namespace dpba::proto
