// The shared real sequences of the tests that run on real data (EuRoC MAV
// V1_01 keyframes, TUM RGB-D fr1_rpy in its published layout), and their
// skip when one is absent (a fresh clone has no ../shared/data). The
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
// rgb.txt, depth.txt, groundtruth.txt, rgb/, depth/ (TUM RGB-D layout).
inline const std::filesystem::path kTumFr1RpyDir =
    std::filesystem::path(DPBA_SHARED_DATA_DIR) / "tum_fr1_rpy";

}  // namespace test_support
}  // namespace dpba

// Skips the test, naming `dir`, when it is not a folder; in a test body or
// a fixture's SetUp.
#define DPBA_SKIP_WITHOUT_SHARED_DATA(dir)                      \
  do {                                                          \
    if (!std::filesystem::is_directory(dir)) {                  \
      GTEST_SKIP() << "shared test data not found at " << (dir) \
                   << " (a fresh clone has no ../shared/data)"; \
    }                                                           \
  } while (false)
#define DPBA_SKIP_WITHOUT_EUROC_DATA() \
  DPBA_SKIP_WITHOUT_SHARED_DATA(::dpba::test_support::kEurocDir)
#define DPBA_SKIP_WITHOUT_TUM_DATA() \
  DPBA_SKIP_WITHOUT_SHARED_DATA(::dpba::test_support::kTumFr1RpyDir)
