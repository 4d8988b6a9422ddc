// A thin typed, RAII wrapper over MPI: messages are cereal structs, framed
// as a 64-bit length followed by the payload in chunks of at most
// max_chunk_bytes() (MPI counts are int; docs/design.md "Messages"). MPI
// errors become MpiError with the MPI error string; a message that does not
// fit its framing, its protocol version or its type is an MpiError naming
// its tag, its source rank and the sizes or versions involved.
#pragma once

#include <cstdint>
#include <exception>
#include <sstream>
#include <stdexcept>
#include <string>

#include <cereal/archives/binary.hpp>

#include "proto/messages.h"

namespace dpba::proto {

class MpiError : public std::runtime_error {
 public:
  explicit MpiError(const std::string& what) : std::runtime_error(what) {}
};

// Initialises MPI in its constructor and finalises it in its destructor.
// Errors on MPI_COMM_WORLD are returned (and thrown as MpiError), not fatal.
class MpiEnvironment {
 public:
  MpiEnvironment(int* argc, char*** argv);
  ~MpiEnvironment();
  MpiEnvironment(const MpiEnvironment&) = delete;
  MpiEnvironment& operator=(const MpiEnvironment&) = delete;
};

// Serialises a message to bytes and back (what Send/Recv do around MPI).
template <class Message>
std::string Serialize(const Message& message) {
  std::ostringstream stream;
  {
    cereal::BinaryOutputArchive archive(stream);
    archive(message);
  }
  return stream.str();
}

template <class Message>
Message Deserialize(const std::string& bytes) {
  Message message;
  std::istringstream stream(bytes);
  cereal::BinaryInputArchive archive(stream);
  archive(message);
  return message;
}

// "cluster_setup message (tag 3) from rank 1": how errors name a message.
std::string DescribeOrigin(int source, Tag tag);

// Throws MpiError naming the message and both versions unless `version` is
// kProtocolVersion.
void CheckProtocolVersion(uint32_t version, int source, Tag tag);

// The protocol version a payload starts with: every message serialises its
// `version` first. Throws MpiError when the payload is too short for one.
uint32_t PeekProtocolVersion(const std::string& payload, int source, Tag tag);

// What Recv makes of a payload from rank `source` under `tag`: its version
// is checked before the rest is read, so another version is reported as
// such even when its layout differs. Throws MpiError naming the message, the
// versions or the payload's size when the version differs, the payload does
// not deserialise, or bytes are left over after the message.
template <class Message>
Message DecodeMessage(const std::string& payload, int source, Tag tag) {
  CheckProtocolVersion(PeekProtocolVersion(payload, source, tag), source, tag);
  Message message;
  std::istringstream stream(payload);
  try {
    cereal::BinaryInputArchive archive(stream);
    archive(message);
  } catch (const std::exception& e) {
    throw MpiError(DescribeOrigin(source, tag) + ": the " +
                   std::to_string(payload.size()) +
                   "-byte payload does not deserialise: " + e.what());
  }
  const auto consumed = static_cast<size_t>(stream.tellg());
  if (consumed != payload.size()) {
    throw MpiError(DescribeOrigin(source, tag) + ": the message ends after " +
                   std::to_string(consumed) + " of the payload's " +
                   std::to_string(payload.size()) + " bytes");
  }
  return message;
}

class Communicator {
 public:
  static constexpr int64_t kMaxChunkBytes = int64_t{1} << 30;  // 1 GiB

  Communicator();  // MPI_COMM_WORLD

  int rank() const { return rank_; }
  int size() const { return size_; }
  int64_t bytes_sent() const { return bytes_sent_; }
  int64_t bytes_received() const { return bytes_received_; }

  // The payload travels in chunks of this many bytes, the last one shorter;
  // sender and receiver must agree. Tests force tiny chunks; in [1,
  // kMaxChunkBytes] (std::invalid_argument otherwise), kMaxChunkBytes by
  // default.
  int64_t max_chunk_bytes() const { return max_chunk_bytes_; }
  void set_max_chunk_bytes(int64_t bytes);

  // Blocking send of one serialised message.
  template <class Message>
  void Send(const Message& message, int destination, Tag tag) {
    SendBytes(Serialize(message), destination, tag);
  }

  // Blocking receive (RecvBytes, then DecodeMessage); throws their
  // MpiErrors.
  template <class Message>
  Message Recv(int source, Tag tag) {
    return DecodeMessage<Message>(RecvBytes(source, tag), source, tag);
  }

  // True while the ranks are inside the solver's exchange (from the master's
  // kSolve until the workers' last reply), where a rank that fails cannot
  // rely on its peers listening for a control message; it then ends the
  // whole job with Abort instead of leaving them blocked.
  bool in_exchange() const { return in_exchange_; }
  void set_in_exchange(bool in_exchange) { in_exchange_ = in_exchange; }

  // MPI_Abort on MPI_COMM_WORLD: every rank of the job ends with `code`.
  [[noreturn]] void Abort(int code);

  // The framing itself, exposed for tests and for pre-serialised payloads.
  // RecvBytes checks the size of every MPI message that arrives
  // (MPI_Get_count) against the framing and throws MpiError naming the
  // message and both sizes when they differ.
  void SendBytes(const std::string& bytes, int destination, Tag tag);
  std::string RecvBytes(int source, Tag tag);

 private:
  int rank_ = 0;
  int size_ = 1;
  int64_t max_chunk_bytes_ = kMaxChunkBytes;
  int64_t bytes_sent_ = 0;
  int64_t bytes_received_ = 0;
  bool in_exchange_ = false;
};

// This process's report: rank, host name, peak RSS and the bytes `comm`
// moved so far.
WorkerReport DescribeRank(const Communicator& comm);

}  // namespace dpba::proto
