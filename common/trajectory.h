// TUM trajectory files: "timestamp tx ty tz qx qy qz qw", camera-to-world.
#pragma once

#include <string>
#include <vector>

#include "common/map.h"

namespace dpba {

// Reads a TUM file; '#' lines and blank lines are skipped. Throws
// InputError naming file, line and column on malformed rows, NaN/inf, or a
// quaternion whose norm differs from 1 by more than `max_quat_norm_error`.
std::vector<TimedPose> ReadTum(const std::string& path,
                               double max_quat_norm_error = 1e-3);

// Writes poses atomically (temporary file, then rename), full precision.
void WriteTum(const std::string& path, const std::vector<TimedPose>& poses);

}  // namespace dpba
