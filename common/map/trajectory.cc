#include "common/map/trajectory.h"

#include <cmath>
#include <limits>

#include "common/util/error.h"

namespace dpba {
namespace {

const std::vector<std::string> kTumColumns = {"timestamp", "tx", "ty", "tz",
                                              "qx",        "qy", "qz", "qw"};

}  // namespace

SE3 ParsePose(const RowParser& row, size_t first, double max_quat_norm_error) {
  const Vec3 translation(row.Double(first), row.Double(first + 1),
                         row.Double(first + 2));
  const Quat q(row.Double(first + 6), row.Double(first + 3),
               row.Double(first + 4), row.Double(first + 5));
  const double norm = q.norm();
  if (!(std::abs(norm - 1.0) <= max_quat_norm_error)) {
    row.Fail("qx..qw", "quaternion norm " + FormatDouble(norm) +
                           " differs from 1 by more than " +
                           FormatDouble(max_quat_norm_error));
  }
  // Members are set directly: the SE3 constructor would normalise again.
  SE3 pose;
  const double kUnitToRounding = 8 * std::numeric_limits<double>::epsilon();
  pose.rotation = std::abs(norm - 1.0) <= kUnitToRounding ? q : q.normalized();
  pose.translation = translation;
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

}  // namespace dpba
