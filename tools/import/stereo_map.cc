#include "tools/import/stereo_map.h"

#include <cmath>

#include <spdlog/spdlog.h>

#include "common/map/trajectory.h"
#include "common/util/options.h"

namespace dpba {
namespace importer {
namespace {

constexpr double kDegToRad = 3.14159265358979323846 / 180.0;

// The targets of a point at `point_world` hosted by frame `host`, in the
// ways ObservationOptions allows.
std::vector<FrameId> Targets(const Map& map, const std::vector<Vec3>& centres,
                             size_t host, const Vec3& point_world,
                             const ObservationOptions& options) {
  const double min_cos = std::cos(options.max_view_angle_deg * kDegToRad);
  const Vec3 host_ray = (point_world - centres[host]).normalized();
  std::vector<FrameId> targets;
  for (size_t j = 0; j < map.frames.size(); ++j) {
    if (j == host ||
        (centres[j] - centres[host]).norm() > options.max_baseline) {
      continue;
    }
    if ((point_world - centres[j]).normalized().dot(host_ray) < min_cos) {
      continue;
    }
    Vec2 uv;
    if (!map.camera.Project(map.frames[j].cam_from_world * point_world, &uv) ||
        !map.camera.IsInImage(uv, options.image_margin)) {
      continue;
    }
    targets.push_back(map.frames[j].id);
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
                    why);
}

bool StereoMapOptions::Check(std::string* why) const {
  return association.Check(why) && stereo.Check(why) && points.Check(why) &&
         observations.Check(why) && loops.Check(why);
}

StereoMap BuildStereoMap(const StereoSequence& sequence,
                         const StereoMapOptions& options) {
  const EurocCamera left = ReadEurocCamera(sequence.left_calibration);
  const EurocCamera right = ReadEurocCamera(sequence.right_calibration);
  const Association association =
      AssociatePoses(ListImages(sequence.left_images), ReadTum(sequence.poses),
                     sequence.poses, options.association);
  const std::vector<SequenceImage> right_images =
      MatchStereoImages(association.images, ListImages(sequence.right_images),
                        options.association.max_time_difference);
  const StereoRig rig(left.camera, right.camera, RightFromLeft(left, right),
                      options.stereo);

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

  for (size_t i = 0; i < association.images.size(); ++i) {
    const cv::Mat image =
        LoadGreyImage(association.images[i].image.path, left.camera);
    const cv::Mat disparity = rig.ComputeDisparity(
        image, LoadGreyImage(right_images[i].path, right.camera));
    const KeyframePoints points =
        SelectPointsWithDepth(image, disparity, rig, options.points, i);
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
      const Vec3 point_world = world_from_cam * (bearing / p.inv_dist);
      for (FrameId target :
           Targets(map, centres, i, point_world, options.observations)) {
        map.observations.push_back({point.id, target});
      }
      map.points.push_back(point);
    }
    if (options.loops.enabled) {
      loop_features.push_back(ExtractLoopFeatures(
          image, disparity, rig, left.camera, options.loops.measurement));
    }
    result.images.push_back(image);
    spdlog::debug("import: keyframe {}: {} of {} selected points with depth", i,
                  points.points.size(), points.num_selected);
  }
  if (options.loops.enabled) {
    result.loops = MeasureLoops(loop_features, options.loops, &map);
  }
  map.RebuildIndex();
  return result;
}

}  // namespace importer
}  // namespace dpba
