#include "common/synth/scene_generator.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <stdexcept>
#include <utility>

#include <spdlog/spdlog.h>

#include "common/geometry/random.h"
#include "common/map/map_io.h"
#include "common/photometric/photometric_residual.h"
#include "common/util/error.h"
#include "common/util/timer.h"

namespace dpba {
namespace synth {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDegToRad = kPi / 180.0;
// Dense samples per lap when spacing the keyframes along the path.
constexpr int kDenseSamplesPerLap = 4000;
// Every this many dense samples is a point the boxes keep clear of.
constexpr int kClearanceSampleStride = 8;
// Projections of a point and of its re-unprojected bearing must agree to
// this angle; catches the fold-back of distortion models outside their
// valid domain.
constexpr double kRoundTripCosine = 0.99999;

// Bilinear interpolation of an 8-bit image at uv, which is at least one
// pixel inside the image (ObservationOptions::margin >= 1).
double Bilinear(const cv::Mat& image, const Vec2& uv) {
  const int x = static_cast<int>(uv.x());
  const int y = static_cast<int>(uv.y());
  const double du = uv.x() - x;
  const double dv = uv.y() - y;
  const uint8_t* row0 = image.ptr<uint8_t>(y) + x;
  const uint8_t* row1 = image.ptr<uint8_t>(y + 1) + x;
  return (1.0 - dv) * ((1.0 - du) * row0[0] + du * row0[1]) +
         dv * ((1.0 - du) * row1[0] + du * row1[1]);
}

// World-from-camera rotation for a heading (yaw about world z, from the x
// axis), pitch (positive up) and roll (about the viewing direction). Camera
// axes: x right, y down, z forward; world z up.
Mat3 CameraRotation(double yaw, double pitch, double roll) {
  const Vec3 forward(std::cos(pitch) * std::cos(yaw),
                     std::cos(pitch) * std::sin(yaw), std::sin(pitch));
  const Vec3 right0 = forward.cross(Vec3::UnitZ()).normalized();
  const Vec3 down0 = forward.cross(right0);
  Mat3 world_from_cam;
  world_from_cam.col(0) = std::cos(roll) * right0 + std::sin(roll) * down0;
  world_from_cam.col(1) = -std::sin(roll) * right0 + std::cos(roll) * down0;
  world_from_cam.col(2) = forward;
  return world_from_cam;
}

// The true camera pose at path parameter u in [0, num_laps).
SE3 PathPose(const PathOptions& path, double u) {
  const double theta = 2.0 * kPi * u;
  const double shrink = 1.0 - path.lap_radius_change * u;
  const double rx = path.radii[0] * shrink;
  const double ry = path.radii[1] * shrink;
  const Vec3 position(
      path.center[0] + rx * std::cos(theta),
      path.center[1] + ry * std::sin(theta),
      path.height +
          path.height_amplitude * std::sin(path.height_cycles * theta) +
          path.lap_height_change * u);
  const double travel = std::atan2(ry * std::cos(theta), -rx * std::sin(theta));
  const double yaw =
      (path.yaw_turns == 1 ? travel : 0.0) +
      kDegToRad * (path.yaw_offset_deg +
                   path.yaw_amplitude_deg * std::sin(path.yaw_cycles * theta) +
                   path.lap_yaw_change_deg * u);
  const double pitch =
      kDegToRad *
      (path.pitch_deg + path.pitch_amplitude_deg * std::sin(2.0 * theta + 0.5));
  const double roll =
      kDegToRad * path.roll_amplitude_deg * std::sin(3.0 * theta + 1.0);
  return SE3(Quat(CameraRotation(yaw, pitch, roll)), position);
}

double RotationAngle(const Quat& a, const Quat& b) {
  return 2.0 * std::atan2((a.conjugate() * b).vec().norm(),
                          std::abs((a.conjugate() * b).w()));
}

// Path parameters of the keyframes, evenly spaced in
// translation + rotation_weight * rotation angle.
std::vector<double> KeyframeParameters(const PathOptions& path) {
  const int num_dense = kDenseSamplesPerLap * path.num_laps;
  std::vector<double> cumulative(num_dense + 1, 0.0);
  SE3 previous = PathPose(path, 0.0);
  for (int m = 1; m <= num_dense; ++m) {
    const SE3 pose =
        PathPose(path, path.num_laps * static_cast<double>(m) / num_dense);
    cumulative[m] =
        cumulative[m - 1] + (pose.translation - previous.translation).norm() +
        path.rotation_weight * RotationAngle(previous.rotation, pose.rotation);
    previous = pose;
  }
  std::vector<double> parameters(path.num_keyframes);
  const double spacing = cumulative.back() / path.num_keyframes;
  int m = 0;
  for (int k = 0; k < path.num_keyframes; ++k) {
    const double target = k * spacing;
    while (m + 1 < num_dense && cumulative[m + 1] < target) ++m;
    const double span = cumulative[m + 1] - cumulative[m];
    const double fraction =
        span > 0.0 ? std::clamp((target - cumulative[m]) / span, 0.0, 1.0)
                   : 0.0;
    parameters[k] = path.num_laps * (m + fraction) / num_dense;
  }
  return parameters;
}

// A point selected in a keyframe, before its inverse-distance noise.
struct HostedPoint {
  Eigen::Vector2i pixel;
  double inv_dist_true = 0.0;
  std::vector<int> targets;  // keyframe indices
};

struct KeyframeResult {
  cv::Mat image;
  std::vector<HostedPoint> points;
  SyntheticStats stats;  // only the counters
};

class Generator {
 public:
  explicit Generator(const SceneGeneratorOptions& options)
      : options_(options), camera_(options.camera.ToCamera()) {}

  SyntheticMap Run();

 private:
  void MakePath();
  void MakePhotometric();
  void MakeOdometry();
  KeyframeResult ProcessKeyframe(int k) const;
  void SelectAndObserve(int k, const cv::Mat& image,
                        KeyframeResult* result) const;
  void RejectOutliers(int k, std::vector<KeyframeResult>* results) const;
  void AssembleMap(std::vector<KeyframeResult>* results, SyntheticMap* out);
  void MakeLoops(SyntheticMap* out) const;

  const SceneGeneratorOptions& options_;
  Camera camera_;
  uint64_t seed_ = 0;
  std::vector<SE3> world_from_cam_;  // true
  std::vector<int> lap_;
  std::vector<Vec3> clearance_points_;
  std::vector<double> a_true_;
  std::vector<double> b_true_;
  std::vector<SE3> world_from_cam_init_;
  std::vector<double> scale_init_;
  std::unique_ptr<Scene> scene_;
  std::unique_ptr<Renderer> renderer_;
  cv::Mat valid_;
};

void Generator::MakePath() {
  const PathOptions& path = options_.path;
  const std::vector<double> parameters = KeyframeParameters(path);
  for (double u : parameters) {
    world_from_cam_.push_back(PathPose(path, u));
    lap_.push_back(
        std::min(static_cast<int>(std::floor(u)), path.num_laps - 1));
  }
  const int num_dense = kDenseSamplesPerLap * path.num_laps;
  for (int m = 0; m <= num_dense; m += kClearanceSampleStride) {
    clearance_points_.push_back(
        PathPose(path, path.num_laps * static_cast<double>(m) / num_dense)
            .translation);
  }
}

void Generator::MakePhotometric() {
  const ImagingOptions& imaging = options_.imaging;
  Rng rng(seed_, Stream::kPhotometric, 0);
  const double phi1 = rng.Uniform(0.0, 2.0 * kPi);
  const double phi2 = rng.Uniform(0.0, 2.0 * kPi);
  const double phi3 = rng.Uniform(0.0, 2.0 * kPi);
  const int n = options_.path.num_keyframes;
  for (int k = 0; k < n; ++k) {
    const double period = imaging.exposure_period;
    a_true_.push_back(imaging.exposure_amplitude *
                      (0.7 * std::sin(2.0 * kPi * k / period + phi1) +
                       0.3 * std::sin(2.0 * kPi * k / (0.37 * period) + phi2)));
    b_true_.push_back(imaging.offset_amplitude *
                      std::sin(2.0 * kPi * k / imaging.offset_period + phi3));
  }
}

void Generator::MakeOdometry() {
  OdometryDrift drift =
      DriftTrajectory(world_from_cam_, options_.drift.Odometry(), seed_);
  world_from_cam_init_ = std::move(drift.world_from_cam);
  scale_init_ = std::move(drift.scale);
}

KeyframeResult Generator::ProcessKeyframe(int k) const {
  KeyframeResult result;
  std::vector<float> radiance;
  renderer_->Render(*scene_, world_from_cam_[k], &radiance);

  const int w = camera_.width();
  const int h = camera_.height();
  const double gain = std::exp(a_true_[k]);
  const double sigma = options_.imaging.noise_sigma;
  const uint64_t noise_key = StreamSeed(seed_, Stream::kImageNoise, k);
  result.image.create(h, w, CV_8UC1);
  for (int y = 0; y < h; ++y) {
    uint8_t* row = result.image.ptr<uint8_t>(y);
    for (int x = 0; x < w; ++x) {
      const uint64_t pixel = static_cast<uint64_t>(y) * w + x;
      const double noise = ToGaussian(Mix64(noise_key + 2 * pixel),
                                      Mix64(noise_key + 2 * pixel + 1));
      const double value = gain * radiance[pixel] + b_true_[k] + sigma * noise;
      row[x] = static_cast<uint8_t>(std::clamp(std::lround(value), 0L, 255L));
    }
  }
  SelectAndObserve(k, result.image, &result);
  return result;
}

void Generator::SelectAndObserve(int k, const cv::Mat& image,
                                 KeyframeResult* result) const {
  const ObservationOptions& obs = options_.observations;
  const int n = static_cast<int>(world_from_cam_.size());
  const std::vector<Eigen::Vector2i> pixels = SelectPoints(
      image, valid_, options_.points, StreamSeed(seed_, Stream::kPoints, k));
  result->stats.num_selected = pixels.size();

  const SE3& host = world_from_cam_[k];
  const Mat3 host_rotation = host.RotationMatrix();
  const int last_target = std::min(n - 1, k + obs.window_size - 1);
  const double max_view_cos = std::cos(kDegToRad * obs.max_view_angle_deg);
  for (const Eigen::Vector2i& pixel : pixels) {
    // Bearings of the pattern pixels and their true surface points.
    std::array<Vec3, kPattern.size()> bearings;
    std::array<Vec3, kPattern.size()> surface_world;
    double distance = 0.0;
    bool usable = true;
    for (size_t p = 0; p < kPattern.size() && usable; ++p) {
      const Vec2 uv(pixel.x() + kPattern[p][0], pixel.y() + kPattern[p][1]);
      RayHit hit;
      usable =
          camera_.Unproject(uv, &bearings[p]) &&
          scene_->CastRay(host.translation, host_rotation * bearings[p], &hit);
      if (!usable) break;
      surface_world[p] =
          host.translation + hit.distance * (host_rotation * bearings[p]);
      if (kPattern[p][0] == 0 && kPattern[p][1] == 0) distance = hit.distance;
    }
    if (!usable || !(distance > 0.0)) {
      ++result->stats.num_depth_edge;
      continue;
    }
    for (size_t p = 0; p < kPattern.size() && usable; ++p) {
      const double pattern_distance =
          (surface_world[p] - host.translation).norm();
      usable = std::abs(pattern_distance / distance - 1.0) <=
               obs.pattern_depth_tolerance;
    }
    if (!usable) {
      ++result->stats.num_depth_edge;
      continue;
    }

    HostedPoint point;
    point.pixel = pixel;
    point.inv_dist_true = 1.0 / distance;
    const Vec3 point_world =
        host.translation + distance * (host_rotation * bearings[4]);
    for (int j = k + 1; j <= last_target; ++j) {
      ++result->stats.num_candidates;
      const SE3 cam_from_world = world_from_cam_[j].Inverse();
      const Vec3& center_j = world_from_cam_[j].translation;
      // The residual model's pattern: each bearing at the centre's distance,
      // against the projections of the true surface points.
      bool inside = true;
      double pattern_error = 0.0;
      for (size_t p = 0; p < kPattern.size() && inside; ++p) {
        const Vec3 model_world =
            host.translation + distance * (host_rotation * bearings[p]);
        Vec2 uv;
        Vec2 uv_surface;
        inside = camera_.Project(cam_from_world * model_world, &uv, nullptr) &&
                 camera_.IsInImage(uv, obs.margin) &&
                 camera_.Project(cam_from_world * surface_world[p], &uv_surface,
                                 nullptr);
        if (inside) {
          pattern_error = std::max(pattern_error, (uv_surface - uv).norm());
        }
      }
      if (inside) {
        const Vec3 point_cam = cam_from_world * point_world;
        Vec2 uv;
        Vec3 bearing;
        inside = camera_.Project(point_cam, &uv, nullptr) &&
                 camera_.Unproject(uv, &bearing) &&
                 bearing.dot(point_cam.normalized()) > kRoundTripCosine;
      }
      if (!inside) {
        ++result->stats.num_outside;
        continue;
      }
      if (pattern_error > obs.max_pattern_error_px) {
        ++result->stats.num_pattern_error;
        continue;
      }
      const Vec3 ray_host = point_world - host.translation;
      const Vec3 ray_target = point_world - center_j;
      const double scale = ray_target.norm() / ray_host.norm();
      if (scale > obs.max_scale_change || scale * obs.max_scale_change < 1.0 ||
          ray_host.normalized().dot(ray_target.normalized()) < max_view_cos) {
        ++result->stats.num_view_change;
        continue;
      }
      bool visible = true;
      for (size_t p = 0; p < kPattern.size() && visible; ++p) {
        const Vec3 ray = surface_world[p] - center_j;
        const double expected = ray.norm();
        RayHit hit;
        visible = scene_->CastRay(center_j, ray / expected, &hit) &&
                  hit.distance >= expected * (1.0 - obs.occlusion_tolerance);
      }
      if (!visible) {
        ++result->stats.num_occluded;
        continue;
      }
      point.targets.push_back(j);
    }
    if (point.targets.empty()) {
      ++result->stats.num_unobserved;
      continue;
    }
    result->points.push_back(std::move(point));
  }
}

// Rejects the observations of keyframe k's points whose photometric
// residual at ground truth is an outlier, as an odometry's outlier
// rejection would; needs the images of all keyframes.
void Generator::RejectOutliers(int k,
                               std::vector<KeyframeResult>* results) const {
  KeyframeResult& result = (*results)[k];
  const cv::Mat& host_image = result.image;
  const SE3& host = world_from_cam_[k];
  const double max_sum2 = kPattern.size() *
                          options_.observations.max_residual_rms *
                          options_.observations.max_residual_rms;
  std::vector<HostedPoint> kept;
  for (HostedPoint& point : result.points) {
    std::array<Vec3, kPattern.size()> host_points;
    std::array<double, kPattern.size()> host_values;
    for (size_t p = 0; p < kPattern.size(); ++p) {
      const Eigen::Vector2i pixel(point.pixel.x() + kPattern[p][0],
                                  point.pixel.y() + kPattern[p][1]);
      Vec3 bearing;
      camera_.Unproject(pixel.cast<double>(), &bearing);
      host_points[p] = host * (bearing / point.inv_dist_true);
      host_values[p] =
          host_image.at<uint8_t>(pixel.y(), pixel.x()) - b_true_[k];
    }
    std::vector<int> targets;
    for (int j : point.targets) {
      const SE3 cam_from_world = world_from_cam_[j].Inverse();
      const double gain = std::exp(a_true_[j] - a_true_[k]);
      double sum2 = 0.0;
      for (size_t p = 0; p < kPattern.size(); ++p) {
        Vec2 uv;
        camera_.Project(cam_from_world * host_points[p], &uv, nullptr);
        const double r = Bilinear((*results)[j].image, uv) - b_true_[j] -
                         gain * host_values[p];
        sum2 += r * r;
      }
      if (sum2 <= max_sum2) {
        targets.push_back(j);
      } else {
        ++result.stats.num_outliers;
      }
    }
    if (targets.empty()) {
      ++result.stats.num_unobserved;
      continue;
    }
    point.targets = std::move(targets);
    kept.push_back(std::move(point));
  }
  result.points = std::move(kept);
}

void Generator::AssembleMap(std::vector<KeyframeResult>* results,
                            SyntheticMap* out) {
  const int n = static_cast<int>(world_from_cam_.size());
  const PathOptions& path = options_.path;
  Map& map = out->map;
  map.camera = camera_;
  for (int k = 0; k < n; ++k) {
    Rng rng(seed_, Stream::kPhotometric, 1 + static_cast<uint64_t>(k));
    Frame frame;
    frame.id = k;
    frame.timestamp = path.start_time + k * path.keyframe_interval;
    char name[32];
    std::snprintf(name, sizeof(name), "images/%06d.png", k);
    frame.image = name;
    frame.cam_from_world = world_from_cam_init_[k].Inverse();
    frame.a = a_true_[k] + options_.drift.a_sigma * rng.Gaussian();
    frame.b = b_true_[k] + options_.drift.b_sigma * rng.Gaussian();
    map.frames.push_back(frame);
    map.groundtruth.push_back({frame.timestamp, world_from_cam_[k]});
    out->cam_from_world_true.push_back(world_from_cam_[k].Inverse());
  }
  out->a_true = a_true_;
  out->b_true = b_true_;
  out->odometry_scale = scale_init_;
  out->lap = lap_;

  SyntheticStats& stats = out->stats;
  for (int k = 0; k < n; ++k) {
    KeyframeResult& result = (*results)[k];
    Rng rng(seed_, Stream::kPointNoise, k);
    for (const HostedPoint& hosted : result.points) {
      Point point;
      point.id = static_cast<PointId>(map.points.size());
      point.host = k;
      point.uv_host = hosted.pixel.cast<double>();
      point.inv_dist_host =
          hosted.inv_dist_true / scale_init_[k] *
          std::exp(options_.drift.inv_dist_sigma * rng.Gaussian());
      for (int target : hosted.targets) {
        map.observations.push_back({point.id, static_cast<FrameId>(target)});
      }
      map.points.push_back(point);
      out->inv_dist_true.push_back(hosted.inv_dist_true);
    }
    stats.num_selected += result.stats.num_selected;
    stats.num_depth_edge += result.stats.num_depth_edge;
    stats.num_unobserved += result.stats.num_unobserved;
    stats.num_candidates += result.stats.num_candidates;
    stats.num_outside += result.stats.num_outside;
    stats.num_occluded += result.stats.num_occluded;
    stats.num_view_change += result.stats.num_view_change;
    stats.num_pattern_error += result.stats.num_pattern_error;
    stats.num_outliers += result.stats.num_outliers;
    out->images.push_back(std::move(result.image));
    result = KeyframeResult();
  }
}

void Generator::MakeLoops(SyntheticMap* out) const {
  const LoopOptions& loops = options_.loops;
  const int n = static_cast<int>(world_from_cam_.size());
  const double max_cos = std::cos(kDegToRad * loops.max_angle_deg);
  int last_b = std::numeric_limits<int>::min() / 2;
  for (int b = 0; b < n; ++b) {
    if (lap_[b] == 0 || b - last_b < loops.min_separation) continue;
    const Vec3 forward_b = world_from_cam_[b].RotationMatrix().col(2);
    int best_a = -1;
    double best_distance = loops.max_distance;
    for (int a = 0; a < n && lap_[a] < lap_[b]; ++a) {
      const double distance =
          (world_from_cam_[a].translation - world_from_cam_[b].translation)
              .norm();
      if (distance <= best_distance &&
          world_from_cam_[a].RotationMatrix().col(2).dot(forward_b) >=
              max_cos) {
        best_distance = distance;
        best_a = a;
      }
    }
    if (best_a < 0) continue;
    last_b = b;
    Rng rng(seed_, Stream::kLoops, b);
    const SE3 a_from_b = world_from_cam_[best_a].Inverse() * world_from_cam_[b];
    const Quat rotation =
        a_from_b.rotation *
        ExpSO3(kDegToRad * loops.rotation_sigma_deg * rng.Gaussian3());
    const Vec3 translation = scale_init_[best_a] * a_from_b.translation +
                             loops.translation_sigma * rng.Gaussian3();
    const double scale = scale_init_[best_a] / scale_init_[b] *
                         std::exp(loops.scale_sigma * rng.Gaussian());
    LoopEdge edge;
    edge.a = best_a;
    edge.b = b;
    edge.a_from_b = Sim3(rotation, translation, scale);
    out->map.loops.push_back(edge);
  }
}

SyntheticMap Generator::Run() {
  const auto start = std::chrono::steady_clock::now();
  seed_ = static_cast<uint64_t>(options_.seed);

  MakePath();
  MakePhotometric();
  MakeOdometry();
  scene_ = std::make_unique<Scene>(options_.scene, seed_, clearance_points_);
  renderer_ = std::make_unique<Renderer>(
      camera_, options_.imaging.supersampling, options_.imaging.blur);
  valid_ = cv::Mat(camera_.height(), camera_.width(), CV_8UC1);
  for (int y = 0; y < camera_.height(); ++y) {
    for (int x = 0; x < camera_.width(); ++x) {
      valid_.at<uint8_t>(y, x) = renderer_->PixelValid(x, y) ? 1 : 0;
    }
  }

  const int n = static_cast<int>(world_from_cam_.size());
  spdlog::info("synth: rendering {} keyframes of {}x{} with {} boxes", n,
               camera_.width(), camera_.height(), scene_->boxes().size());
  const auto render_start = std::chrono::steady_clock::now();
  std::vector<KeyframeResult> results(n);
  std::atomic<int> done{0};
#pragma omp parallel for schedule(dynamic, 1)
  for (int k = 0; k < n; ++k) {
    results[k] = ProcessKeyframe(k);
    const int count = ++done;
    if (n >= 100 && count % (n / 10) == 0) {
      const double seconds = SecondsSince(render_start);
      spdlog::info("synth: {}/{} keyframes, {:.1f} s, about {:.0f} s left",
                   count, n, seconds, seconds / count * (n - count));
    }
  }

#pragma omp parallel for schedule(dynamic, 1)
  for (int k = 0; k < n; ++k) RejectOutliers(k, &results);

  SyntheticMap out;
  out.stats.render_seconds = SecondsSince(render_start);
  AssembleMap(&results, &out);
  MakeLoops(&out);
  out.map.RebuildIndex();
  out.stats.num_boxes = scene_->boxes().size();
  out.stats.total_seconds = SecondsSince(start);
  return out;
}

}  // namespace

SyntheticMap GenerateSyntheticMap(const SceneGeneratorOptions& options) {
  std::string why;
  if (!options.Check(&why)) {
    ThrowInputError("synthetic scene options", 0, "", why);
  }
  return Generator(options).Run();
}

void WriteSyntheticMap(const SyntheticMap& synthetic,
                       const std::string& directory) {
  WriteMap(synthetic.map, directory, &synthetic.images);
}

}  // namespace synth
}  // namespace dpba
