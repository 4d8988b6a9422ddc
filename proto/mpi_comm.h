// A thin typed, RAII wrapper over MPI: messages are cereal structs, framed
// as a 64-bit length followed by the payload in chunks of at most
// kMaxChunkBytes (MPI counts are int). MPI errors become MpiError with the
// MPI error string.
#pragma once

#include <cstdint>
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

class Communicator {
 public:
  static constexpr int64_t kMaxChunkBytes = int64_t{1} << 30;  // 1 GiB

  Communicator();  // MPI_COMM_WORLD

  int rank() const { return rank_; }
  int size() const { return size_; }
  int64_t bytes_sent() const { return bytes_sent_; }
  int64_t bytes_received() const { return bytes_received_; }

  // Blocking send of one serialised message.
  template <class Message>
  void Send(const Message& message, int destination, Tag tag) {
    SendBytes(Serialize(message), destination, tag);
  }

  // Blocking receive; throws MpiError on a protocol version mismatch or a
  // payload that does not deserialise.
  template <class Message>
  Message Recv(int source, Tag tag) {
    Message message;
    try {
      message = Deserialize<Message>(RecvBytes(source, tag));
    } catch (const cereal::Exception& e) {
      throw MpiError("malformed message from rank " + std::to_string(source) +
                     ": " + e.what());
    }
    if (message.version != kProtocolVersion) {
      throw MpiError("rank " + std::to_string(source) +
                     " speaks protocol version " +
                     std::to_string(message.version) + ", expected " +
                     std::to_string(kProtocolVersion));
    }
    return message;
  }

  // The framing itself, exposed for tests and for pre-serialised payloads.
  void SendBytes(const std::string& bytes, int destination, Tag tag);
  std::string RecvBytes(int source, Tag tag);

 private:
  int rank_ = 0;
  int size_ = 1;
  int64_t bytes_sent_ = 0;
  int64_t bytes_received_ = 0;
};

// This process's report: rank, host name, peak RSS and the bytes `comm`
// moved so far.
WorkerReport DescribeRank(const Communicator& comm);

}  // namespace dpba::proto
