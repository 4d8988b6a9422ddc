#include "proto/messages.h"

#include <gtest/gtest.h>

#include "proto/mpi_comm.h"

namespace dpba::proto {
namespace {

TEST(ControlMessage, RoundTrip) {
  ControlMessage message;
  message.version = kProtocolVersion + 1;  // carried, not defaulted
  message.command = Command::kAbort;
  message.reason = "map.yaml:3: field 'format': expected dpba-map";
  const ControlMessage copy = Deserialize<ControlMessage>(Serialize(message));
  EXPECT_EQ(copy.version, kProtocolVersion + 1);
  EXPECT_EQ(copy.command, Command::kAbort);
  EXPECT_EQ(copy.reason, message.reason);
}

TEST(ControlMessage, ConfigureCarriesTheLogLevel) {
  ControlMessage message;
  message.command = Command::kConfigure;
  message.log_level = "debug";
  const ControlMessage copy = Deserialize<ControlMessage>(Serialize(message));
  EXPECT_EQ(copy.command, Command::kConfigure);
  EXPECT_EQ(copy.log_level, "debug");
}

TEST(WorkerReport, RoundTrip) {
  WorkerReport report;
  report.version = kProtocolVersion + 1;  // carried, not defaulted
  report.rank = 4;
  report.hostname = "node07";
  report.peak_rss_bytes = int64_t{5} << 33;
  report.bytes_sent = 123456789012;
  report.bytes_received = 42;
  report.error = "out of memory";
  const WorkerReport copy = Deserialize<WorkerReport>(Serialize(report));
  EXPECT_EQ(copy.version, kProtocolVersion + 1);
  EXPECT_EQ(copy.rank, 4);
  EXPECT_EQ(copy.hostname, "node07");
  EXPECT_EQ(copy.peak_rss_bytes, report.peak_rss_bytes);
  EXPECT_EQ(copy.bytes_sent, report.bytes_sent);
  EXPECT_EQ(copy.bytes_received, 42);
  EXPECT_EQ(copy.error, "out of memory");
}

TEST(Deserialize, TruncatedPayloadThrows) {
  WorkerReport report;
  report.hostname = "a-rather-long-host-name";
  std::string bytes = Serialize(report);
  bytes.resize(bytes.size() / 2);
  EXPECT_THROW(Deserialize<WorkerReport>(bytes), cereal::Exception);
}

}  // namespace
}  // namespace dpba::proto
