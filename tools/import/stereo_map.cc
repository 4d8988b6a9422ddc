#include "tools/import/stereo_map.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <memory>
#include <optional>
#include <stdexcept>
#include <utility>
#include <vector>

#include <spdlog/spdlog.h>
#include <Eigen/Dense>

#include "common/geometry/image.h"
#include "common/map/trajectory.h"
#include "common/util/options.h"
#include "common/util/timer.h"

namespace dpba {
namespace importer {
namespace {

constexpr double kDegToRad = 3.14159265358979323846 / 180.0;

// A keyframe that may observe a point: its index, the projection and the
// point's distance from it.
struct TargetView {
  size_t frame = 0;
  Vec2 uv = Vec2::Zero();
  double distance = 0.0;
};

// The keyframes that may observe a point at `point_world` hosted by frame
// `host`, by the geometry of ObservationOptions.
std::vector<TargetView> Targets(const Map& map,
                                const std::vector<Vec3>& centres, size_t host,
                                const Vec3& point_world,
                                const ObservationOptions& options) {
  const double min_cos = std::cos(options.max_view_angle_deg * kDegToRad);
  const Vec3 host_ray = (point_world - centres[host]).normalized();
  std::vector<TargetView> targets;
  for (size_t j = 0; j < map.frames.size(); ++j) {
    if (j == host ||
        (centres[j] - centres[host]).norm() > options.max_baseline) {
      continue;
    }
    if ((point_world - centres[j]).normalized().dot(host_ray) < min_cos) {
      continue;
    }
    const Vec3 point_cam = map.frames[j].cam_from_world * point_world;
    Vec2 uv;
    if (!map.camera.Project(point_cam, &uv) ||
        !map.camera.IsInImage(uv, options.image_margin)) {
      continue;
    }
    targets.push_back({j, uv, point_cam.norm()});
  }
  return targets;
}

}  // namespace

bool ObservationOptions::Check(std::string* why) const {
  return CheckField(max_baseline > 0.0, "max_baseline", "> 0", max_baseline,
                    why) &&
         CheckField(max_view_angle_deg > 0.0 && max_view_angle_deg <= 180.0,
                    "max_view_angle_deg", "in (0, 180]", max_view_angle_deg,
                    why) &&
         CheckField(image_margin >= 0.0, "image_margin", ">= 0", image_margin,
                    why) &&
         CheckField(max_depth_difference > 0.0, "max_depth_difference", "> 0",
                    max_depth_difference, why) &&
         CheckField(max_intensity_difference > 0.0, "max_intensity_difference",
                    "> 0", max_intensity_difference, why) &&
         CheckField(max_shift_px >= 0.0, "max_shift_px", ">= 0", max_shift_px,
                    why);
}

bool PoseDriftOptions::Check(std::string* why) const {
  return ToOdometryDrift().Check(why) &&
         CheckField(seed >= 0, "seed", ">= 0", seed, why);
}

bool PoseDriftOptions::Enabled() const {
  return rotation_sigma_deg > 0.0 || translation_sigma > 0.0 ||
         frame_rotation_sigma_deg > 0.0 || frame_translation_sigma > 0.0;
}

synth::OdometryDriftOptions PoseDriftOptions::ToOdometryDrift() const {
  synth::OdometryDriftOptions odometry;
  odometry.rotation_sigma_deg = rotation_sigma_deg;
  odometry.translation_sigma = translation_sigma;
  odometry.frame_rotation_sigma_deg = frame_rotation_sigma_deg;
  odometry.frame_translation_sigma = frame_translation_sigma;
  return odometry;
}

bool StereoMapOptions::Check(std::string* why) const {
  return association.Check(why) && stereo.Check(why) && points.Check(why) &&
         observations.Check(why) && loops.Check(why) && drift.Check(why);
}

StereoMap BuildStereoMap(const StereoSequence& sequence,
                         const StereoMapOptions& options) {
  const bool rgbd = !sequence.depth_images.empty();
  std::string why;
  if (rgbd && !CheckDepthScale(sequence.depth_scale, &why)) {
    throw std::invalid_argument(why);
  }
  const EurocCamera left = ReadCalibration(sequence.left_calibration);
  Association association =
      AssociatePoses(ListImages(sequence.left_images), ReadTum(sequence.poses),
                     sequence.poses, options.association);
  if (options.drift.Enabled()) {
    const PoseDriftOptions& drift = options.drift;
    spdlog::info(
        "import: drifting the poses: drift.rotation_sigma_deg {}, "
        "drift.translation_sigma {}, drift.frame_rotation_sigma_deg {}, "
        "drift.frame_translation_sigma {}, drift.seed {}",
        drift.rotation_sigma_deg, drift.translation_sigma,
        drift.frame_rotation_sigma_deg, drift.frame_translation_sigma,
        drift.seed);
    std::vector<SE3> world_from_cam;
    for (const PosedImage& posed : association.images) {
      world_from_cam.push_back(posed.world_from_cam);
    }
    const synth::OdometryDrift drifted =
        synth::DriftTrajectory(world_from_cam, drift.ToOdometryDrift(),
                               static_cast<uint64_t>(drift.seed));
    for (size_t i = 0; i < association.images.size(); ++i) {
      association.images[i].world_from_cam = drifted.world_from_cam[i];
    }
  }
  const double max_time_difference = options.association.max_time_difference;
  // One of the depth sources: depth images, or the right images and a rig.
  std::vector<SequenceImage> depth_images;
  std::vector<SequenceImage> right_images;
  std::optional<EurocCamera> right;
  std::optional<StereoRig> rig;
  if (rgbd) {
    depth_images =
        MatchImages(association.images, ListImages(sequence.depth_images),
                    max_time_difference, "depth image");
  } else {
    right_images =
        MatchImages(association.images, ListImages(sequence.right_images),
                    max_time_difference, "stereo image");
    right = ReadCalibration(sequence.right_calibration);
    rig.emplace(left.camera, right->camera,
                RightFromLeft(left, sequence.left_calibration, *right,
                              sequence.right_calibration),
                options.stereo);
  }

  StereoMap result;
  result.num_skipped_images = association.num_skipped;
  Map& map = result.map;
  map.camera = left.camera;
  std::vector<Vec3> centres;
  std::vector<LoopFeatures> loop_features;
  for (size_t i = 0; i < association.images.size(); ++i) {
    const PosedImage& posed = association.images[i];
    Frame frame;
    frame.id = static_cast<FrameId>(i);
    frame.timestamp = 1e-9 * posed.image.timestamp_ns;
    frame.image = "images/" + std::to_string(posed.image.timestamp_ns) + ".png";
    frame.cam_from_world = posed.world_from_cam.Inverse();
    map.frames.push_back(frame);
    centres.push_back(posed.world_from_cam.translation);
  }

  // The keyframes' images, depths and points first: observations check the
  // targets' depth and grey levels.
  std::vector<std::unique_ptr<KeyframeDepth>> depths;
  std::vector<Image> grey;
  std::vector<Vec3> points_world;
  ImportTimes& times = result.times;
  for (size_t i = 0; i < association.images.size(); ++i) {
    auto start = std::chrono::steady_clock::now();
    const cv::Mat image =
        LoadGreyImage(association.images[i].image.path, left.camera);
    times.images += SecondsSince(start);
    start = std::chrono::steady_clock::now();
    if (rgbd) {
      depths.push_back(std::make_unique<DepthImage>(
          left.camera, LoadDepthImage(depth_images[i].path, left.camera),
          sequence.depth_scale));
    } else {
      depths.push_back(std::make_unique<StereoPairDepth>(
          *rig, rig->ComputeDisparity(image, LoadGreyImage(right_images[i].path,
                                                           right->camera))));
    }
    times.depth += SecondsSince(start);
    start = std::chrono::steady_clock::now();
    const KeyframeDepth& depth = *depths.back();
    const KeyframePoints points =
        SelectPointsWithDepth(image, depth, options.points, i);
    result.num_selected += points.num_selected;
    const SE3& world_from_cam = association.images[i].world_from_cam;
    for (const DepthPoint& p : points.points) {
      Point point;
      point.id = static_cast<PointId>(map.points.size());
      point.host = map.frames[i].id;
      point.uv_host = p.uv;
      point.inv_dist_host = p.inv_dist;
      Vec3 bearing;
      map.camera.Unproject(p.uv, &bearing);  // succeeded for the depth
      points_world.push_back(world_from_cam * (bearing / p.inv_dist));
      map.points.push_back(point);
    }
    times.points += SecondsSince(start);
    if (options.loops.enabled) {
      start = std::chrono::steady_clock::now();
      loop_features.push_back(ExtractLoopFeatures(image, depth, left.camera,
                                                  options.loops.measurement));
      times.loop_features += SecondsSince(start);
    }
    result.images.push_back(image);
    grey.emplace_back(image);
    spdlog::debug("import: keyframe {}: {} of {} selected points with depth", i,
                  points.points.size(), points.num_selected);
  }

  const auto observations_start = std::chrono::steady_clock::now();
  // The candidates the geometry and the target's depth allow, with their
  // grey-level difference target − host.
  struct Candidate {
    size_t point = 0;
    size_t target = 0;
    double difference = 0.0;
    double gradient = 0.0;  // |∇I| of the target at the projection
  };
  const ObservationOptions& rules = options.observations;
  ObservationReport& report = result.observations;
  std::vector<Candidate> candidates;
  for (size_t q = 0; q < map.points.size(); ++q) {
    const Point& point = map.points[q];
    const auto host = static_cast<size_t>(point.host);
    const float host_intensity =
        grey[host].InterpolateIntensity(point.uv_host.x(), point.uv_host.y());
    for (const TargetView& view :
         Targets(map, centres, host, points_world[q], rules)) {
      ++report.candidates;
      const std::optional<double> inv_dist =
          depths[view.frame]->InverseDistanceAt(view.uv);
      if (!inv_dist) {
        ++report.without_target_depth;
      } else if (std::abs(1.0 / *inv_dist - view.distance) >
                 rules.max_depth_difference * view.distance) {
        ++report.rejected_depth;
        continue;
      }
      if (!grey[view.frame].InBounds(view.uv.x(), view.uv.y(), 0.0)) {
        ++report.rejected_intensity;
        continue;
      }
      const Eigen::Vector3f target =
          grey[view.frame].Interpolate(view.uv.x(), view.uv.y());
      candidates.push_back({q, view.frame,
                            target[0] - static_cast<double>(host_intensity),
                            target.tail<2>().cast<double>().norm()});
    }
  }
  // The grey level is compared after the pair's median difference, the
  // exposure change between host and target (a common offset; eq. 2's b).
  std::map<std::pair<size_t, size_t>, std::vector<double>> pair_differences;
  for (const Candidate& c : candidates) {
    pair_differences[{static_cast<size_t>(map.points[c.point].host), c.target}]
        .push_back(c.difference);
  }
  // Per host-target pair: the median difference and the candidates.
  struct PairOffset {
    double median = 0.0;
    double weight = 0.0;
  };
  std::map<std::pair<size_t, size_t>, PairOffset> pair_offset;
  for (auto& [pair, differences] : pair_differences) {
    const auto middle = differences.begin() + differences.size() / 2;
    std::nth_element(differences.begin(), middle, differences.end());
    pair_offset[pair] = {*middle, static_cast<double>(differences.size())};
  }
  // Brightness offsets b_i of eq. (2) (with a = 0): the pairs' median
  // differences are b_target − b_host, solved in least squares, weighted by
  // the pairs' candidates; a weak pull of every b_i to 0 fixes each
  // connected component's common offset.
  {
    constexpr double kPullToZero = 1e-3;  // against weights >= 1
    const auto n = static_cast<Eigen::Index>(map.frames.size());
    Eigen::MatrixXd normal = kPullToZero * Eigen::MatrixXd::Identity(n, n);
    Eigen::VectorXd rhs = Eigen::VectorXd::Zero(n);
    for (const auto& [pair, offset_of_pair] : pair_offset) {
      const auto host = static_cast<Eigen::Index>(pair.first);
      const auto target = static_cast<Eigen::Index>(pair.second);
      const double weight = offset_of_pair.weight;
      const double offset = offset_of_pair.median;
      normal(host, host) += weight;
      normal(target, target) += weight;
      normal(host, target) -= weight;
      normal(target, host) -= weight;
      rhs[target] += weight * offset;
      rhs[host] -= weight * offset;
    }
    const Eigen::VectorXd b = normal.ldlt().solve(rhs);
    for (Eigen::Index i = 0; i < n; ++i) map.frames[i].b = b[i];
  }
  for (const Candidate& c : candidates) {
    const Point& point = map.points[c.point];
    const double offset =
        pair_offset.at({static_cast<size_t>(point.host), c.target}).median;
    if (std::abs(c.difference - offset) >
        rules.max_intensity_difference + rules.max_shift_px * c.gradient) {
      ++report.rejected_intensity;
      continue;
    }
    map.observations.push_back({point.id, map.frames[c.target].id});
  }
  times.observations = SecondsSince(observations_start);
  if (options.loops.enabled) {
    const auto start = std::chrono::steady_clock::now();
    result.loops =
        MeasureLoops(loop_features, result.images, grey, options.loops, &map);
    times.loops = SecondsSince(start);
  }
  map.RebuildIndex();
  return result;
}

}  // namespace importer
}  // namespace dpba
