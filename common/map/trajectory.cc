#include "common/map/trajectory.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "common/util/error.h"

namespace dpba {
namespace {

const std::vector<std::string> kTumColumns = {"timestamp", "tx", "ty", "tz",
                                              "qx",        "qy", "qz", "qw"};

}  // namespace

Quat ParseQuaternion(const RowParser& row, const std::array<size_t, 4>& wxyz,
                     const std::string& field, double max_quat_norm_error) {
  const Quat q(row.Double(wxyz[0]), row.Double(wxyz[1]), row.Double(wxyz[2]),
               row.Double(wxyz[3]));
  const double norm = q.norm();
  if (!(std::abs(norm - 1.0) <= max_quat_norm_error)) {
    row.Fail(field, "quaternion norm " + FormatDouble(norm) +
                        " differs from 1 by more than " +
                        FormatDouble(max_quat_norm_error));
  }
  const double kUnitToRounding = 8 * std::numeric_limits<double>::epsilon();
  return std::abs(norm - 1.0) <= kUnitToRounding ? q : q.normalized();
}

SE3 ParsePose(const RowParser& row, size_t first, double max_quat_norm_error) {
  // Members are set directly: the SE3 constructor would normalise again.
  SE3 pose;
  pose.translation =
      Vec3(row.Double(first), row.Double(first + 1), row.Double(first + 2));
  pose.rotation =
      ParseQuaternion(row, {first + 6, first + 3, first + 4, first + 5},
                      "qx..qw", max_quat_norm_error);
  return pose;
}

std::string FormatPose(const SE3& pose, char delimiter) {
  const Vec3& t = pose.translation;
  const Quat& q = pose.rotation;
  std::string text;
  for (double value : {t.x(), t.y(), t.z(), q.x(), q.y(), q.z(), q.w()}) {
    if (!text.empty()) text += delimiter;
    text += FormatDouble(value);
  }
  return text;
}

std::vector<TimedPose> ReadTum(const std::string& path,
                               double max_quat_norm_error) {
  std::vector<TimedPose> poses;
  for (const TextRow& text_row : ReadTextRows(path, ' ', '#')) {
    const RowParser row(path, text_row, kTumColumns, kTumColumns.size());
    poses.push_back({row.Double(0), ParsePose(row, 1, max_quat_norm_error)});
  }
  return poses;
}

void WriteTum(const std::string& path, const std::vector<TimedPose>& poses) {
  std::string text = "# timestamp tx ty tz qx qy qz qw\n";
  for (const TimedPose& pose : poses) {
    text += FormatFixed(pose.timestamp) + ' ' +
            FormatPose(pose.world_from_cam, ' ') + '\n';
  }
  WriteFileAtomic(path, text);
}

std::optional<SE3> InterpolatePose(const std::vector<TimedPose>& sorted,
                                   double t, double max_gap) {
  const auto after = std::upper_bound(
      sorted.begin(), sorted.end(), t,
      [](double time, const TimedPose& pose) { return time < pose.timestamp; });
  if (after == sorted.begin()) return std::nullopt;
  const TimedPose& before = *(after - 1);
  if (before.timestamp == t) return before.world_from_cam;
  if (after == sorted.end() || after->timestamp - before.timestamp > max_gap) {
    return std::nullopt;
  }
  const double alpha =
      (t - before.timestamp) / (after->timestamp - before.timestamp);
  const SE3& a = before.world_from_cam;
  const SE3& b = after->world_from_cam;
  return SE3(a.rotation.slerp(alpha, b.rotation),
             (1.0 - alpha) * a.translation + alpha * b.translation);
}

}  // namespace dpba
