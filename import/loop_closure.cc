#include "import/loop_closure.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>

#include <spdlog/spdlog.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/features2d.hpp>

#include "common/util/options.h"
#include "common/util/progress.h"

namespace dpba {
namespace importer {
namespace {

constexpr double kDegToRad = 3.14159265358979323846 / 180.0;
constexpr int kMinPnpPoints = 4;  // what solvePnPRansac needs

SE3 FromRodrigues(const cv::Mat& rvec, const cv::Mat& tvec) {
  const Vec3 omega(rvec.at<double>(0), rvec.at<double>(1), rvec.at<double>(2));
  return SE3(ExpSO3(omega),
             Vec3(tvec.at<double>(0), tvec.at<double>(1), tvec.at<double>(2)));
}

}  // namespace

bool LoopCandidateOptions::Check(std::string* why) const {
  return CheckField(min_index_gap >= 1, "min_index_gap", ">= 1", min_index_gap,
                    why) &&
         CheckField(max_distance > 0.0, "max_distance", "> 0", max_distance,
                    why) &&
         CheckField(max_axis_angle_deg > 0.0 && max_axis_angle_deg <= 180.0,
                    "max_axis_angle_deg", "in (0, 180]", max_axis_angle_deg,
                    why) &&
         CheckField(max_shared_observations >= -1, "max_shared_observations",
                    ">= 0 or -1", max_shared_observations, why) &&
         CheckField(max_per_keyframe >= 0, "max_per_keyframe", ">= 0",
                    max_per_keyframe, why);
}

bool LoopMeasurementOptions::Check(std::string* why) const {
  return CheckField(num_features >= 1, "num_features", ">= 1", num_features,
                    why) &&
         CheckField(ratio > 0.0 && ratio <= 1.0, "ratio", "in (0, 1]", ratio,
                    why) &&
         CheckField(ransac_threshold_px > 0.0, "ransac_threshold_px", "> 0",
                    ransac_threshold_px, why) &&
         CheckField(ransac_iterations >= 1, "ransac_iterations", ">= 1",
                    ransac_iterations, why) &&
         CheckField(ransac_confidence > 0.0 && ransac_confidence < 1.0,
                    "ransac_confidence", "in (0, 1)", ransac_confidence, why) &&
         CheckField(min_inliers >= kMinPnpPoints, "min_inliers", ">= 4",
                    min_inliers, why) &&
         CheckField(min_inlier_ratio >= 0.0 && min_inlier_ratio <= 1.0,
                    "min_inlier_ratio", "in [0, 1]", min_inlier_ratio, why);
}

bool LoopClosureOptions::Check(std::string* why) const {
  return candidates.Check(why) && measurement.Check(why) &&
         alignment.Check(why);
}

LoopFeatures ExtractLoopFeatures(const cv::Mat& left_image,
                                 const KeyframeDepth& depth,
                                 const Camera& camera,
                                 const LoopMeasurementOptions& options) {
  std::vector<cv::KeyPoint> keypoints;
  cv::Mat descriptors;
  cv::ORB::create(options.num_features)
      ->detectAndCompute(left_image, cv::noArray(), keypoints, descriptors);
  LoopFeatures features;
  for (size_t k = 0; k < keypoints.size(); ++k) {
    const Vec2 uv(keypoints[k].pt.x, keypoints[k].pt.y);
    Vec3 bearing;
    if (!camera.Unproject(uv, &bearing) || bearing.z() <= 0.0) continue;
    features.normalised.push_back(bearing.hnormalized());
    features.points.push_back(depth.PointAt(uv));
    features.descriptors.push_back(descriptors.row(static_cast<int>(k)));
  }
  return features;
}

std::vector<std::pair<size_t, size_t>> FindLoopCandidates(
    const std::vector<SE3>& world_from_cam,
    const ObservationGraph& observations, const LoopCandidateOptions& options,
    LoopReport* report) {
  if (observations.num_frames() !=
      static_cast<int64_t>(world_from_cam.size())) {
    throw std::invalid_argument(
        "loop candidates: " + std::to_string(observations.num_frames()) +
        " frames in the observation graph, " +
        std::to_string(world_from_cam.size()) + " poses");
  }
  const double min_cos = std::cos(options.max_axis_angle_deg * kDegToRad);
  struct Candidate {
    double distance;
    size_t i, j;
  };
  LoopReport counts;
  std::vector<Candidate> all;
  const size_t gap = static_cast<size_t>(options.min_index_gap);
  for (size_t i = 0; i < world_from_cam.size(); ++i) {
    const Vec3 axis_i = world_from_cam[i].rotation * Vec3::UnitZ();
    for (size_t j = i + gap; j < world_from_cam.size(); ++j) {
      const double distance =
          (world_from_cam[j].translation - world_from_cam[i].translation)
              .norm();
      const Vec3 axis_j = world_from_cam[j].rotation * Vec3::UnitZ();
      if (distance > options.max_distance || axis_i.dot(axis_j) < min_cos) {
        continue;
      }
      ++counts.num_candidates;
      if (options.max_shared_observations >= 0 &&
          observations.SharedResiduals(static_cast<int64_t>(i),
                                       static_cast<int64_t>(j)) >
              options.max_shared_observations) {
        ++counts.num_covisible;
      } else {
        all.push_back({distance, i, j});
      }
    }
  }
  if (options.max_per_keyframe > 0) {
    std::stable_sort(all.begin(), all.end(),
                     [](const Candidate& x, const Candidate& y) {
                       return x.distance < y.distance;
                     });
    std::vector<int> count(world_from_cam.size(), 0);
    std::vector<Candidate> kept;
    for (const Candidate& c : all) {
      if (count[c.i] < options.max_per_keyframe &&
          count[c.j] < options.max_per_keyframe) {
        ++count[c.i];
        ++count[c.j];
        kept.push_back(c);
      } else {
        ++counts.num_over_per_keyframe;
      }
    }
    all = kept;
  }
  if (report) {
    report->num_candidates = counts.num_candidates;
    report->num_covisible = counts.num_covisible;
    report->num_over_per_keyframe = counts.num_over_per_keyframe;
  }
  std::vector<std::pair<size_t, size_t>> pairs;
  for (const Candidate& c : all) pairs.emplace_back(c.i, c.j);
  std::sort(pairs.begin(), pairs.end());
  return pairs;
}

PnpResult SolveLoopPnp(const std::vector<Vec3>& points_i,
                       const std::vector<Vec2>& normalised_j, double focal,
                       const LoopMeasurementOptions& options) {
  PnpResult result;
  if (points_i.size() < kMinPnpPoints ||
      points_i.size() != normalised_j.size()) {
    return result;
  }
  std::vector<cv::Point3d> object;
  std::vector<cv::Point2d> image;
  for (size_t k = 0; k < points_i.size(); ++k) {
    object.emplace_back(points_i[k].x(), points_i[k].y(), points_i[k].z());
    image.emplace_back(normalised_j[k].x(), normalised_j[k].y());
  }
  const cv::Mat identity = cv::Mat::eye(3, 3, CV_64F);
  cv::Mat rvec, tvec;
  std::vector<int> inliers;
  if (!cv::solvePnPRansac(
          object, image, identity, cv::noArray(), rvec, tvec, false,
          options.ransac_iterations,
          static_cast<float>(options.ransac_threshold_px / focal),
          options.ransac_confidence, inliers) ||
      inliers.size() < kMinPnpPoints) {
    return result;
  }
  std::vector<cv::Point3d> object_inliers;
  std::vector<cv::Point2d> image_inliers;
  for (int k : inliers) {
    object_inliers.push_back(object[k]);
    image_inliers.push_back(image[k]);
  }
  cv::solvePnPRefineLM(object_inliers, image_inliers, identity, cv::noArray(),
                       rvec, tvec);
  // RANSAC's reprojection ignores the side of the camera: the inliers of
  // the refined pose are counted again, in front of camera j only.
  const SE3 j_from_i = FromRodrigues(rvec, tvec);
  const double threshold = options.ransac_threshold_px / focal;
  for (size_t k = 0; k < points_i.size(); ++k) {
    const Vec3 p = j_from_i * points_i[k];
    if (p.z() > 0.0 &&
        (p.hnormalized() - normalised_j[k]).norm() <= threshold) {
      ++result.num_inliers;
    }
  }
  result.j_from_i = j_from_i;
  return result;
}

LoopMeasurement MeasureLoop(const LoopFeatures& i, const LoopFeatures& j,
                            double focal,
                            const LoopMeasurementOptions& options) {
  LoopMeasurement measurement;
  // The query side: i's features with a 3D point.
  std::vector<int> with_point;
  cv::Mat query;
  for (size_t k = 0; k < i.points.size(); ++k) {
    if (i.points[k]) {
      with_point.push_back(static_cast<int>(k));
      query.push_back(i.descriptors.row(static_cast<int>(k)));
    }
  }
  std::vector<Vec3> points_i;
  std::vector<Vec2> normalised_j;
  if (!query.empty() && j.descriptors.rows >= 2) {
    std::vector<std::vector<cv::DMatch>> knn;
    cv::BFMatcher(cv::NORM_HAMMING).knnMatch(query, j.descriptors, knn, 2);
    for (const std::vector<cv::DMatch>& m : knn) {
      if (m.size() == 2 && m[0].distance <= options.ratio * m[1].distance) {
        points_i.push_back(*i.points[with_point[m[0].queryIdx]]);
        normalised_j.push_back(j.normalised[m[0].trainIdx]);
      }
    }
  }
  measurement.num_matches = static_cast<int>(points_i.size());
  if (measurement.num_matches < options.min_inliers) {
    measurement.outcome = LoopOutcome::kTooFewMatches;
    return measurement;
  }
  const PnpResult pnp = SolveLoopPnp(points_i, normalised_j, focal, options);
  if (!pnp.j_from_i) {
    measurement.outcome = LoopOutcome::kPnpFailed;
    return measurement;
  }
  measurement.num_inliers = pnp.num_inliers;
  if (pnp.num_inliers < options.min_inliers ||
      pnp.num_inliers < options.min_inlier_ratio * measurement.num_matches) {
    measurement.outcome = LoopOutcome::kTooFewInliers;
    return measurement;
  }
  measurement.outcome = LoopOutcome::kAccepted;
  measurement.j_from_i = *pnp.j_from_i;
  return measurement;
}

LoopReport MeasureLoops(const std::vector<LoopFeatures>& features,
                        const std::vector<cv::Mat>& images,
                        const std::vector<Image>& grey,
                        const LoopClosureOptions& options, Map* map) {
  map->RebuildIndex();
  const ObservationGraph observations(*map);
  std::vector<SE3> world_from_cam;
  for (const Frame& frame : map->frames) {
    world_from_cam.push_back(frame.cam_from_world.Inverse());
  }
  std::vector<AlignmentPoints> hosted(map->frames.size());
  for (size_t q = 0; q < map->points.size(); ++q) {
    AlignmentPoints& points =
        hosted[observations.host(static_cast<int64_t>(q))];
    points.uv.push_back(map->points[q].uv_host);
    points.inv_dist.push_back(map->points[q].inv_dist_host);
  }
  const std::array<double, 4>& intrinsics = map->camera.intrinsics();
  const double focal = 0.5 * (intrinsics[0] + intrinsics[1]);
  LoopReport report;
  const std::vector<std::pair<size_t, size_t>> candidates = FindLoopCandidates(
      world_from_cam, observations, options.candidates, &report);
  spdlog::info(
      "import: loop candidates: {} considered, {} skipped as co-visible, {} "
      "beyond the bound per keyframe, {} to measure",
      report.num_candidates, report.num_covisible, report.num_over_per_keyframe,
      candidates.size());
  ProgressLog progress("import: loops",
                       static_cast<int64_t>(candidates.size()));
  for (const auto& [i, j] : candidates) {
    ++report.num_measured;
    LoopMeasurement m =
        MeasureLoop(features[i], features[j], focal, options.measurement);
    spdlog::debug("import: loop {}-{}: {} matches, {} inliers", i, j,
                  m.num_matches, m.num_inliers);
    if (m.outcome == LoopOutcome::kAccepted && options.alignment.enabled) {
      const LoopAlignment aligned =
          AlignLoop(grey[i], hosted[i], images[j], map->camera, m.j_from_i,
                    options.alignment);
      spdlog::debug(
          "import: loop {}-{}: alignment {:.3f} inliers, moved {:.3f} deg "
          "{:.4f} m{}",
          i, j, aligned.inlier_fraction, aligned.rotation_change_deg,
          aligned.translation_change, aligned.j_from_i ? "" : ", rejected");
      if (aligned.j_from_i) {
        m.j_from_i = *aligned.j_from_i;
      } else {
        m.outcome = LoopOutcome::kAlignmentRejected;
      }
    }
    switch (m.outcome) {
      case LoopOutcome::kAccepted: {
        ++report.num_accepted;
        const SE3 i_from_j = m.j_from_i.Inverse();
        LoopEdge loop;
        loop.a = map->frames[i].id;
        loop.b = map->frames[j].id;
        loop.a_from_b = Sim3(i_from_j.rotation, i_from_j.translation, 1.0);
        map->loops.push_back(loop);
        break;
      }
      case LoopOutcome::kTooFewMatches:
        ++report.num_too_few_matches;
        break;
      case LoopOutcome::kPnpFailed:
        ++report.num_pnp_failed;
        break;
      case LoopOutcome::kTooFewInliers:
        ++report.num_too_few_inliers;
        break;
      case LoopOutcome::kAlignmentRejected:
        ++report.num_alignment_rejected;
        break;
    }
    progress.Advance();
  }
  progress.Finish();
  return report;
}

}  // namespace importer
}  // namespace dpba
