// The shared EuRoC V1_01 sequence of the tests that run on real data, and
// their skip when it is absent (a fresh clone has no ../shared/data). The
// folder comes from the test binaries' DPBA_SHARED_DATA_DIR
// (tests/CMakeLists.txt).
//
//   TEST(EurocCalibration, StereoExtrinsicOfTheEurocRig) {
//     DPBA_SKIP_WITHOUT_EUROC_DATA();
//     ReadEurocCamera((test_support::kEurocDir / "cam0" / "sensor.yaml")
//                         .string());
//     ...
//   }
#pragma once

#include <filesystem>

#include <gtest/gtest.h>

namespace dpba {
namespace test_support {

// cam0/ and cam1/ (images and sensor.yaml), groundtruth_cam0.tum.
inline const std::filesystem::path kEurocDir =
    std::filesystem::path(DPBA_SHARED_DATA_DIR) / "euroc_v101";

}  // namespace test_support
}  // namespace dpba

// Skips the test, naming kEurocDir, when it is not a folder; in a test body
// or a fixture's SetUp.
#define DPBA_SKIP_WITHOUT_EUROC_DATA()                                     \
  do {                                                                     \
    if (!std::filesystem::is_directory(::dpba::test_support::kEurocDir)) { \
      GTEST_SKIP() << "shared test data not found at "                     \
                   << ::dpba::test_support::kEurocDir                      \
                   << " (a fresh clone has no ../shared/data)";            \
    }                                                                      \
  } while (false)
