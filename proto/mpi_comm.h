// The MPI transport: a thin RAII wrapper over MPI_COMM_WORLD whose payloads
// are framed as a 64-bit length followed by the bytes in chunks of at most
// max_chunk_bytes() (MPI counts are int; docs/design.md "Messages"). MPI
// errors become CommError with the MPI error string, as do payloads that do
// not fit their framing.
#pragma once

#include <cstdint>
#include <string>

#include "proto/communicator.h"

namespace dpba::proto {

// Initialises MPI in its constructor and finalises it in its destructor.
// Errors on MPI_COMM_WORLD are returned (and thrown as CommError), not fatal.
class MpiEnvironment {
 public:
  MpiEnvironment(int* argc, char*** argv);
  ~MpiEnvironment();
  MpiEnvironment(const MpiEnvironment&) = delete;
  MpiEnvironment& operator=(const MpiEnvironment&) = delete;
};

class MpiCommunicator final : public Communicator {
 public:
  static constexpr int64_t kMaxChunkBytes = int64_t{1} << 30;  // 1 GiB

  MpiCommunicator();  // MPI_COMM_WORLD

  // The payload travels in chunks of this many bytes, the last one shorter;
  // sender and receiver must agree. Tests force tiny chunks; in [1,
  // kMaxChunkBytes] (std::invalid_argument otherwise), kMaxChunkBytes by
  // default.
  int64_t max_chunk_bytes() const { return max_chunk_bytes_; }
  void set_max_chunk_bytes(int64_t bytes);

  // MPI_Abort on MPI_COMM_WORLD.
  [[noreturn]] void Abort(int code) override;

  // RecvBytes checks the size of every MPI message that arrives
  // (MPI_Get_count) against the framing and throws CommError naming the
  // message and both sizes when they differ.
  void SendBytes(const std::string& bytes, int destination, Tag tag) override;
  std::string RecvBytes(int source, Tag tag) override;

 private:
  int64_t max_chunk_bytes_ = kMaxChunkBytes;
};

}  // namespace dpba::proto
