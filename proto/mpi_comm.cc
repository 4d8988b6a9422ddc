#include "proto/mpi_comm.h"

#include <mpi.h>
#include <unistd.h>

#include <algorithm>

#include "common/util/memory.h"

namespace dpba::proto {
namespace {

void CheckMpi(int code, const char* call) {
  if (code == MPI_SUCCESS) return;
  char text[MPI_MAX_ERROR_STRING];
  int length = 0;
  MPI_Error_string(code, text, &length);
  throw MpiError(std::string(call) + " failed: " + std::string(text, length));
}

}  // namespace

MpiEnvironment::MpiEnvironment(int* argc, char*** argv) {
  CheckMpi(MPI_Init(argc, argv), "MPI_Init");
  CheckMpi(MPI_Comm_set_errhandler(MPI_COMM_WORLD, MPI_ERRORS_RETURN),
           "MPI_Comm_set_errhandler");
}

MpiEnvironment::~MpiEnvironment() { MPI_Finalize(); }

Communicator::Communicator() {
  CheckMpi(MPI_Comm_rank(MPI_COMM_WORLD, &rank_), "MPI_Comm_rank");
  CheckMpi(MPI_Comm_size(MPI_COMM_WORLD, &size_), "MPI_Comm_size");
}

void Communicator::SendBytes(const std::string& bytes, int destination,
                             Tag tag) {
  const uint64_t length = bytes.size();
  CheckMpi(MPI_Send(&length, 1, MPI_UINT64_T, destination,
                    static_cast<int>(tag), MPI_COMM_WORLD),
           "MPI_Send");
  for (uint64_t offset = 0; offset < length; offset += kMaxChunkBytes) {
    const int count =
        static_cast<int>(std::min<uint64_t>(kMaxChunkBytes, length - offset));
    CheckMpi(MPI_Send(bytes.data() + offset, count, MPI_BYTE, destination,
                      static_cast<int>(tag), MPI_COMM_WORLD),
             "MPI_Send");
  }
  bytes_sent_ += static_cast<int64_t>(length + sizeof(length));
}

std::string Communicator::RecvBytes(int source, Tag tag) {
  uint64_t length = 0;
  CheckMpi(MPI_Recv(&length, 1, MPI_UINT64_T, source, static_cast<int>(tag),
                    MPI_COMM_WORLD, MPI_STATUS_IGNORE),
           "MPI_Recv");
  std::string bytes(length, '\0');
  for (uint64_t offset = 0; offset < length; offset += kMaxChunkBytes) {
    const int count =
        static_cast<int>(std::min<uint64_t>(kMaxChunkBytes, length - offset));
    CheckMpi(MPI_Recv(bytes.data() + offset, count, MPI_BYTE, source,
                      static_cast<int>(tag), MPI_COMM_WORLD, MPI_STATUS_IGNORE),
             "MPI_Recv");
  }
  bytes_received_ += static_cast<int64_t>(length + sizeof(length));
  return bytes;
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
