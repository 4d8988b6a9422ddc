#include "common/map/evaluation.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "common/map/trajectory.h"
#include "tests/support/check_message.h"

namespace dpba {
namespace {

using test_support::CheckRejects;

constexpr double kEvoRelTol = 1e-6;  // DPBA data README: rmse to 1e-6 rel.

const std::filesystem::path kAteReferenceDir =
    std::filesystem::path(DPBA_SHARED_DATA_DIR) / "ate_reference";

std::string ReadFile(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

// The numeric fields of the object under `key` in a flat JSON object of
// objects, e.g. {"fr1_xyz/sim3": {"rmse": 0.1, ...}, ...}.
std::map<std::string, double> JsonSection(const std::string& json,
                                          const std::string& key) {
  const size_t key_pos = json.find("\"" + key + "\"");
  if (key_pos == std::string::npos) return {};
  const size_t open = json.find('{', key_pos);
  const size_t close = json.find('}', open);
  const std::string body = json.substr(open + 1, close - open - 1);
  const std::regex field(R"re("([^"]+)"\s*:\s*([-+0-9.eE]+))re");
  std::map<std::string, double> values;
  for (auto it = std::sregex_iterator(body.begin(), body.end(), field);
       it != std::sregex_iterator(); ++it) {
    values[(*it)[1]] = std::stod((*it)[2]);
  }
  return values;
}

double Statistic(const AteResult& ate, const std::string& name) {
  if (name == "rmse") return ate.rmse;
  if (name == "mean") return ate.mean;
  if (name == "median") return ate.median;
  if (name == "std") return ate.std;
  if (name == "min") return ate.min;
  if (name == "max") return ate.max;
  throw std::invalid_argument("unknown statistic '" + name + "'");
}

// The number of pairs of evo's association, by brute force: the stamps of
// the shorter trajectory (the estimate when both are as long) that have a
// stamp of the other within max_diff.
size_t BruteForcePairCount(const std::vector<TimedPose>& groundtruth,
                           const std::vector<TimedPose>& estimate,
                           double max_diff) {
  const bool estimate_longer = estimate.size() > groundtruth.size();
  const std::vector<TimedPose>& shorter =
      estimate_longer ? groundtruth : estimate;
  const std::vector<TimedPose>& longer =
      estimate_longer ? estimate : groundtruth;
  size_t count = 0;
  for (const TimedPose& query : shorter) {
    for (const TimedPose& other : longer) {
      if (std::abs(other.timestamp - query.timestamp) <= max_diff) {
        ++count;
        break;
      }
    }
  }
  return count;
}

struct ReferencePair {
  std::string name;  // key prefix in expected_ape.json
  std::string groundtruth_file;
  std::string estimate_file;
};

TEST(ComputeAte, ReproducesEvoApeReference) {
  if (!std::filesystem::is_directory(kAteReferenceDir)) {
    GTEST_SKIP() << "shared test data not found at " << kAteReferenceDir
                 << " (a fresh clone has no ../shared/data)";
  }
  const std::string json = ReadFile(kAteReferenceDir / "expected_ape.json");
  const std::vector<ReferencePair> pairs = {
      {"fr1_xyz", "freiburg1_xyz-groundtruth.txt",
       "freiburg1_xyz-ORB_kf_mono.txt"},
      {"fr2_desk", "fr2_desk_groundtruth.txt", "fr2_desk_ORB_kf_mono.txt"},
  };
  for (const ReferencePair& pair : pairs) {
    const std::vector<TimedPose> groundtruth =
        ReadTum((kAteReferenceDir / pair.groundtruth_file).string());
    const std::vector<TimedPose> estimate =
        ReadTum((kAteReferenceDir / pair.estimate_file).string());
    for (Alignment alignment : {Alignment::kSim3, Alignment::kSE3}) {
      const std::string key = pair.name + "/" + ToString(alignment);
      const std::map<std::string, double> expected = JsonSection(json, key);
      ASSERT_EQ(expected.count("rmse"), 1u) << key << " has no rmse";

      AteOptions options;
      options.alignment = alignment;
      const AteResult ate = ComputeAte(groundtruth, estimate, options);
      EXPECT_EQ(ate.num_pairs, BruteForcePairCount(groundtruth, estimate,
                                                   options.max_time_difference))
          << key;
      for (const auto& [name, value] : expected) {
        EXPECT_NEAR(Statistic(ate, name), value, kEvoRelTol * value)
            << key << " " << name;
      }
    }
  }
}

// A helix of camera-to-world poses at 20 Hz, starting at t = 100 s.
std::vector<TimedPose> HelixTrajectory(int num_poses) {
  std::vector<TimedPose> poses;
  for (int i = 0; i < num_poses; ++i) {
    const double phase = 0.1 * i;
    TimedPose pose;
    pose.timestamp = 100.0 + 0.05 * i;
    pose.world_from_cam =
        SE3(ExpSO3(Vec3(0.0, 0.0, phase)),
            Vec3(2.0 * std::cos(phase), 2.0 * std::sin(phase), 0.05 * i));
    poses.push_back(pose);
  }
  return poses;
}

// `groundtruth` moved by estimate_from_groundtruth, with each stamp shifted
// by `stamp_offset`.
std::vector<TimedPose> Transformed(const std::vector<TimedPose>& groundtruth,
                                   const Sim3& estimate_from_groundtruth,
                                   double stamp_offset) {
  std::vector<TimedPose> estimate;
  for (const TimedPose& gt : groundtruth) {
    TimedPose pose;
    pose.timestamp = gt.timestamp + stamp_offset;
    pose.world_from_cam =
        SE3(estimate_from_groundtruth.rotation * gt.world_from_cam.rotation,
            estimate_from_groundtruth * gt.world_from_cam.translation);
    estimate.push_back(pose);
  }
  return estimate;
}

TEST(ComputeAte, Sim3OfGroundTruthHasZeroErrorOnlyWithSim3Alignment) {
  const std::vector<TimedPose> groundtruth = HelixTrajectory(60);
  const Sim3 estimate_from_groundtruth(ExpSO3(Vec3(0.3, -0.5, 1.2)),
                                       Vec3(4.0, -1.0, 0.5), 0.4);
  const std::vector<TimedPose> estimate =
      Transformed(groundtruth, estimate_from_groundtruth, 0.004);

  AteOptions sim3_options;
  const AteResult sim3 = ComputeAte(groundtruth, estimate, sim3_options);
  EXPECT_EQ(sim3.num_pairs, groundtruth.size());
  EXPECT_LT(sim3.rmse, 1e-9);
  EXPECT_LT(sim3.max, 1e-9);
  EXPECT_NEAR(sim3.groundtruth_from_estimate.scale,
              1.0 / estimate_from_groundtruth.scale, 1e-9);

  AteOptions se3_options;
  se3_options.alignment = Alignment::kSE3;
  const AteResult se3 = ComputeAte(groundtruth, estimate, se3_options);
  EXPECT_EQ(se3.num_pairs, groundtruth.size());
  EXPECT_EQ(se3.groundtruth_from_estimate.scale, 1.0);
  // Shrunk by 0.4, the estimate cannot cover the helix's ~2 m radius.
  EXPECT_GT(se3.rmse, 0.5);
  EXPECT_LE(se3.min, se3.median);
  EXPECT_LE(se3.median, se3.max);
  EXPECT_LE(se3.mean, se3.rmse);
  EXPECT_NEAR(se3.std * se3.std, se3.rmse * se3.rmse - se3.mean * se3.mean,
              1e-9);
}

TEST(ComputeAte, RigidMotionOfGroundTruthHasZeroErrorWithSE3Alignment) {
  const std::vector<TimedPose> groundtruth = HelixTrajectory(40);
  const Sim3 estimate_from_groundtruth(ExpSO3(Vec3(-1.0, 0.2, 0.1)),
                                       Vec3(0.0, 3.0, -2.0), 1.0);
  AteOptions options;
  options.alignment = Alignment::kSE3;
  const AteResult ate = ComputeAte(
      groundtruth, Transformed(groundtruth, estimate_from_groundtruth, 0.0),
      options);
  EXPECT_LT(ate.rmse, 1e-9);
}

TEST(ComputeAte, PairsEachStampOfTheShorterTrajectory) {
  const std::vector<TimedPose> helix = HelixTrajectory(5);
  AteOptions options;
  options.alignment = Alignment::kSE3;
  // Ground truth with 3 poses, estimate with 5: only the 3 ground-truth
  // stamps are matched, although the estimate stamps 8 ms and 9 ms off
  // ground truth are within the limit.
  std::vector<TimedPose> groundtruth = {helix[0], helix[2], helix[4]};
  std::vector<TimedPose> estimate = helix;
  estimate[1].timestamp = helix[0].timestamp + 0.008;
  estimate[3].timestamp = helix[4].timestamp - 0.009;
  EXPECT_EQ(ComputeAte(groundtruth, estimate, options).num_pairs, 3u);
  // The other way round the estimate is shorter: again 3 pairs.
  EXPECT_EQ(ComputeAte(estimate, groundtruth, options).num_pairs, 3u);
}

TEST(ComputeAte, ReusesAGroundTruthPoseForCloseEstimates) {
  const std::vector<TimedPose> groundtruth = HelixTrajectory(5);
  // Two estimate stamps, 4 ms apart, share the ground-truth pose at 100 s.
  TimedPose near_first = groundtruth[0];
  near_first.timestamp += 0.004;
  const std::vector<TimedPose> estimate = {groundtruth[0], near_first,
                                           groundtruth[2], groundtruth[4]};
  AteOptions options;
  options.alignment = Alignment::kSE3;
  const AteResult ate = ComputeAte(groundtruth, estimate, options);
  EXPECT_EQ(ate.num_pairs, 4u);
  EXPECT_LT(ate.rmse, 1e-9);
  // A tighter limit drops the pair that is 4 ms apart.
  options.max_time_difference = 0.003;
  EXPECT_EQ(ComputeAte(groundtruth, estimate, options).num_pairs, 3u);
}

TEST(ComputeAte, NearestStampWinsRegardlessOfOrder) {
  // Unsorted ground truth with two candidates for the estimate stamp 100.0:
  // the exact one must be chosen, which the zero error shows.
  const std::vector<TimedPose> helix = HelixTrajectory(8);
  std::vector<TimedPose> groundtruth(helix.rbegin(), helix.rend());
  TimedPose decoy = helix[3];
  decoy.timestamp = helix[0].timestamp + 0.006;
  groundtruth.push_back(decoy);
  AteOptions options;
  options.alignment = Alignment::kSE3;
  const AteResult ate = ComputeAte(groundtruth, helix, options);
  EXPECT_EQ(ate.num_pairs, helix.size());
  EXPECT_LT(ate.rmse, 1e-9);
}

TEST(ComputeAte, ThrowsWithFewerThanThreePairs) {
  const std::vector<TimedPose> groundtruth = HelixTrajectory(10);
  // Only the first two estimate stamps are within 10 ms of ground truth.
  std::vector<TimedPose> estimate =
      Transformed(groundtruth, Sim3(), /*stamp_offset=*/0.0);
  for (size_t i = 2; i < estimate.size(); ++i) estimate[i].timestamp += 0.02;
  const AteOptions options;
  EXPECT_THROW(ComputeAte(groundtruth, estimate, options),
               std::invalid_argument);
  EXPECT_THROW(ComputeAte({}, estimate, options), std::invalid_argument);
}

TEST(AteOptions, CheckRejectsNonPositiveTimeDifference) {
  AteOptions options;
  std::string why;
  EXPECT_TRUE(options.Check(&why));
  options.max_time_difference = 0.0;
  EXPECT_TRUE(CheckRejects(options, "max_time_difference", 0.0));
  options.max_time_difference = std::nan("");
  EXPECT_TRUE(CheckRejects(options, "max_time_difference", std::nan("")));
  EXPECT_THROW(ComputeAte(HelixTrajectory(5), HelixTrajectory(5), options),
               std::invalid_argument);
}

TEST(Alignment, StringRoundTrip) {
  for (Alignment alignment : {Alignment::kSim3, Alignment::kSE3}) {
    Alignment parsed =
        alignment == Alignment::kSim3 ? Alignment::kSE3 : Alignment::kSim3;
    ASSERT_TRUE(FromString(ToString(alignment), &parsed));
    EXPECT_EQ(parsed, alignment);
  }
  EXPECT_EQ(ToString(Alignment::kSim3), "sim3");
  EXPECT_EQ(ToString(Alignment::kSE3), "se3");
  Alignment unused;
  EXPECT_FALSE(FromString("SIM3", &unused));
}

}  // namespace
}  // namespace dpba
