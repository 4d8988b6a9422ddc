// TUM trajectory files: "timestamp tx ty tz qx qy qz qw", camera-to-world.
#pragma once

#include <array>
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "common/map/map.h"
#include "common/util/file_util.h"

namespace dpba {

// Reads a TUM file; '#' lines and blank lines are skipped. Throws
// InputError naming file, line and column on malformed rows, NaN/inf, or a
// quaternion whose norm differs from 1 by more than `max_quat_norm_error`.
std::vector<TimedPose> ReadTum(const std::string& path,
                               double max_quat_norm_error = 1e-3);

// Writes poses atomically (temporary file, then rename), full precision.
void WriteTum(const std::string& path, const std::vector<TimedPose>& poses);

// The pose in the 7 columns tx ty tz qx qy qz qw of `row` starting at
// `first` (the TUM layout, also used by the map's CSV files). The quaternion
// is normalised, except that one already unit to rounding keeps its bits, so
// that writing and reading a pose reproduces it exactly.
SE3 ParsePose(const RowParser& row, size_t first, double max_quat_norm_error);

// The quaternion in the columns `wxyz` (w, x, y, z) of `row`, checked and
// normalised as ParsePose does; a norm error names `field`.
Quat ParseQuaternion(const RowParser& row, const std::array<size_t, 4>& wxyz,
                     const std::string& field, double max_quat_norm_error);

// "tx ty tz qx qy qz qw", joined by `delimiter`, each value exact.
std::string FormatPose(const SE3& pose, char delimiter);

// The pose at time `t` of the trajectory `sorted` (by timestamp): the
// sample at `t`, or between the two samples around it the translation
// interpolated linearly and the rotation by slerp. None when `t` is outside
// the samples' span or the two samples are more than `max_gap` (s) apart.
std::optional<SE3> InterpolatePose(const std::vector<TimedPose>& sorted,
                                   double t, double max_gap);

}  // namespace dpba
