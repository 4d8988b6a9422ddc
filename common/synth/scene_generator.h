// Synthetic photometric SLAM maps with ground truth (docs/map_format.md).
//
// A camera flies at least two laps through a procedural room (scene.h); its
// keyframes are rendered by ray casting with supersampling, and a map is
// built as a direct odometry such as DSO would leave it:
//
// * Images: I = exp(a_i) L + b_i + noise, clamped and rounded to 8 bit, with
//   L the prefiltered radiance (0..255 scale). So the residual
//   (I_j - b_j) - exp(a_j - a_i) (I_i - b_i) vanishes at ground truth up to
//   noise, the sensor's filtering and clamping. a_i and b_i vary smoothly
//   along the path.
// * Points: DSO-style selection (point_selection.h) in each keyframe; each
//   point is anchored at an integer pixel with the inverse distance
//   1/||X|| along Camera::Unproject(u, v). Points on depth edges (pattern
//   pixels whose distance differs from the centre's) are dropped.
// * Observations: in the next window_size - 1 keyframes, where all 8 pattern
//   pixels project inside the image (with a margin), the pattern's surface
//   points are not occluded, and the scale and viewing-angle change are
//   moderate. Two filters keep ground truth the optimum of the residual
//   model up to noise, as an odometry's outlier rejection would: the
//   pattern model error (the residual places every pattern pixel at the
//   centre's distance; on slanted surfaces and over long baselines the true
//   surface points project elsewhere) is at most max_pattern_error_px, and
//   the RMS of the photometric residual at ground truth over the pattern is
//   at most max_residual_rms (this drops the bilinear interpolation's
//   failures on depth edges, corners and seams, which dominate the residual
//   at ground truth). Points without observations are dropped.
// * Odometry init (frames.csv, points.csv): the true relative motions are
//   composed with small perturbations, while a multiplicative scale random
//   walk sigma_k scales the translation of step k. The first keyframe is at
//   its true pose. A point hosted in keyframe h gets
//   inv_dist = inv_dist_true / sigma_h * exp(n), n ~ N(0, inv_dist_sigma),
//   i.e. it lives in its host's local scale. a and b get independent noise.
//   So relative poses within a window are off by a fraction of a pixel of
//   reprojection while the global error grows along the path.
// * Loops (loops.csv): keyframes b of a later lap close to an earlier-lap
//   keyframe a (centre distance and viewing direction), thinned to one edge
//   every min_separation keyframes (the presets: about one edge per 30
//   keyframes, as LDSO finds on EuRoC, so augmentation adds 10-40%). The Sim(3)
//   measurement a_from_b is the pose of b in a's frame in a's local odometry
//   scale: rotation R_a_b true, translation sigma_a * t_a_b_true, scale s =
//   sigma_a / sigma_b, each perturbed by the loop noise options. With the
//   odometry's local scales, x_a = s R x_b + t maps b's local coordinates to
//   a's.
// * groundtruth.tum: the exact camera-to-world poses, with the frames'
//   timestamps.
//
// Determinism: every random draw comes from a stream keyed by (seed, purpose,
// index) (random.h), image noise from a hash of (seed, frame, pixel), so the
// same options give byte-identical maps with any thread count.
//
// Presets (PresetOptions), all with 2x2 supersampling, a 1.5 px prefilter
// and image noise sigma 1 grey level; drift per keyframe step (rotation per
// axis, translation as a fraction of the step, log scale):
//
// | preset | camera                     | keyframes | pts/kf | laps | room (m)
// | drift rot / trans / scale | | tiny   | pinhole 160x120, f 100      | 40 |
// 120 |    2 | 6 x 6 x 3   | 0.05 deg / 0.5% / 0.01    | | small  | pinhole
// 320x240, f 170      |       140 |    400 |    2 | 8 x 6 x 3   | 0.02 deg /
// 0.5% / 0.002   | | euroc  | radtan 752x480, EuRoC cam0  |       700 |   1500
// |    3 | 14 x 10 x 4 | 0.01 deg / 0.5% / 0.0015  |
//
// Maps of `dpba_synth --preset NAME --seed 1` (2 threads):
//
// | preset | points  | observations | loops | init ATE | time   | size   |
// | tiny   |    2383 |         6351 |     4 |  3.3 cm  |  0.5 s | 0.7 MB |
// | small  |   37877 |       129972 |     5 |  1.8 cm  |  5.3 s | 7.8 MB |
// | euroc  |  835480 |      3850928 |    21 |  7.6 cm  |  212 s | 180 MB |
//
// All presets: inv_dist noise 2%, frames.csv a / b noise 0.005 / 0.3 grey
// levels, loop measurement noise 0.2 deg / 1 cm / 0.5% (scale). These keep
// the init's reprojection error inside a window at a fraction of a pixel.
// tiny keeps a fixed mean heading (the camera strafes around an ellipse
// facing one wall); small and euroc turn once per lap, looking 40 degrees
// inwards from the direction of travel.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "common/geometry/camera.h"
#include "common/geometry/geometry.h"
#include "common/geometry/point_selection.h"
#include "common/map/map.h"
#include "common/synth/odometry_drift.h"
#include "common/synth/scene.h"

namespace dpba {
namespace synth {

struct SynthCameraOptions {
  CameraModel model = CameraModel::kPinhole;
  int width = 320;                                                // px, >= 16
  int height = 240;                                               // px, >= 16
  std::vector<double> intrinsics = {200.0, 200.0, 159.5, 119.5};  // fx fy cx cy
  std::vector<double>
      distortion;  // radtan: k1 k2 p1 p2 (k3); kannala_brandt: k1..k4

  template <class Visitor>
  void VisitFields(Visitor& v) {
    v("model", &model, "pinhole | radtan | kannala_brandt");
    v("width", &width, "px, >= 16");
    v("height", &height, "px, >= 16");
    v("intrinsics", &intrinsics, "[fx, fy, cx, cy] in px");
    v("distortion", &distortion,
      "radtan: [k1, k2, p1, p2] or [k1, k2, p1, p2, k3]; kannala_brandt: "
      "[k1, k2, k3, k4]; pinhole: []");
  }
  bool Check(std::string* why) const;
  Camera ToCamera() const;
};

// The camera path: laps around an ellipse centred in the room. At path
// parameter u in [0, num_laps) (theta = 2 pi u) the camera is at
// centre + (1 - lap_radius_change u) (radii.x cos theta, radii.y sin theta),
// at height + height_amplitude sin(height_cycles theta) + lap_height_change u.
// Keyframes are spaced evenly in translation + rotation_weight * rotation
// angle, as an odometry's keyframe criterion would.
struct PathOptions {
  int num_keyframes = 120;                  // >= 2
  int num_laps = 2;                         // >= 1; loop closures need >= 2
  std::vector<double> center = {0.0, 0.0};  // m, ellipse centre - room centre
  std::vector<double> radii = {2.4, 1.6};   // m, semi-axes along x and y, > 0
  double height = 1.4;            // m, mean camera height above the floor
  double height_amplitude = 0.3;  // m
  int height_cycles = 3;          // oscillations per lap
  // 1: the heading turns with the direction of travel (yaw_offset_deg from
  // it, positive towards the inside); 0: a fixed mean heading of
  // yaw_offset_deg from the x axis.
  int yaw_turns = 1;
  double yaw_offset_deg = 40.0;
  double yaw_amplitude_deg = 10.0;   // oscillation of the heading
  int yaw_cycles = 4;                // oscillations per lap
  double pitch_deg = -5.0;           // mean pitch, negative looks down
  double pitch_amplitude_deg = 5.0;  // oscillates twice per lap
  double roll_amplitude_deg = 3.0;   // oscillates three times per lap
  double lap_radius_change = 0.08;   // relative shrink of the radii per lap
  double lap_height_change = 0.15;   // m, height change per lap
  double lap_yaw_change_deg = 5.0;   // heading change per lap
  double rotation_weight = 1.0;      // m per rad in the keyframe spacing
  double keyframe_interval = 0.1;    // s between keyframe timestamps, > 0.02
  double start_time = 0.0;           // s, timestamp of the first keyframe

  template <class Visitor>
  void VisitFields(Visitor& v) {
    v("num_keyframes", &num_keyframes, "keyframes, >= 2");
    v("num_laps", &num_laps, "laps around the room, >= 1 (loops need >= 2)");
    v("center", &center,
      "m, [x, y] of the ellipse centre from the room centre");
    v("radii", &radii, "m, [x, y] semi-axes of the ellipse, > 0");
    v("height", &height, "m, mean camera height above the floor");
    v("height_amplitude", &height_amplitude, "m, height oscillation");
    v("height_cycles", &height_cycles, "height oscillations per lap, >= 0");
    v("yaw_turns", &yaw_turns,
      "1: heading follows the direction of travel; 0: fixed mean heading");
    v("yaw_offset_deg", &yaw_offset_deg,
      "deg, heading from the direction of travel (yaw_turns 1, positive "
      "inwards) or from the x axis (yaw_turns 0)");
    v("yaw_amplitude_deg", &yaw_amplitude_deg, "deg, heading oscillation");
    v("yaw_cycles", &yaw_cycles, "heading oscillations per lap, >= 0");
    v("pitch_deg", &pitch_deg, "deg, mean pitch (negative looks down)");
    v("pitch_amplitude_deg", &pitch_amplitude_deg,
      "deg, pitch oscillation (twice per lap)");
    v("roll_amplitude_deg", &roll_amplitude_deg,
      "deg, roll oscillation (three times per lap)");
    v("lap_radius_change", &lap_radius_change,
      "relative shrink of the ellipse per lap, [0, 0.5]");
    v("lap_height_change", &lap_height_change, "m, height change per lap");
    v("lap_yaw_change_deg", &lap_yaw_change_deg, "deg, heading change per lap");
    v("rotation_weight", &rotation_weight,
      "m per rad of rotation in the keyframe spacing metric, >= 0");
    v("keyframe_interval", &keyframe_interval,
      "s between keyframe timestamps, > 0.02");
    v("start_time", &start_time, "s, timestamp of the first keyframe, >= 0");
  }
  bool Check(std::string* why) const;
};

// Rendering and the per-keyframe affine brightness of the true images:
// a_i = exposure_amplitude (0.7 sin(2 pi i / P + phi1) +
// 0.3 sin(2 pi i / (0.37 P) + phi2)) with P = exposure_period, and
// b_i = offset_amplitude sin(2 pi i / offset_period + phi3); phases from the
// seed.
struct ImagingOptions {
  int supersampling = 2;             // rays per pixel side, [1, 8]
  double blur = 1.5;                 // px, texture prefilter width, [0, 10]
  double noise_sigma = 1.0;          // grey levels, Gaussian image noise, >= 0
  double exposure_amplitude = 0.25;  // max |a|, log exposure, [0, 1]
  double exposure_period = 40.0;     // keyframes, > 0
  double offset_amplitude = 4.0;     // max |b|, grey levels, [0, 50]
  double offset_period = 60.0;       // keyframes, > 0

  template <class Visitor>
  void VisitFields(Visitor& v) {
    v("supersampling", &supersampling, "rays per pixel side, [1, 8]");
    v("blur", &blur,
      "px, width of the texture prefilter (optical blur), [0, 10]");
    v("noise_sigma", &noise_sigma, "grey levels, Gaussian image noise, >= 0");
    v("exposure_amplitude", &exposure_amplitude,
      "max |a| (log exposure), [0, 1]");
    v("exposure_period", &exposure_period, "keyframes, period of a, > 0");
    v("offset_amplitude", &offset_amplitude, "grey levels, max |b|, [0, 50]");
    v("offset_period", &offset_period, "keyframes, period of b, > 0");
  }
  bool Check(std::string* why) const;
};

struct ObservationOptions {
  int window_size = 7;  // host + following keyframes that observe, >= 2
  double margin = 2.0;  // px, pattern pixels stay this far inside, >= 1
  // Relative distance tolerance of the occlusion test, (0, 0.5).
  double occlusion_tolerance = 0.01;
  double max_scale_change = 1.5;     // target/host distance ratio, >= 1
  double max_view_angle_deg = 30.0;  // between host and target rays, > 0
  // Points whose pattern pixels' distances differ from the centre's by more
  // than this fraction are dropped (depth edges), > 0.
  double pattern_depth_tolerance = 0.1;
  // Largest reprojection error of the residual model's pattern (every
  // pattern pixel at the centre's distance) against the true surface points
  // in a target, px, > 0.
  double max_pattern_error_px = 1.0;
  // Largest RMS over the pattern of the photometric residual at ground
  // truth, grey levels, > 0 (image noise alone gives about sqrt(2)
  // noise_sigma).
  double max_residual_rms = 4.0;

  template <class Visitor>
  void VisitFields(Visitor& v) {
    v("window_size", &window_size,
      "keyframes in the sliding window: the host and the following "
      "window_size - 1 observe, >= 2");
    v("margin", &margin,
      "px, pattern pixels stay this far inside the image, >= 1");
    v("occlusion_tolerance", &occlusion_tolerance,
      "relative distance tolerance of the occlusion test, (0, 0.5)");
    v("max_scale_change", &max_scale_change,
      "largest target/host (or host/target) distance ratio, >= 1");
    v("max_view_angle_deg", &max_view_angle_deg,
      "deg, largest angle between the host's and the target's ray");
    v("pattern_depth_tolerance", &pattern_depth_tolerance,
      "drop points whose pattern pixels' distances differ from the centre's "
      "by more than this fraction (depth edges), > 0");
    v("max_pattern_error_px", &max_pattern_error_px,
      "px, drop observations where a pattern pixel's true surface point "
      "projects this far from the model's (the pattern at the centre's "
      "distance), > 0");
    v("max_residual_rms", &max_residual_rms,
      "grey levels, drop observations whose photometric residual at ground "
      "truth has a larger RMS over the pattern (outlier rejection), > 0");
  }
  bool Check(std::string* why) const;
};

// Noise of the odometry-like initial map. The poses follow the random walk
// of odometry_drift.h: per keyframe step k, rotation noise
// ExpSO3(N(0, rotation_sigma^2 I)), translation noise
// N(0, (translation_sigma |t_k|)^2 I), scale log sigma_k = log sigma_{k-1} +
// N(0, scale_sigma^2); then, off by default, per-frame noise that does not
// accumulate, for starts several pixels off between neighbouring frames.
struct DriftOptions {
  double rotation_sigma_deg = 0.02;       // deg per step, per axis, >= 0
  double translation_sigma = 0.005;       // fraction of the step length, >= 0
  double scale_sigma = 0.002;             // log scale per step, >= 0
  double frame_rotation_sigma_deg = 0.0;  // deg per frame, per axis, [0, 10]
  double frame_translation_sigma = 0.0;   // m per frame, per axis, >= 0
  double inv_dist_sigma = 0.02;           // relative noise of inv_dist, >= 0
  double a_sigma = 0.005;                 // noise of frames.csv a, >= 0
  double b_sigma = 0.3;                   // grey levels, noise of frames.csv b

  template <class Visitor>
  void VisitFields(Visitor& v) {
    v("rotation_sigma_deg", &rotation_sigma_deg,
      "deg per keyframe step and axis, rotation random walk, >= 0");
    v("translation_sigma", &translation_sigma,
      "translation noise per step, as a fraction of the step length, >= 0");
    v("scale_sigma", &scale_sigma,
      "log-scale random walk per keyframe step, >= 0");
    v("frame_rotation_sigma_deg", &frame_rotation_sigma_deg,
      "deg per axis, rotation noise of each frame (not accumulated), "
      "[0, 10]");
    v("frame_translation_sigma", &frame_translation_sigma,
      "m per axis, noise of each camera centre (not accumulated), >= 0");
    v("inv_dist_sigma", &inv_dist_sigma,
      "relative (log) noise of the points' inverse distances, >= 0");
    v("a_sigma", &a_sigma, "noise of the affine brightness a, >= 0");
    v("b_sigma", &b_sigma, "grey levels, noise of the affine brightness b");
  }
  bool Check(std::string* why) const;
  OdometryDriftOptions Odometry() const;  // the poses' walk
};

struct LoopOptions {
  double max_distance = 0.3;        // m, between the camera centres, > 0
  double max_angle_deg = 20.0;      // between the viewing directions, > 0
  int min_separation = 4;           // keyframes between accepted loop frames b
  double rotation_sigma_deg = 0.2;  // measurement noise per axis, >= 0
  double translation_sigma = 0.01;  // m (in a's scale), per axis, >= 0
  double scale_sigma = 0.005;       // log scale, >= 0

  template <class Visitor>
  void VisitFields(Visitor& v) {
    v("max_distance", &max_distance, "m, largest distance of the centres");
    v("max_angle_deg", &max_angle_deg,
      "deg, largest angle between the viewing directions");
    v("min_separation", &min_separation,
      "keyframes between the later frames of two loop edges, >= 1");
    v("rotation_sigma_deg", &rotation_sigma_deg,
      "deg per axis, rotation noise of the measurements, >= 0");
    v("translation_sigma", &translation_sigma,
      "m per axis (in a's local scale), translation noise, >= 0");
    v("scale_sigma", &scale_sigma, "log-scale noise of the measurements");
  }
  bool Check(std::string* why) const;
};

struct SceneGeneratorOptions {
  int64_t seed = 1;  // >= 0
  SynthCameraOptions camera;
  SceneOptions scene;
  PathOptions path;
  ImagingOptions imaging;
  PointSelectionOptions points;
  ObservationOptions observations;
  DriftOptions drift;
  LoopOptions loops;

  template <class Visitor>
  void VisitFields(Visitor& v) {
    v("seed", &seed, "random seed, >= 0");
    v("camera", &camera, "camera model and intrinsics");
    v("scene", &scene, "room, boxes and textures");
    v("path", &path, "camera path and keyframes");
    v("imaging", &imaging, "rendering, image noise, affine brightness");
    v("points", &points, "DSO-style point selection");
    v("observations", &observations, "which keyframes observe a point");
    v("drift", &drift, "noise of the odometry-like initial map");
    v("loops", &loops, "loop-closure edges");
  }
  bool Check(std::string* why) const;
};

// "tiny", "small", "euroc" (see the table above).
std::vector<std::string> PresetNames();
// Throws InputError on an unknown name.
SceneGeneratorOptions PresetOptions(const std::string& name);

struct SyntheticStats {
  size_t num_selected = 0;       // candidates found by the point selector
  size_t num_depth_edge = 0;     // dropped on depth edges
  size_t num_unobserved = 0;     // dropped without observations
  size_t num_candidates = 0;     // (point, target) pairs tested
  size_t num_outside = 0;        // rejected: pattern outside the image
  size_t num_occluded = 0;       // rejected: occluded
  size_t num_view_change = 0;    // rejected: scale or viewing angle
  size_t num_pattern_error = 0;  // rejected: pattern model error
  size_t num_outliers = 0;       // rejected: residual at ground truth
  size_t num_boxes = 0;          // boxes placed
  double render_seconds = 0.0;   // wall time of the per-keyframe stage
  double total_seconds = 0.0;    // wall time of GenerateSyntheticMap
};

struct SyntheticMap {
  // The initial map as written: odometry poses, a, b and inverse distances
  // with noise; ground truth in map.groundtruth.
  Map map;
  std::vector<cv::Mat> images;  // CV_8UC1, in map.frames order
  // Ground truth, in map.frames / map.points order.
  std::vector<SE3> cam_from_world_true;
  std::vector<double> a_true;
  std::vector<double> b_true;
  std::vector<double> odometry_scale;  // sigma_k of the init
  std::vector<int> lap;                // lap index of each keyframe
  std::vector<double> inv_dist_true;   // per point
  SyntheticStats stats;
};

// Throws InputError when the options fail Check().
SyntheticMap GenerateSyntheticMap(const SceneGeneratorOptions& options);

// Writes the map and its images (WriteMap, atomic).
void WriteSyntheticMap(const SyntheticMap& synthetic,
                       const std::string& directory);

}  // namespace synth
}  // namespace dpba
