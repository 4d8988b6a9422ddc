#include "common/util/memory.h"

#include <cstdint>
#include <cstring>
#include <memory>

#include <gtest/gtest.h>

namespace dpba {
namespace {

constexpr int64_t kBlockBytes = 64 << 20;  // well above the RSS's noise

// A block of kBlockBytes, every page written so that it is resident.
std::unique_ptr<char[]> TouchedBlock() {
  std::unique_ptr<char[]> block(new char[kBlockBytes]);
  std::memset(block.get(), 1, kBlockBytes);
  return block;
}

TEST(Memory, PeakSinceResetSeesOnlyWhatCameAfterTheReset) {
  ASSERT_GT(CurrentRssBytes(), 0);
  if (!ResetPeakRss()) GTEST_SKIP() << "/proc/self/clear_refs refuses 5";
  const int64_t start = CurrentRssBytes();
  {
    const std::unique_ptr<char[]> block = TouchedBlock();
    EXPECT_GE(CurrentRssBytes(), start + kBlockBytes * 9 / 10);
  }
  const int64_t peak = PeakRssSinceResetBytes();
  EXPECT_GE(peak, start + kBlockBytes * 9 / 10);
  ASSERT_TRUE(ResetPeakRss());
  // The block is freed: the peak from the reset is below the one before,
  // the process's peak keeps it.
  EXPECT_LT(PeakRssSinceResetBytes(), peak - kBlockBytes / 2);
  EXPECT_GE(PeakRssBytes(), peak);
}

}  // namespace
}  // namespace dpba
