#include "proto/mpi_comm.h"

#include <mpi.h>

#include <algorithm>
#include <cstdlib>
#include <stdexcept>

namespace dpba::proto {
namespace {

void CheckMpi(int code, const char* call) {
  if (code == MPI_SUCCESS) return;
  char text[MPI_MAX_ERROR_STRING];
  int length = 0;
  MPI_Error_string(code, text, &length);
  throw CommError(std::string(call) + " failed: " + std::string(text, length));
}

// The size in bytes of the next MPI message from `source` under `tag`, which
// stays to be received.
int64_t ProbeBytes(int source, Tag tag) {
  MPI_Status status;
  CheckMpi(MPI_Probe(source, static_cast<int>(tag), MPI_COMM_WORLD, &status),
           "MPI_Probe");
  int count = 0;
  CheckMpi(MPI_Get_count(&status, MPI_BYTE, &count), "MPI_Get_count");
  return count;
}

int WorldRank() {
  int rank = 0;
  CheckMpi(MPI_Comm_rank(MPI_COMM_WORLD, &rank), "MPI_Comm_rank");
  return rank;
}

int WorldSize() {
  int size = 1;
  CheckMpi(MPI_Comm_size(MPI_COMM_WORLD, &size), "MPI_Comm_size");
  return size;
}

}  // namespace

MpiEnvironment::MpiEnvironment(int* argc, char*** argv) {
  CheckMpi(MPI_Init(argc, argv), "MPI_Init");
  CheckMpi(MPI_Comm_set_errhandler(MPI_COMM_WORLD, MPI_ERRORS_RETURN),
           "MPI_Comm_set_errhandler");
}

MpiEnvironment::~MpiEnvironment() { MPI_Finalize(); }

MpiCommunicator::MpiCommunicator() : Communicator(WorldRank(), WorldSize()) {}

void MpiCommunicator::set_max_chunk_bytes(int64_t bytes) {
  if (bytes < 1 || bytes > kMaxChunkBytes) {
    throw std::invalid_argument("max_chunk_bytes must be in [1, " +
                                std::to_string(kMaxChunkBytes) + "], got " +
                                std::to_string(bytes));
  }
  max_chunk_bytes_ = bytes;
}

void MpiCommunicator::Abort(int code) {
  MPI_Abort(MPI_COMM_WORLD, code);
  std::_Exit(code);  // MPI_Abort does not return; this is for the compiler
}

void MpiCommunicator::SendBytes(const std::string& bytes, int destination,
                                Tag tag) {
  const uint64_t length = bytes.size();
  CheckMpi(MPI_Send(&length, 1, MPI_UINT64_T, destination,
                    static_cast<int>(tag), MPI_COMM_WORLD),
           "MPI_Send");
  const uint64_t chunk = max_chunk_bytes_;
  for (uint64_t offset = 0; offset < length; offset += chunk) {
    const int count = static_cast<int>(std::min(chunk, length - offset));
    CheckMpi(MPI_Send(bytes.data() + offset, count, MPI_BYTE, destination,
                      static_cast<int>(tag), MPI_COMM_WORLD),
             "MPI_Send");
  }
  CountSent(static_cast<int64_t>(length + sizeof(length)));
}

std::string MpiCommunicator::RecvBytes(int source, Tag tag) {
  uint64_t length = 0;
  constexpr int64_t kHeaderBytes = sizeof(length);
  const int64_t header_bytes = ProbeBytes(source, tag);
  if (header_bytes != kHeaderBytes) {
    throw CommError(DescribeOrigin(source, tag) + ": its length header has " +
                    std::to_string(header_bytes) + " bytes, expected " +
                    std::to_string(kHeaderBytes));
  }
  CheckMpi(MPI_Recv(&length, 1, MPI_UINT64_T, source, static_cast<int>(tag),
                    MPI_COMM_WORLD, MPI_STATUS_IGNORE),
           "MPI_Recv");
  std::string bytes(length, '\0');
  const uint64_t chunk = max_chunk_bytes_;
  for (uint64_t offset = 0; offset < length; offset += chunk) {
    const int count = static_cast<int>(std::min(chunk, length - offset));
    const int64_t arrived = ProbeBytes(source, tag);
    if (arrived != count) {
      throw CommError(DescribeOrigin(source, tag) + ": the chunk at byte " +
                      std::to_string(offset) + " of its " +
                      std::to_string(length) + "-byte payload has " +
                      std::to_string(arrived) + " bytes, expected " +
                      std::to_string(count) + " (chunks of at most " +
                      std::to_string(chunk) + " bytes)");
    }
    CheckMpi(MPI_Recv(bytes.data() + offset, count, MPI_BYTE, source,
                      static_cast<int>(tag), MPI_COMM_WORLD, MPI_STATUS_IGNORE),
             "MPI_Recv");
  }
  CountReceived(static_cast<int64_t>(length + sizeof(length)));
  return bytes;
}

}  // namespace dpba::proto
