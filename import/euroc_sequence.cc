#include "import/euroc_sequence.h"

#include <algorithm>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <vector>

#include "common/map/trajectory.h"
#include "common/util/error.h"
#include "common/util/file_util.h"
#include "common/util/options.h"
#include "import/euroc_calibration.h"

namespace dpba {
namespace importer {
namespace {

namespace fs = std::filesystem;

const std::vector<std::string> kGroundtruthColumns = {
    "timestamp",  "p_RS_R_x",   "p_RS_R_y",   "p_RS_R_z",   "q_RS_w",
    "q_RS_x",     "q_RS_y",     "q_RS_z",     "v_RS_R_x",   "v_RS_R_y",
    "v_RS_R_z",   "b_w_RS_S_x", "b_w_RS_S_y", "b_w_RS_S_z", "b_a_RS_S_x",
    "b_a_RS_S_y", "b_a_RS_S_z"};

// The file gives the quaternions to 6 digits or so; as ReadTum's default.
constexpr double kMaxQuatNormError = 1e-3;

// The body's poses in the world (world_from_body) of a EuRoC ground-truth
// data.csv, sorted by timestamp.
std::vector<TimedPose> ReadBodyGroundtruth(const std::string& path) {
  std::vector<TimedPose> world_from_body;
  for (const TextRow& text_row : ReadTextRows(path, ',', '#')) {
    const RowParser row(path, text_row, kGroundtruthColumns,
                        kGroundtruthColumns.size());
    SE3 pose;
    pose.translation = Vec3(row.Double(1), row.Double(2), row.Double(3));
    pose.rotation =
        ParseQuaternion(row, {4, 5, 6, 7}, "q_RS_w..q_RS_z", kMaxQuatNormError);
    world_from_body.push_back({1e-9 * row.Id(0), pose});
  }
  std::stable_sort(world_from_body.begin(), world_from_body.end(),
                   [](const TimedPose& a, const TimedPose& b) {
                     return a.timestamp < b.timestamp;
                   });
  return world_from_body;
}

}  // namespace

bool EurocSequenceOptions::Check(std::string* why) const {
  return CheckField(max_groundtruth_gap > 0.0, "max_groundtruth_gap", "> 0",
                    max_groundtruth_gap, why);
}

Sequence ReadEurocSequence(const std::string& mav0_folder,
                           const std::string& poses_path,
                           const EurocSequenceOptions& options,
                           const AssociationOptions& association) {
  std::string why;
  if (!options.Check(&why)) {
    throw std::invalid_argument("EurocSequenceOptions: " + why);
  }
  if (!association.Check(&why)) {
    throw std::invalid_argument("AssociationOptions: " + why);
  }
  if (!fs::is_directory(mav0_folder)) {
    ThrowInputError(mav0_folder, 0, "", "folder not found");
  }
  const fs::path root(mav0_folder);
  const std::string left_calibration = (root / "cam0" / "sensor.yaml").string();
  const std::string right_calibration =
      (root / "cam1" / "sensor.yaml").string();
  const std::string right_list = (root / "cam1" / "data.csv").string();
  const std::string groundtruth_file =
      (root / "state_groundtruth_estimate0" / "data.csv").string();
  const EurocCamera left = ReadEurocCamera(left_calibration);
  const EurocCamera right = ReadEurocCamera(right_calibration);

  Sequence sequence;
  sequence.camera = left.camera;
  sequence.depth_source = DepthSource::kStereo;
  sequence.stereo = StereoCamera{
      right.camera,
      RightFromLeft(left, left_calibration, right, right_calibration)};
  const std::vector<ListedImage> left_images =
      ReadImageList((root / "cam0" / "data.csv").string(), ',',
                    StampUnit::kNanoseconds, (root / "cam0" / "data").string());
  const std::vector<ListedImage> right_images =
      ReadImageList(right_list, ',', StampUnit::kNanoseconds,
                    (root / "cam1" / "data").string());

  std::vector<TimedPose> world_from_body;
  if (poses_path.empty() || PathExists(groundtruth_file)) {
    world_from_body = ReadBodyGroundtruth(groundtruth_file);
  }
  const SE3& body_from_cam0 = *left.body_from_sensor;
  std::vector<SequenceImageWithGroundtruth> images;
  for (const ListedImage& listed : left_images) {
    std::optional<SE3> world_from_cam0;
    if (const std::optional<SE3> world_from_body_at = InterpolatePose(
            world_from_body, listed.timestamp, options.max_groundtruth_gap)) {
      world_from_cam0 = *world_from_body_at * body_from_cam0;
    }
    images.push_back({listed.image, "", world_from_cam0});
  }
  SetStartingPoses(images, poses_path, groundtruth_file, association,
                   &sequence);

  std::vector<PosedImage> left_posed;
  for (const SequenceFrame& frame : sequence.frames) {
    left_posed.push_back(
        {{frame.timestamp_ns, frame.image}, frame.world_from_cam});
  }
  std::vector<SequenceImage> right_candidates;
  for (const ListedImage& listed : right_images) {
    right_candidates.push_back(listed.image);
  }
  const std::vector<SequenceImage> right_matched =
      MatchImages(left_posed, right_candidates, association.max_time_difference,
                  "right image in " + right_list);
  for (size_t i = 0; i < right_matched.size(); ++i) {
    sequence.frames[i].depth = right_matched[i].path;
  }
  return sequence;
}

}  // namespace importer
}  // namespace dpba
