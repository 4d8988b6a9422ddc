// What the master and the workers exchange messages through: a rank among
// `size` ranks that sends and receives framed byte payloads, with the
// cereal structs of messages.h on top (docs/design.md "Messages"). The MPI
// transport is MpiCommunicator (mpi_comm.h); the tests run the master and
// its workers in one process over another (tests/support/in_process_comm.h).
// A message that does not fit its framing, its protocol version or its type
// is a CommError naming its tag, its source rank and the sizes or versions
// involved.
#pragma once

#include <cstdint>
#include <exception>
#include <ostream>
#include <stdexcept>
#include <streambuf>
#include <string>

#include <cereal/archives/binary.hpp>

#include "proto/messages.h"
#include "proto/payload_archive.h"

namespace dpba::proto {

class CommError : public std::runtime_error {
 public:
  explicit CommError(const std::string& what) : std::runtime_error(what) {}
};

// The stream buffers Serialize uses: one counts the bytes written to it, one
// appends them to a string.
class ByteCountingBuffer : public std::streambuf {
 public:
  int64_t count() const { return count_; }

 protected:
  std::streamsize xsputn(const char*, std::streamsize n) override {
    count_ += n;
    return n;
  }
  int_type overflow(int_type c) override {
    if (!traits_type::eq_int_type(c, traits_type::eof())) ++count_;
    return traits_type::not_eof(c);
  }

 private:
  int64_t count_ = 0;
};

class StringAppendBuffer : public std::streambuf {
 public:
  explicit StringAppendBuffer(std::string* bytes) : bytes_(bytes) {}

 protected:
  std::streamsize xsputn(const char* data, std::streamsize n) override {
    bytes_->append(data, static_cast<size_t>(n));
    return n;
  }
  int_type overflow(int_type c) override {
    if (!traits_type::eq_int_type(c, traits_type::eof())) {
      bytes_->push_back(traits_type::to_char_type(c));
    }
    return traits_type::not_eof(c);
  }

 private:
  std::string* bytes_;
};

// Serialises a message into one buffer of exactly its size (a first pass
// counts the bytes), and back from a payload in place
// (PayloadInputArchive).
template <class Message>
std::string Serialize(const Message& message) {
  ByteCountingBuffer counter;
  {
    std::ostream stream(&counter);
    cereal::BinaryOutputArchive archive(stream);
    archive(message);
  }
  std::string bytes;
  bytes.reserve(static_cast<size_t>(counter.count()));
  StringAppendBuffer buffer(&bytes);
  {
    std::ostream stream(&buffer);
    cereal::BinaryOutputArchive archive(stream);
    archive(message);
  }
  return bytes;
}

template <class Message>
Message Deserialize(const std::string& bytes) {
  Message message;
  PayloadInputArchive archive(bytes.data(), bytes.size());
  archive(message);
  return message;
}

// "cluster_setup message (tag 3) from rank 1": how errors name a message.
std::string DescribeOrigin(int source, Tag tag);

// Throws CommError naming the message and both versions unless `version` is
// kProtocolVersion.
void CheckProtocolVersion(uint32_t version, int source, Tag tag);

// The protocol version a payload starts with: every message serialises its
// `version` first. Throws CommError when the payload is too short for one.
uint32_t PeekProtocolVersion(const std::string& payload, int source, Tag tag);

// What Recv makes of a payload from rank `source` under `tag`: its version
// is checked before the rest is read, so another version is reported as
// such even when its layout differs. Throws CommError naming the message,
// the versions or the payload's size when the version differs, the payload
// does not deserialise, or bytes are left over after the message.
template <class Message>
Message DecodeMessage(const std::string& payload, int source, Tag tag) {
  CheckProtocolVersion(PeekProtocolVersion(payload, source, tag), source, tag);
  Message message;
  PayloadInputArchive archive(payload.data(), payload.size());
  try {
    archive(message);
  } catch (const std::exception& e) {
    throw CommError(DescribeOrigin(source, tag) + ": the " +
                    std::to_string(payload.size()) +
                    "-byte payload does not deserialise: " + e.what());
  }
  const size_t consumed = archive.consumed();
  if (consumed != payload.size()) {
    throw CommError(DescribeOrigin(source, tag) + ": the message ends after " +
                    std::to_string(consumed) + " of the payload's " +
                    std::to_string(payload.size()) + " bytes");
  }
  return message;
}

class Communicator {
 public:
  virtual ~Communicator() = default;
  Communicator(const Communicator&) = delete;
  Communicator& operator=(const Communicator&) = delete;

  int rank() const { return rank_; }
  int size() const { return size_; }
  int64_t bytes_sent() const { return bytes_sent_; }
  int64_t bytes_received() const { return bytes_received_; }

  // Blocking send of one serialised message.
  template <class Message>
  void Send(const Message& message, int destination, Tag tag) {
    SendBytes(Serialize(message), destination, tag);
  }

  // Blocking receive (RecvBytes, then DecodeMessage); throws their
  // CommErrors.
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

  // Ends every rank of the job with `code`.
  [[noreturn]] virtual void Abort(int code) = 0;

  // One payload to `destination` under `tag`, and the next one from
  // `source` under `tag` (messages between two ranks under one tag arrive
  // in the order they were sent). Both count the bytes they move.
  virtual void SendBytes(const std::string& bytes, int destination,
                         Tag tag) = 0;
  virtual std::string RecvBytes(int source, Tag tag) = 0;

 protected:
  Communicator(int rank, int size) : rank_(rank), size_(size) {}
  void CountSent(int64_t bytes) { bytes_sent_ += bytes; }
  void CountReceived(int64_t bytes) { bytes_received_ += bytes; }

 private:
  int rank_ = 0;
  int size_ = 1;
  int64_t bytes_sent_ = 0;
  int64_t bytes_received_ = 0;
  bool in_exchange_ = false;
};

// This process's report: rank, host name, peak RSS and the bytes `comm`
// moved so far.
WorkerReport DescribeRank(const Communicator& comm);

}  // namespace dpba::proto
