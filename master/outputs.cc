#include "master/outputs.h"

#include <array>
#include <cstring>

#include "common/util/file_util.h"

namespace dpba {
namespace {

// Distinct colours for clusters (cycled).
constexpr std::array<std::array<uint8_t, 3>, 10> kPalette = {{
    {230, 25, 75}, {60, 180, 75}, {0, 130, 200}, {245, 130, 48},
    {145, 30, 180}, {70, 240, 240}, {240, 50, 230}, {210, 245, 60},
    {250, 190, 190}, {0, 128, 128},
}};

template <class T>
void Append(std::string* bytes, T value) {
  char raw[sizeof(T)];
  std::memcpy(raw, &value, sizeof(T));
  bytes->append(raw, sizeof(T));
}

}  // namespace

void WritePointsPly(const std::string& path, const Map& map,
                    const std::vector<int>& cluster_of_point) {
  std::string body;
  int64_t count = 0;
  for (size_t q = 0; q < map.points.size(); ++q) {
    Vec3 point_world;
    if (!PointInWorld(map, map.points[q], &point_world)) continue;
    const int cluster = cluster_of_point.empty() ? 0 : cluster_of_point[q];
    const auto& colour = kPalette[cluster % kPalette.size()];
    for (int k = 0; k < 3; ++k) Append(&body, static_cast<float>(point_world[k]));
    for (int k = 0; k < 3; ++k) Append(&body, colour[k]);
    ++count;
  }
  std::string header =
      "ply\nformat binary_little_endian 1.0\ncomment dpba landmarks\n"
      "element vertex " + std::to_string(count) +
      "\nproperty float x\nproperty float y\nproperty float z\n"
      "property uchar red\nproperty uchar green\nproperty uchar blue\n"
      "end_header\n";
  WriteFileAtomic(path, header + body);
}

ConvergenceLog::ConvergenceLog(std::string path)
    : path_(std::move(path)),
      text_("stage,iteration,wall_time_s,global_cost,local_cost,rho,ate\n") {}

void ConvergenceLog::Add(const Row& row) {
  text_ += row.stage + "," + std::to_string(row.iteration) + "," +
           FormatDouble(row.wall_time_s) + "," + FormatDouble(row.global_cost) +
           "," + FormatDouble(row.local_cost) + "," +
           (row.rho ? FormatDouble(*row.rho) : "") + "," +
           (row.ate ? FormatDouble(*row.ate) : "") + "\n";
  WriteFileAtomic(path_, text_);
}

}  // namespace dpba
