#include "common/map/map_spill.h"

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <vector>

#include "common/util/error.h"
#include "common/util/file_util.h"

namespace dpba {
namespace {

// The file: this magic, the two counts (uint64), then one column per field
// of points (id, host, u, v, inverse distance) and of observations (point,
// target), 8 bytes per value, in the machine's byte order: the file lives
// as long as the process that wrote it.
constexpr char kMagic[8] = {'d', 'p', 'b', 'a', 's', 'p', 'l', '1'};
constexpr size_t kChunkValues = size_t{1} << 16;

template <class Value>
void WriteValues(std::ofstream& file, const Value* values, size_t count) {
  file.write(reinterpret_cast<const char*>(values),
             static_cast<std::streamsize>(count * sizeof(Value)));
}

// One column: get(item) of every item, written kChunkValues at a time.
template <class Value, class Item, class Get>
void WriteColumn(std::ofstream& file, const std::vector<Item>& items, Get get) {
  std::vector<Value> chunk;
  chunk.reserve(std::min(items.size(), kChunkValues));
  for (size_t begin = 0; begin < items.size(); begin += kChunkValues) {
    const size_t end = std::min(items.size(), begin + kChunkValues);
    chunk.clear();
    for (size_t i = begin; i < end; ++i) chunk.push_back(get(items[i]));
    WriteValues(file, chunk.data(), chunk.size());
  }
}

// Reads one column into `items` (already sized) with set(item, value);
// false when the file ends first.
template <class Value, class Item, class Set>
bool ReadColumn(std::ifstream& file, std::vector<Item>* items, Set set) {
  std::vector<Value> chunk;
  for (size_t begin = 0; begin < items->size(); begin += kChunkValues) {
    const size_t end = std::min(items->size(), begin + kChunkValues);
    chunk.resize(end - begin);
    if (!file.read(
            reinterpret_cast<char*>(chunk.data()),
            static_cast<std::streamsize>(chunk.size() * sizeof(Value)))) {
      return false;
    }
    for (size_t i = begin; i < end; ++i) set(&(*items)[i], chunk[i - begin]);
  }
  return true;
}

}  // namespace

SpilledMapStructure::SpilledMapStructure(Map* map,
                                         const std::string& path_prefix)
    : map_(map), path_(FreshSiblingPath(path_prefix, "spill")) {
  num_points_ = map->points.size();
  num_observations_ = map->observations.size();
  {
    std::ofstream file(path_, std::ios::binary | std::ios::trunc);
    if (!file) ThrowInputError(path_, 0, "", "cannot create the spill file");
    file.write(kMagic, sizeof(kMagic));
    const uint64_t counts[2] = {num_points_, num_observations_};
    WriteValues(file, counts, 2);
    const std::vector<Point>& points = map->points;
    WriteColumn<int64_t>(file, points, [](const Point& p) { return p.id; });
    WriteColumn<int64_t>(file, points, [](const Point& p) { return p.host; });
    WriteColumn<double>(file, points,
                        [](const Point& p) { return p.uv_host.x(); });
    WriteColumn<double>(file, points,
                        [](const Point& p) { return p.uv_host.y(); });
    WriteColumn<double>(file, points,
                        [](const Point& p) { return p.inv_dist_host; });
    const std::vector<Observation>& observations = map->observations;
    WriteColumn<int64_t>(file, observations,
                         [](const Observation& o) { return o.point; });
    WriteColumn<int64_t>(file, observations,
                         [](const Observation& o) { return o.target; });
    file.flush();
    if (!file) {
      file.close();
      std::remove(path_.c_str());
      ThrowInputError(path_, 0, "", "cannot write the spill file");
    }
    bytes_ = sizeof(kMagic) + 2 * sizeof(uint64_t) +
             8 * (5 * num_points_ + 2 * num_observations_);
  }
  map->points = std::vector<Point>();
  map->observations = std::vector<Observation>();
  map->RebuildIndex();
}

SpilledMapStructure::~SpilledMapStructure() {
  if (!restored_) std::remove(path_.c_str());
}

void SpilledMapStructure::Restore() {
  std::ifstream file(path_, std::ios::binary);
  if (!file) ThrowInputError(path_, 0, "", "cannot open the spill file");
  char magic[sizeof(kMagic)];
  uint64_t counts[2] = {0, 0};
  if (!file.read(magic, sizeof(magic)) ||
      std::memcmp(magic, kMagic, sizeof(kMagic)) != 0 ||
      !file.read(reinterpret_cast<char*>(counts), sizeof(counts)) ||
      counts[0] != num_points_ || counts[1] != num_observations_) {
    ThrowInputError(path_, 0, "",
                    "not the spill file written for this map (header)");
  }
  std::vector<Point> points(num_points_);
  std::vector<Observation> observations(num_observations_);
  const bool complete =
      ReadColumn<int64_t>(file, &points,
                          [](Point* p, int64_t v) { p->id = v; }) &&
      ReadColumn<int64_t>(file, &points,
                          [](Point* p, int64_t v) { p->host = v; }) &&
      ReadColumn<double>(file, &points,
                         [](Point* p, double v) { p->uv_host.x() = v; }) &&
      ReadColumn<double>(file, &points,
                         [](Point* p, double v) { p->uv_host.y() = v; }) &&
      ReadColumn<double>(file, &points,
                         [](Point* p, double v) { p->inv_dist_host = v; }) &&
      ReadColumn<int64_t>(file, &observations,
                          [](Observation* o, int64_t v) { o->point = v; }) &&
      ReadColumn<int64_t>(file, &observations,
                          [](Observation* o, int64_t v) { o->target = v; });
  if (!complete || file.peek() != std::char_traits<char>::eof()) {
    ThrowInputError(path_, 0, "",
                    "the spill file is not as long as the one written (" +
                        std::to_string(bytes_) + " bytes)");
  }
  file.close();
  map_->points = std::move(points);
  map_->observations = std::move(observations);
  map_->RebuildIndex();
  restored_ = true;
  std::remove(path_.c_str());
}

}  // namespace dpba
