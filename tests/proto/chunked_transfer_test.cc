// The framing of proto::MpiCommunicator between two ranks, with chunks forced
// down to 7 bytes (docs/design.md "Messages"): a multi-kilobyte ClusterSetup
// and an IterationReply arrive intact, so do empty payloads and payloads of
// whole chunks, and a mismatched chunk, a mismatched length header and
// another protocol version are CommErrors that name the message. Run as
// `mpirun -np 2 chunked_transfer_test`; exits 1 on any mismatch.
#include <mpi.h>

#include <iostream>
#include <string>
#include <vector>

#include "proto/messages.h"
#include "proto/mpi_comm.h"
#include "tests/proto/samples.h"

namespace dpba::proto {
namespace {

constexpr int kChunkBytes = 7;

class Checks {
 public:
  explicit Checks(int rank) : rank_(rank) {}

  void Expect(bool ok, const std::string& what) {
    if (ok) return;
    std::cerr << "rank " << rank_ << ": FAIL: " << what << "\n";
    ++failures_;
  }

  // That `receive` throws an CommError whose message contains each of
  // `parts`.
  template <class Receive>
  void ExpectCommError(const Receive& receive,
                       const std::vector<std::string>& parts,
                       const std::string& what) {
    try {
      receive();
    } catch (const CommError& e) {
      const std::string error = e.what();
      for (const std::string& part : parts) {
        Expect(error.find(part) != std::string::npos,
               what + ": '" + error + "' does not contain '" + part + "'");
      }
      return;
    }
    Expect(false, what + ": no CommError");
  }

  int failures() const { return failures_; }

 private:
  int rank_;
  int failures_ = 0;
};

// Receives and drops the next `count` MPI messages from `source` under
// `tag`, the rest of a message whose framing was rejected.
void Drain(int source, Tag tag, int count) {
  for (int k = 0; k < count; ++k) {
    MPI_Status status;
    MPI_Probe(source, static_cast<int>(tag), MPI_COMM_WORLD, &status);
    int bytes = 0;
    MPI_Get_count(&status, MPI_BYTE, &bytes);
    std::string buffer(bytes, '\0');
    MPI_Recv(buffer.data(), bytes, MPI_BYTE, source, static_cast<int>(tag),
             MPI_COMM_WORLD, MPI_STATUS_IGNORE);
  }
}

void RunRank0(MpiCommunicator& comm, Checks& checks) {
  const ClusterSetup setup = test_support::SampleClusterSetup(8, 40);
  std::cout << "ClusterSetup of " << Serialize(setup).size() << " bytes in "
            << kChunkBytes << "-byte chunks\n";
  comm.Send(setup, 1, Tag::kClusterSetup);
  comm.SendBytes("", 1, Tag::kControl);
  comm.SendBytes(std::string(2 * kChunkBytes, 'x'), 1, Tag::kControl);

  const IterationReply reply =
      comm.Recv<IterationReply>(1, Tag::kIterationReply);
  checks.Expect(
      Serialize(reply) == Serialize(test_support::SampleIterationReply()),
      "the IterationReply differs from the one sent");

  // Chunks of 7 bytes to a receiver expecting 5.
  comm.SendBytes(std::string(20, 'y'), 1, Tag::kClusterSetup);
  // A length header of 3 bytes.
  const char header[3] = {1, 2, 3};
  MPI_Send(header, 3, MPI_BYTE, 1, static_cast<int>(Tag::kIterationReply),
           MPI_COMM_WORLD);
  FinalPoints later_version = test_support::SampleFinalPoints();
  later_version.version = kProtocolVersion + 1;
  comm.Send(later_version, 1, Tag::kFinalPoints);
}

void RunRank1(MpiCommunicator& comm, Checks& checks) {
  const ClusterSetup expected = test_support::SampleClusterSetup(8, 40);
  const ClusterSetup setup = comm.Recv<ClusterSetup>(0, Tag::kClusterSetup);
  const std::string payload = Serialize(expected);
  checks.Expect(Serialize(setup) == payload,
                "the ClusterSetup differs from the one sent");
  checks.Expect(
      comm.bytes_received() == static_cast<int64_t>(payload.size() + 8),
      "bytes_received " + std::to_string(comm.bytes_received()) +
          ", expected the payload and its 8-byte header");
  checks.Expect(comm.RecvBytes(0, Tag::kControl).empty(),
                "an empty payload arrives empty");
  checks.Expect(
      comm.RecvBytes(0, Tag::kControl) == std::string(2 * kChunkBytes, 'x'),
      "a payload of two whole chunks arrives intact");

  comm.Send(test_support::SampleIterationReply(), 0, Tag::kIterationReply);

  comm.set_max_chunk_bytes(5);
  checks.ExpectCommError([&] { comm.RecvBytes(0, Tag::kClusterSetup); },
                         {"cluster_setup message (tag 3) from rank 0",
                          "chunk at byte 0 of its 20-byte payload has 7 bytes, "
                          "expected 5"},
                         "a 7-byte chunk where 5 bytes are expected");
  Drain(0, Tag::kClusterSetup, 3);
  comm.set_max_chunk_bytes(kChunkBytes);
  checks.ExpectCommError([&] { comm.RecvBytes(0, Tag::kIterationReply); },
                         {"iteration_reply message (tag 5) from rank 0",
                          "length header has 3 bytes, expected 8"},
                         "a 3-byte length header");
  Drain(0, Tag::kIterationReply, 1);
  checks.ExpectCommError(
      [&] { comm.Recv<FinalPoints>(0, Tag::kFinalPoints); },
      {"final_points message (tag 6) from rank 0",
       "protocol version " + std::to_string(kProtocolVersion + 1) +
           ", expected " + std::to_string(kProtocolVersion)},
      "another protocol version");
}

int Run(int argc, char** argv) {
  MpiEnvironment environment(&argc, &argv);
  MpiCommunicator comm;
  if (comm.size() != 2) {
    std::cerr << "chunked_transfer_test: run with mpirun -np 2, got "
              << comm.size() << " ranks\n";
    return 2;
  }
  Checks checks(comm.rank());
  for (int64_t bad : {int64_t{0}, MpiCommunicator::kMaxChunkBytes + 1}) {
    try {
      comm.set_max_chunk_bytes(bad);
      checks.Expect(false, "set_max_chunk_bytes(" + std::to_string(bad) +
                               ") is rejected");
    } catch (const std::invalid_argument&) {
    }
  }
  comm.set_max_chunk_bytes(kChunkBytes);
  if (comm.rank() == 0) {
    RunRank0(comm, checks);
  } else {
    RunRank1(comm, checks);
  }
  return checks.failures() == 0 ? 0 : 1;
}

}  // namespace
}  // namespace dpba::proto

int main(int argc, char** argv) { return dpba::proto::Run(argc, argv); }
