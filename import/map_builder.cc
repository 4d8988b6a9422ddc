#include "import/map_builder.h"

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
#include "common/util/options.h"
#include "common/util/progress.h"
#include "common/util/timer.h"
#include "import/image_sequence.h"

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
  double cos_view_angle = 1.0;  // between the host's and the target's rays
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
    const double cos_view_angle =
        (point_world - centres[j]).normalized().dot(host_ray);
    if (cos_view_angle < min_cos) continue;
    const Vec3 point_cam = map.frames[j].cam_from_world * point_world;
    Vec2 uv;
    if (!map.camera.Project(point_cam, &uv) ||
        !map.camera.IsInImage(uv, options.image_margin)) {
      continue;
    }
    targets.push_back({j, uv, point_cam.norm(), cos_view_angle});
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
                    why) &&
         CheckField(max_per_point >= 0, "max_per_point", ">= 0", max_per_point,
                    why);
}

bool MapBuilderOptions::Check(std::string* why) const {
  return keyframes.Check(why) && stereo.Check(why) && points.Check(why) &&
         observations.Check(why) && loops.Check(why);
}

ImportedMap ReadKeyframes(const Sequence& sequence,
                          const MapBuilderOptions& options) {
  std::string why;
  if (!options.Check(&why)) {
    throw std::invalid_argument("MapBuilderOptions: " + why);
  }
  const bool rgbd = sequence.depth_source == DepthSource::kDepthImages;
  if (rgbd && !CheckDepthScale(sequence.depth_scale, &why)) {
    throw std::invalid_argument(why);
  }
  ImportedMap result;
  if (!rgbd) {
    result.stereo_rig = std::make_unique<StereoRig>(
        sequence.camera, sequence.stereo->camera,
        sequence.stereo->right_from_left, options.stereo);
  }
  const StereoRig* const rig = result.stereo_rig.get();
  Map& map = result.map;
  map.camera = sequence.camera;
  map.groundtruth = sequence.groundtruth;
  KeyframeReference reference;  // the last keyframe's points
  ImportTimes& times = result.times;
  ProgressLog progress("import: images (keyframes, depth, points)",
                       static_cast<int64_t>(sequence.frames.size()));
  for (size_t f = 0; f < sequence.frames.size(); ++f) {
    const SequenceFrame& frame_in = sequence.frames[f];
    progress.Advance();
    ++result.num_images;
    auto start = std::chrono::steady_clock::now();
    const cv::Mat image = LoadGreyImage(frame_in.image, sequence.camera);
    times.images += SecondsSince(start);
    start = std::chrono::steady_clock::now();
    const SE3 cam_from_world = frame_in.world_from_cam.Inverse();
    Image frame_image(image);
    const bool is_keyframe =
        f == 0 ||
        (options.keyframes.every > 0
             ? f % static_cast<size_t>(options.keyframes.every) == 0
             : PassesKeyframeThreshold(MeasureMotion(reference, cam_from_world,
                                                     frame_image, map.camera),
                                       options.keyframes, map.camera));
    times.keyframes += SecondsSince(start);
    if (!is_keyframe) continue;

    const size_t i = map.frames.size();
    Frame frame;
    frame.id = static_cast<FrameId>(i);
    frame.timestamp = 1e-9 * frame_in.timestamp_ns;
    frame.image = "images/" + std::to_string(frame_in.timestamp_ns) + ".png";
    frame.cam_from_world = cam_from_world;
    map.frames.push_back(frame);

    start = std::chrono::steady_clock::now();
    std::vector<std::unique_ptr<KeyframeDepth>>& depths = result.depths;
    if (rgbd) {
      depths.push_back(std::make_unique<DepthImage>(
          map.camera, LoadDepthImage(frame_in.depth, map.camera),
          sequence.depth_scale));
    } else {
      depths.push_back(std::make_unique<StereoPairDepth>(
          *rig,
          rig->ComputeDisparity(
              image, LoadGreyImage(frame_in.depth, sequence.stereo->camera))));
    }
    times.depth += SecondsSince(start);
    start = std::chrono::steady_clock::now();
    const KeyframeDepth& depth = *depths.back();
    const KeyframePoints points =
        SelectPointsWithDepth(image, depth, options.points, i);
    result.num_selected += points.num_selected;
    reference = KeyframeReference();
    reference.cam_from_world = cam_from_world;
    for (const DepthPoint& p : points.points) {
      Point point;
      point.id = static_cast<PointId>(map.points.size());
      point.host = frame.id;
      point.uv_host = p.uv;
      point.inv_dist_host = p.inv_dist;
      Vec3 bearing;
      map.camera.Unproject(p.uv, &bearing);  // succeeded for the depth
      const Vec3 point_cam = bearing / p.inv_dist;
      map.points.push_back(point);
      reference.uv.push_back(p.uv);
      reference.intensity.push_back(frame_image.InterpolateIntensity(
          p.uv.x(), p.uv.y(), ImageInterpolation::kBilinear));
      reference.point_cam.push_back(point_cam);
    }
    times.points += SecondsSince(start);
    if (options.loops.enabled) {
      start = std::chrono::steady_clock::now();
      result.loop_features.push_back(ExtractLoopFeatures(
          image, depth, map.camera, options.loops.measurement));
      times.loop_features += SecondsSince(start);
    }
    result.images.push_back(image);
    result.grey.push_back(std::move(frame_image));
    spdlog::debug(
        "import: keyframe {} (image {}): {} of {} selected points "
        "with depth",
        i, f, points.points.size(), points.num_selected);
  }
  progress.Finish();
  spdlog::info("import: {} of {} images are keyframes", map.frames.size(),
               result.num_images);
  return result;
}

void ConnectKeyframes(const MapBuilderOptions& options, ImportedMap* imported) {
  std::string why;
  if (!options.Check(&why)) {
    throw std::invalid_argument("MapBuilderOptions: " + why);
  }
  Map& map = imported->map;
  const std::vector<Image>& grey = imported->grey;
  const std::vector<std::unique_ptr<KeyframeDepth>>& depths = imported->depths;
  map.observations.clear();
  map.loops.clear();
  std::vector<Vec3> centres;
  for (const Frame& frame : map.frames) {
    centres.push_back(frame.cam_from_world.Inverse().translation);
  }
  map.RebuildIndex();
  std::vector<Vec3> points_world(map.points.size());
  for (size_t q = 0; q < map.points.size(); ++q) {
    PointInWorld(map, map.points[q], &points_world[q]);  // had a depth
  }

  const auto observations_start = std::chrono::steady_clock::now();
  // The candidates the geometry and the target's depth allow, with their
  // grey-level difference target − host.
  struct Candidate {
    size_t point = 0;
    size_t target = 0;
    double difference = 0.0;
    double gradient = 0.0;  // |∇I| of the target at the projection
    double cos_view_angle = 1.0;
  };
  const ObservationOptions& rules = options.observations;
  ObservationReport& report = imported->observations;
  std::vector<Candidate> candidates;
  ProgressLog point_progress("import: observations",
                             static_cast<int64_t>(map.points.size()));
  for (size_t q = 0; q < map.points.size(); ++q) {
    point_progress.Advance();
    const Point& point = map.points[q];
    const auto host = static_cast<size_t>(point.host);
    const float host_intensity = grey[host].InterpolateIntensity(
        point.uv_host.x(), point.uv_host.y(), ImageInterpolation::kBilinear);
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
      const Eigen::Vector3f target = grey[view.frame].Interpolate(
          view.uv.x(), view.uv.y(), ImageInterpolation::kDso);
      candidates.push_back(
          {q, view.frame, target[0] - static_cast<double>(host_intensity),
           target.tail<2>().cast<double>().norm(), view.cos_view_angle});
    }
  }
  point_progress.Finish();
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
  // The candidates are grouped by point; each point keeps the targets that
  // pass the grey-level check, at most max_per_point of them, nearest in
  // viewpoint first.
  std::vector<const Candidate*> passed;
  for (size_t first = 0; first < candidates.size();) {
    size_t last = first;
    passed.clear();
    for (; last < candidates.size() &&
           candidates[last].point == candidates[first].point;
         ++last) {
      const Candidate& c = candidates[last];
      const auto host = static_cast<size_t>(map.points[c.point].host);
      const double offset = pair_offset.at({host, c.target}).median;
      if (std::abs(c.difference - offset) >
          rules.max_intensity_difference + rules.max_shift_px * c.gradient) {
        ++report.rejected_intensity;
      } else {
        passed.push_back(&c);
      }
    }
    const size_t kept =
        rules.max_per_point > 0
            ? std::min(passed.size(), static_cast<size_t>(rules.max_per_point))
            : passed.size();
    std::partial_sort(passed.begin(), passed.begin() + kept, passed.end(),
                      [](const Candidate* x, const Candidate* y) {
                        return x->cos_view_angle > y->cos_view_angle;
                      });
    report.rejected_bound += static_cast<int64_t>(passed.size() - kept);
    std::sort(passed.begin(), passed.begin() + kept,
              [](const Candidate* x, const Candidate* y) {
                return x->target < y->target;
              });
    for (size_t k = 0; k < kept; ++k) {
      map.observations.push_back(
          {map.points[passed[k]->point].id, map.frames[passed[k]->target].id});
    }
    first = last;
  }
  imported->times.observations = SecondsSince(observations_start);
  if (options.loops.enabled) {
    const auto start = std::chrono::steady_clock::now();
    imported->loops = MeasureLoops(imported->loop_features, imported->images,
                                   grey, options.loops, &map);
    imported->times.loops = SecondsSince(start);
  }
}

}  // namespace importer
}  // namespace dpba
