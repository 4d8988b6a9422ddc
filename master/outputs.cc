#include "master/outputs.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <system_error>
#include <type_traits>

#include "common/util/error.h"
#include "common/util/file_util.h"

namespace dpba {
namespace {

namespace fs = std::filesystem;

constexpr char kStagingName[] = ".running";
constexpr char kFailedRunName[] = "failed_run";

// Distinct colours for clusters (cycled).
constexpr std::array<Rgb, 10> kPalette = {{
    {230, 25, 75},
    {60, 180, 75},
    {0, 130, 200},
    {245, 130, 48},
    {145, 30, 180},
    {70, 240, 240},
    {240, 50, 230},
    {210, 245, 60},
    {250, 190, 190},
    {0, 128, 128},
}};

template <class T>
void Append(std::string* bytes, T value) {
  char raw[sizeof(T)];
  std::memcpy(raw, &value, sizeof(T));
  bytes->append(raw, sizeof(T));
}

void RemoveAll(const fs::path& path) {
  std::error_code error;
  fs::remove_all(path, error);
  if (error) {
    ThrowInputError(path.string(), 0, "", "cannot remove: " + error.message());
  }
}

}  // namespace

RunOutputs::RunOutputs(std::string output)
    : output_(std::move(output)), staging_(StagingOf(output_)) {
  CreateDirectories(output_);
  RemoveAll(staging_);
  CreateDirectories(staging_);
}

std::string RunOutputs::StagingOf(const std::string& output) {
  return (fs::path(output) / kStagingName).string();
}

std::string RunOutputs::Path(const std::string& name) const {
  return (fs::path(staging_) / name).string();
}

void RunOutputs::Commit() {
  for (const fs::directory_entry& entry : fs::directory_iterator(staging_)) {
    MoveIntoPlace(entry.path().string(),
                  (fs::path(output_) / entry.path().filename()).string());
  }
  RemoveAll(staging_);
  RemoveAll(fs::path(output_) / kFailedRunName);
}

std::string RunOutputs::Abandon() {
  const std::string failed = (fs::path(output_) / kFailedRunName).string();
  MoveIntoPlace(staging_, failed);
  return failed;
}

std::vector<Rgb> GreyColours(const std::vector<double>& intensity_of_point) {
  std::vector<Rgb> colours(intensity_of_point.size());
  for (size_t q = 0; q < colours.size(); ++q) {
    const double grey = std::isfinite(intensity_of_point[q])
                            ? std::clamp(intensity_of_point[q], 0.0, 255.0)
                            : 0.0;
    const auto level = static_cast<uint8_t>(std::lround(grey));
    colours[q] = {level, level, level};
  }
  return colours;
}

std::vector<Rgb> ClusterColours(const std::vector<int>& cluster_of_point) {
  std::vector<Rgb> colours(cluster_of_point.size());
  for (size_t q = 0; q < colours.size(); ++q) {
    colours[q] =
        kPalette[static_cast<size_t>(cluster_of_point[q]) % kPalette.size()];
  }
  return colours;
}

void WritePointsPly(const std::string& path, const Map& map,
                    const std::vector<Rgb>& colour_of_point) {
  if (colour_of_point.size() != map.points.size()) {
    throw std::invalid_argument(
        "WritePointsPly: " + std::to_string(colour_of_point.size()) +
        " colours for " + std::to_string(map.points.size()) + " points");
  }
  std::string body;
  int64_t count = 0;
  for (size_t q = 0; q < map.points.size(); ++q) {
    Vec3 point_world;
    if (!PointInWorld(map, map.points[q], &point_world)) continue;
    for (int k = 0; k < 3; ++k)
      Append(&body, static_cast<float>(point_world[k]));
    for (int k = 0; k < 3; ++k) Append(&body, colour_of_point[q][k]);
    ++count;
  }
  std::string header =
      "ply\nformat binary_little_endian 1.0\ncomment dpba landmarks\n"
      "element vertex " +
      std::to_string(count) +
      "\nproperty float x\nproperty float y\nproperty float z\n"
      "property uchar red\nproperty uchar green\nproperty uchar blue\n"
      "end_header\n";
  WriteFileAtomic(path, header + body);
}

ConvergenceLog::ConvergenceLog(std::string path)
    : path_(std::move(path)),
      text_(
          "stage,iteration,wall_time_s,global_cost,local_cost,rho,ate,"
          "cpu_time_s,local_iterations,successful_local_steps,"
          "clusters_without_step,consensus_rotation,"
          "consensus_translation_m\n") {}

void ConvergenceLog::Add(const Row& row) {
  const auto optional = [](const auto& value) {
    if (!value) return std::string();
    if constexpr (std::is_same_v<std::decay_t<decltype(*value)>, int>) {
      return std::to_string(*value);
    } else {
      return FormatDouble(*value);
    }
  };
  text_ += row.stage + "," + std::to_string(row.iteration) + "," +
           FormatDouble(row.wall_time_s) + "," + FormatDouble(row.global_cost) +
           "," + FormatDouble(row.local_cost) + "," + optional(row.rho) + "," +
           optional(row.ate) + "," + FormatDouble(row.cpu_time_s) + "," +
           optional(row.local_iterations) + "," +
           optional(row.successful_local_steps) + "," +
           optional(row.clusters_without_step) + "," +
           optional(row.consensus_rotation) + "," +
           optional(row.consensus_translation_m) + "\n";
  WriteFileAtomic(path_, text_);
}

}  // namespace dpba
