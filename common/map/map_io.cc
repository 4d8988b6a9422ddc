#include "common/map/map_io.h"

#include <algorithm>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <numeric>
#include <optional>
#include <stdexcept>
#include <system_error>
#include <utility>

#include <spdlog/spdlog.h>
#include <yaml-cpp/yaml.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "common/map/trajectory.h"
#include "common/util/error.h"
#include "common/util/file_util.h"
#include "common/util/options.h"
#include "common/util/timer.h"
#include "common/util/yaml_file.h"

namespace dpba {
namespace {

namespace fs = std::filesystem;

const std::vector<std::string> kFrameColumns = {
    "id", "timestamp", "image", "tx", "ty", "tz",
    "qx", "qy",        "qz",    "qw", "a",  "b"};
const std::vector<std::string> kPointColumns = {"id", "host", "u", "v",
                                                "inv_dist"};
const std::vector<std::string> kObservationColumns = {"point", "target"};
const std::vector<std::string> kLoopColumns = {"a",  "b",  "tx", "ty", "tz",
                                               "qx", "qy", "qz", "qw", "s"};
constexpr size_t kNumLoopIdColumns = 2;  // the measurement may be left out
constexpr double kMaxQuatNormError = 1e-6;

std::string Join(const std::vector<std::string>& parts, const char* separator) {
  std::string text;
  for (const std::string& part : parts) {
    text += (text.empty() ? "" : separator) + part;
  }
  return text;
}

// cam_from_world <-> world_from_cam. Unlike SE3::Inverse this does not
// renormalise the rotation, which thus survives a write and a read exactly.
SE3 InvertKeepingRotation(const SE3& pose) {
  SE3 inverse;
  inverse.rotation = pose.rotation.conjugate();
  inverse.translation = -(inverse.rotation * pose.translation);
  return inverse;
}

// Why `image` is not a usable path inside the map directory, or "".
std::string ImagePathProblem(const std::string& image) {
  if (image.empty()) return "empty image path";
  if (image.find_first_of(",\r\n") != std::string::npos ||
      image.front() == ' ' || image.back() == ' ') {
    return "image path '" + image +
           "' has a comma, a line break or surrounding spaces";
  }
  const fs::path path(image);
  if (path.is_absolute()) {
    return "image path '" + image + "' must be relative to the map directory";
  }
  for (const fs::path& part : path) {
    if (part == "..") {
      return "image path '" + image + "' must not leave the map directory";
    }
  }
  return "";
}

// ---------------------------------------------------------------- reading

// A CSV file whose header is `columns`, or their first `num_required` when
// the others are optional, read one data row at a time.
class CsvReader {
 public:
  // Opens `path` and checks its header.
  CsvReader(const std::string& path, const std::vector<std::string>& columns,
            size_t num_required);

  const std::string& path() const { return path_; }
  int header_line() const { return header_line_; }

  // Reads the next data row; false at the end of the file.
  bool Next();
  // The current data row: a field for each column of the header, or exactly
  // `num_required`. Valid until Next() is called again.
  RowParser Row() const {
    return RowParser(path_, row_, columns_, num_required_);
  }
  // The line of data row `index` (0-based), read already.
  int LineOfRow(size_t index) const;
  // At least the number of data rows (the lines after the header, blank ones
  // included), to reserve for them: growing by doubling would add the freed
  // copies to the peak memory. Reads the file once more.
  size_t MaxNumRows() const;

 private:
  std::string path_;
  TextRowReader reader_;
  size_t num_required_;
  std::vector<std::string> columns_;  // those in the header
  int header_line_ = 1;
  TextRow row_;  // the header until the first data row
  size_t num_rows_ = 0;
  // (index, line) of each data row that does not follow the line before it
  // (blank lines in between); the others are numbered on from there.
  std::vector<std::pair<size_t, int>> line_jumps_;
};

CsvReader::CsvReader(const std::string& path,
                     const std::vector<std::string>& columns,
                     size_t num_required)
    : path_(path), reader_(path, ',', '\0'), num_required_(num_required) {
  const std::string expected =
      "expected the header '" + Join(columns, ",") + "'";
  if (!reader_.Next(&row_)) {
    ThrowInputError(path, 1, "", "empty file; " + expected);
  }
  header_line_ = row_.line;
  const std::vector<std::string>& names = row_.fields;
  for (size_t i = 0; i < names.size() && i < columns.size(); ++i) {
    if (names[i] != columns[i]) {
      ThrowInputError(path, header_line_, columns[i],
                      "header has '" + names[i] + "'; " + expected);
    }
  }
  if (names.size() > columns.size()) {
    ThrowInputError(path, header_line_, names[columns.size()],
                    "unknown column; " + expected);
  }
  if (names.size() < columns.size() && names.size() != num_required) {
    ThrowInputError(path, header_line_, columns[names.size()],
                    "column missing from the header; " + expected);
  }
  columns_ = names;
}

bool CsvReader::Next() {
  const int previous_line = row_.line;
  if (!reader_.Next(&row_)) return false;
  if (row_.line != previous_line + 1) {
    line_jumps_.emplace_back(num_rows_, row_.line);
  }
  ++num_rows_;
  return true;
}

int CsvReader::LineOfRow(size_t index) const {
  const auto after =
      std::upper_bound(line_jumps_.begin(), line_jumps_.end(), index,
                       [](size_t i, const std::pair<size_t, int>& jump) {
                         return i < jump.first;
                       });
  if (after == line_jumps_.begin()) {
    return header_line_ + 1 + static_cast<int>(index);
  }
  const std::pair<size_t, int>& jump = *std::prev(after);
  return jump.second + static_cast<int>(index - jump.first);
}

size_t CsvReader::MaxNumRows() const {
  std::ifstream file(path_, std::ios::binary);
  std::vector<char> buffer(1 << 16);
  size_t num_lines = 0;
  char last = '\n';
  while (file.read(buffer.data(), buffer.size()) || file.gcount() > 0) {
    const auto end = buffer.begin() + file.gcount();
    num_lines += std::count(buffer.begin(), end, '\n');
    last = end[-1];
  }
  num_lines += last != '\n';  // a last line without one
  const size_t header_lines = header_line_;
  // No rows if the file has shrunk since its header was read.
  return num_lines > header_lines ? num_lines - header_lines : 0;
}

// Calls read_row(row) on each data row of `csv`, then reject_repeats(). A
// row's error is let through only after reject_repeats() on what read_row
// has stored so far (the row's own key when it has stored that already), so
// that the error reported is the one on the earliest line, as if each row
// were checked for a repeat as it is read.
template <typename ReadRow, typename RejectRepeats>
void ReadRows(CsvReader* csv, const ReadRow& read_row,
              const RejectRepeats& reject_repeats) {
  while (csv->Next()) {
    try {
      read_row(csv->Row());
    } catch (const InputError&) {
      reject_repeats();
      throw;
    }
  }
  reject_repeats();
}

// The first of `items` whose key repeats an earlier item's, as (first item
// with that key, the repeat); nullopt when all keys differ. Sorting an
// index per item costs less memory than a hash set of the keys.
template <typename Index, typename T, typename KeyOf>
std::optional<std::pair<size_t, size_t>> FirstRepeat(
    const std::vector<T>& items, const KeyOf& key_of) {
  std::vector<Index> order(items.size());
  std::iota(order.begin(), order.end(), Index{0});
  std::sort(order.begin(), order.end(), [&](Index a, Index b) {
    const auto key_a = key_of(items[a]);
    const auto key_b = key_of(items[b]);
    return key_a < key_b || (key_a == key_b && a < b);
  });
  std::optional<std::pair<size_t, size_t>> first_repeat;
  size_t run_start = 0;  // the first index of the current key in `order`
  for (size_t k = 1; k < order.size(); ++k) {
    if (key_of(items[order[k]]) != key_of(items[order[k - 1]])) {
      run_start = k;
    } else if (!first_repeat || order[k] < first_repeat->second) {
      first_repeat = {order[run_start], order[k]};
    }
  }
  return first_repeat;
}

// Throws for the first of `items`, read from the rows of `csv` in order,
// whose key repeats an earlier one's: "<what(item)> (first on line N)" for
// `field`.
template <typename T, typename KeyOf, typename What>
void RejectRepeatedKeys(const CsvReader& csv, const std::vector<T>& items,
                        const KeyOf& key_of, const std::string& field,
                        const What& what) {
  const std::optional<std::pair<size_t, size_t>> repeat =
      items.size() <= std::numeric_limits<uint32_t>::max()
          ? FirstRepeat<uint32_t>(items, key_of)
          : FirstRepeat<size_t>(items, key_of);
  if (repeat) {
    const auto [first, second] = *repeat;
    ThrowInputError(csv.path(), csv.LineOfRow(second), field,
                    what(items[second]) + " (first on line " +
                        std::to_string(csv.LineOfRow(first)) + ")");
  }
}

Camera ReadCamera(const YAML::Node& node, const std::string& file) {
  CheckMapping(node, file, "camera");
  RejectUnknownKeys(node, file, "camera.",
                    {"model", "width", "height", "intrinsics", "distortion"});
  const YAML::Node model_node = RequiredKey(node, "model", file, "camera.");
  std::string model_name;
  ReadYamlScalar(model_node, file, "camera.model", &model_name);
  CameraModel model = CameraModel::kPinhole;
  if (!FromString(model_name, &model)) {
    ThrowInputError(file, YamlLine(model_node), "camera.model",
                    "unknown camera model '" + model_name +
                        "' (expected pinhole, radtan or kannala_brandt)");
  }
  int width = 0;
  int height = 0;
  for (const auto& [key, value] :
       {std::pair("width", &width), std::pair("height", &height)}) {
    const YAML::Node size_node = RequiredKey(node, key, file, "camera.");
    ReadYamlScalar(size_node, file, std::string("camera.") + key, value);
    if (*value <= 0) {
      ThrowInputError(file, YamlLine(size_node), std::string("camera.") + key,
                      "must be positive");
    }
  }
  const YAML::Node intrinsics_node =
      RequiredKey(node, "intrinsics", file, "camera.");
  const std::vector<double> intrinsics =
      ReadNumbers(intrinsics_node, file, "camera.intrinsics", 4);
  const std::vector<double> distortion =
      ReadDistortion(node, file, "camera.", "distortion", model);
  try {
    return Camera(model, width, height,
                  {intrinsics[0], intrinsics[1], intrinsics[2], intrinsics[3]},
                  distortion);
  } catch (const std::invalid_argument& e) {  // the sizes are checked above
    ThrowInputError(file, YamlLine(intrinsics_node), "camera.intrinsics",
                    e.what());
  }
}

// The files named by map.yaml, as paths; optional ones are "" when absent.
struct MapFiles {
  std::string frames, points, observations, loops, groundtruth;
};

// Reads map.yaml into map->camera and returns the files it names.
MapFiles ReadMapYaml(const std::string& directory, Map* map) {
  const std::string file = (fs::path(directory) / "map.yaml").string();
  const YAML::Node root = LoadYamlFile(file);
  CheckMapping(root, file, "map.yaml");
  std::string format;
  int version = 0;
  const YAML::Node format_node = RequiredKey(root, "format", file, "");
  ReadYamlScalar(format_node, file, "format", &format);
  if (format != "dpba-map") {
    ThrowInputError(file, YamlLine(format_node), "format",
                    "expected 'dpba-map', got '" + format + "'");
  }
  const YAML::Node version_node = RequiredKey(root, "version", file, "");
  ReadYamlScalar(version_node, file, "version", &version);
  if (version != 1) {
    ThrowInputError(file, YamlLine(version_node), "version",
                    "unsupported version " + std::to_string(version) +
                        " (this reader supports 1)");
  }
  RejectUnknownKeys(root, file, "",
                    {"format", "version", "camera", "frames", "points",
                     "observations", "loops", "groundtruth"});
  map->camera = ReadCamera(RequiredKey(root, "camera", file, ""), file);

  const auto path_of = [&](const std::string& key, bool required) {
    const YAML::Node node =
        required ? RequiredKey(root, key, file, "") : root[key];
    if (!node) return std::string();
    std::string name;
    ReadYamlScalar(node, file, key, &name);
    const std::string path = (fs::path(directory) / name).string();
    if (!IsRegularFile(path)) {
      ThrowInputError(file, YamlLine(node), key,
                      "file '" + path + "' not found");
    }
    return path;
  };
  MapFiles files;
  files.frames = path_of("frames", true);
  files.points = path_of("points", true);
  files.observations = path_of("observations", true);
  files.loops = path_of("loops", false);
  files.groundtruth = path_of("groundtruth", false);
  return files;
}

void CheckImage(const RowParser& row, const std::string& path,
                const Camera& camera) {
  if (!IsRegularFile(path)) row.Fail(2, "image '" + path + "' not found");
  const cv::Mat image = cv::imread(path, cv::IMREAD_UNCHANGED);
  if (image.empty()) row.Fail(2, "cannot read image '" + path + "'");
  if (image.depth() != CV_8U && image.depth() != CV_16U) {
    row.Fail(2, "image '" + path + "' is neither 8-bit nor 16-bit");
  }
  const std::string mismatch =
      camera.ImageSizeMismatch(path, image.cols, image.rows);
  if (!mismatch.empty()) row.Fail(2, mismatch);
}

// The id in column `col`, which must name a frame of `map`.
FrameId ReadFrameId(const RowParser& row, size_t col, const Map& map) {
  const FrameId id = row.Id(col);
  if (map.FrameIndex(id) < 0) {
    row.Fail(col, "unknown frame id " + std::to_string(id));
  }
  return id;
}

template <typename T>
void RejectRepeatedIds(const CsvReader& csv, const std::vector<T>& items) {
  RejectRepeatedKeys(
      csv, items, [](const T& item) { return item.id; }, "id",
      [](const T& item) { return "duplicate id " + std::to_string(item.id); });
}

void ReadFrames(const std::string& path, const std::string& directory,
                const MapReadOptions& options, Map* map) {
  CsvReader csv(path, kFrameColumns, kFrameColumns.size());
  std::vector<Frame>& frames = map->frames;
  frames.reserve(csv.MaxNumRows());
  const auto read_frame = [&](const RowParser& row) {
    const FrameId id = row.Id(0);
    Frame& frame = frames.emplace_back();  // its id is checked for repeats
    frame.id = id;
    frame.timestamp = row.Double(1);
    frame.image = row.Text(2);
    const std::string problem = ImagePathProblem(frame.image);
    if (!problem.empty()) row.Fail(2, problem);
    frame.cam_from_world =
        InvertKeepingRotation(ParsePose(row, 3, kMaxQuatNormError));
    frame.a = row.Double(10);
    frame.b = row.Double(11);
    if (options.check_images) {
      CheckImage(row, (fs::path(directory) / frame.image).string(),
                 map->camera);
    }
  };
  ReadRows(&csv, read_frame, [&] { RejectRepeatedIds(csv, frames); });
  if (frames.empty()) ThrowInputError(path, csv.header_line(), "", "no frames");
  map->RebuildIndex();
}

void ReadPoints(const std::string& path, Map* map) {
  CsvReader csv(path, kPointColumns, kPointColumns.size());
  const double u_max = map->camera.width() - 1;
  const double v_max = map->camera.height() - 1;
  std::vector<Point>& points = map->points;
  points.reserve(csv.MaxNumRows());
  const auto read_point = [&](const RowParser& row) {
    const PointId id = row.Id(0);
    Point& point = points.emplace_back();  // its id is checked for repeats
    point.id = id;
    point.host = ReadFrameId(row, 1, *map);
    point.uv_host = Vec2(row.Double(2), row.Double(3));
    if (point.uv_host.x() < 0 || point.uv_host.x() > u_max) {
      row.Fail(2, "outside the image [0, " + FormatDouble(u_max) + "]");
    }
    if (point.uv_host.y() < 0 || point.uv_host.y() > v_max) {
      row.Fail(3, "outside the image [0, " + FormatDouble(v_max) + "]");
    }
    point.inv_dist_host = row.Double(4);
    if (!(point.inv_dist_host > 0)) row.Fail(4, "must be greater than 0");
  };
  ReadRows(&csv, read_point, [&] { RejectRepeatedIds(csv, points); });
  map->RebuildIndex();
}

void ReadObservations(const std::string& path, Map* map) {
  CsvReader csv(path, kObservationColumns, kObservationColumns.size());
  std::vector<Observation>& observations = map->observations;
  observations.reserve(csv.MaxNumRows());
  const auto read_observation = [&](const RowParser& row) {
    Observation observation;
    observation.point = row.Id(0);
    const int64_t point_index = map->PointIndex(observation.point);
    if (point_index < 0) {
      row.Fail(0, "unknown point id " + std::to_string(observation.point));
    }
    observation.target = ReadFrameId(row, 1, *map);
    if (observation.target == map->points[point_index].host) {
      row.Fail(1, "frame " + std::to_string(observation.target) +
                      " is the host of point " +
                      std::to_string(observation.point));
    }
    observations.push_back(observation);  // checked for repeats, last
  };
  const auto reject_repeats = [&] {
    RejectRepeatedKeys(
        csv, observations,
        [](const Observation& observation) {
          return std::make_pair(observation.point, observation.target);
        },
        kObservationColumns[1],
        [](const Observation&) {
          return std::string("duplicate observation");
        });
  };
  ReadRows(&csv, read_observation, reject_repeats);
  if (observations.empty()) {
    ThrowInputError(path, csv.header_line(), "", "no observations");
  }
}

void ReadLoops(const std::string& path, Map* map) {
  CsvReader csv(path, kLoopColumns, kNumLoopIdColumns);
  while (csv.Next()) {
    const RowParser row = csv.Row();
    LoopEdge loop;
    loop.a = ReadFrameId(row, 0, *map);
    loop.b = ReadFrameId(row, 1, *map);
    if (loop.a == loop.b) row.Fail(1, "a loop needs two different frames");
    size_t num_given = 0;
    for (size_t col = kNumLoopIdColumns; col < row.size(); ++col) {
      num_given += !row.IsEmpty(col);
    }
    if (num_given > 0) {
      for (size_t col = kNumLoopIdColumns; col < kLoopColumns.size(); ++col) {
        if (row.IsEmpty(col)) {
          row.Fail(col,
                   "empty; the measurement columns are either all given "
                   "or all empty");
        }
      }
      const SE3 pose = ParsePose(row, 2, kMaxQuatNormError);
      Sim3 a_from_b;
      a_from_b.rotation = pose.rotation;
      a_from_b.translation = pose.translation;
      a_from_b.scale = row.Double(9);
      if (!(a_from_b.scale > 0)) row.Fail(9, "must be greater than 0");
      loop.a_from_b = a_from_b;
    }
    map->loops.push_back(loop);
  }
}

// ---------------------------------------------------------------- writing

std::string FramesCsv(const Map& map) {
  std::string text = Join(kFrameColumns, ",") + "\n";
  for (const Frame& frame : map.frames) {
    text += std::to_string(frame.id) + "," + FormatFixed(frame.timestamp) +
            "," + frame.image + "," +
            FormatPose(InvertKeepingRotation(frame.cam_from_world), ',') + "," +
            FormatDouble(frame.a) + "," + FormatDouble(frame.b) + "\n";
  }
  return text;
}

std::string PointsCsv(const Map& map) {
  std::string text = Join(kPointColumns, ",") + "\n";
  for (const Point& point : map.points) {
    text += std::to_string(point.id) + "," + std::to_string(point.host) + "," +
            FormatDouble(point.uv_host.x()) + "," +
            FormatDouble(point.uv_host.y()) + "," +
            FormatDouble(point.inv_dist_host) + "\n";
  }
  return text;
}

std::string ObservationsCsv(const Map& map) {
  std::string text = Join(kObservationColumns, ",") + "\n";
  for (const Observation& observation : map.observations) {
    text += std::to_string(observation.point) + "," +
            std::to_string(observation.target) + "\n";
  }
  return text;
}

std::string LoopsCsv(const Map& map) {
  std::string text = Join(kLoopColumns, ",") + "\n";
  for (const LoopEdge& loop : map.loops) {
    text += std::to_string(loop.a) + "," + std::to_string(loop.b);
    if (loop.a_from_b) {
      SE3 pose;
      pose.rotation = loop.a_from_b->rotation;
      pose.translation = loop.a_from_b->translation;
      text += "," + FormatPose(pose, ',') + "," +
              FormatDouble(loop.a_from_b->scale);
    } else {
      text += std::string(kLoopColumns.size() - kNumLoopIdColumns, ',');
    }
    text += "\n";
  }
  return text;
}

std::string MapYaml(const Map& map) {
  const Camera& camera = map.camera;
  std::vector<std::string> intrinsics, distortion;
  for (double x : camera.intrinsics()) intrinsics.push_back(FormatDouble(x));
  for (double x : camera.distortion()) distortion.push_back(FormatDouble(x));
  std::string text = "format: dpba-map\nversion: 1\ncamera:\n";
  text += "  model: " + ToString(camera.model()) + "\n";
  text += "  width: " + std::to_string(camera.width()) + "\n";
  text += "  height: " + std::to_string(camera.height()) + "\n";
  text += "  intrinsics: [" + Join(intrinsics, ", ") + "]\n";
  text += "  distortion: [" + Join(distortion, ", ") + "]\n";
  text += "frames: frames.csv\npoints: points.csv\n";
  text += "observations: observations.csv\n";
  if (!map.loops.empty()) text += "loops: loops.csv\n";
  if (!map.groundtruth.empty()) text += "groundtruth: groundtruth.tum\n";
  return text;
}

void WriteImages(const Map& map, const fs::path& directory,
                 const std::vector<cv::Mat>* images) {
  for (size_t i = 0; i < map.frames.size(); ++i) {
    const Frame& frame = map.frames[i];
    const std::string problem = ImagePathProblem(frame.image);
    if (!problem.empty()) {
      throw std::invalid_argument("frame " + std::to_string(frame.id) + ": " +
                                  problem);
    }
    const fs::path destination = directory / frame.image;
    CreateDirectories(destination.parent_path().string());
    if (images != nullptr) {
      std::vector<uchar> png;
      if ((*images)[i].empty() || !cv::imencode(".png", (*images)[i], png)) {
        ThrowInputError(destination.string(), 0, "",
                        "cannot encode the image of frame " +
                            std::to_string(frame.id) + " as PNG");
      }
      WriteFileAtomic(destination.string(),
                      std::string(png.begin(), png.end()));
      continue;
    }
    if (fs::exists(destination)) continue;  // frames sharing one image
    const fs::path source = fs::path(map.directory) / frame.image;
    if (!fs::is_regular_file(source)) {
      ThrowInputError(
          source.string(), 0, "",
          "image of frame " + std::to_string(frame.id) + " not found");
    }
    std::error_code error;
    fs::create_hard_link(source, destination, error);
    if (error) fs::copy_file(source, destination, error);
    if (error) {
      ThrowInputError(
          destination.string(), 0, "",
          "cannot copy '" + source.string() + "': " + error.message());
    }
  }
}

}  // namespace

std::vector<double> ReadDistortion(const YAML::Node& parent,
                                   const std::string& file,
                                   const std::string& prefix,
                                   const std::string& key, CameraModel model) {
  const YAML::Node node = RequiredKey(parent, key, file, prefix);
  std::vector<double> distortion =
      ReadNumbers(node, file, prefix + key, node.size());
  const std::string count_mismatch =
      DistortionCountMismatch(model, distortion.size());
  if (!count_mismatch.empty()) {
    ThrowInputError(file, YamlLine(node), prefix + key, count_mismatch);
  }
  return distortion;
}

Camera ReadCameraBlock(const std::string& yaml_file) {
  const YAML::Node root = LoadYamlFile(yaml_file);
  CheckMapping(root, yaml_file, "the file");
  return ReadCamera(RequiredKey(root, "camera", yaml_file, ""), yaml_file);
}

// provenance.yaml (docs/map_format.md): `applied`, a list of stage names.
std::vector<std::string> ReadProvenance(const std::string& file) {
  const YAML::Node root = LoadYamlFile(file);
  CheckMapping(root, file, "provenance.yaml");
  RejectUnknownKeys(root, file, "", {"applied"});
  const YAML::Node applied = RequiredKey(root, "applied", file, "");
  if (!applied.IsSequence()) {
    ThrowInputError(file, YamlLine(applied), "applied",
                    "expected a list of stage names");
  }
  std::vector<std::string> stages;
  const std::vector<std::string>& names = MapStageNames();
  for (size_t k = 0; k < applied.size(); ++k) {
    const std::string key = "applied[" + std::to_string(k) + "]";
    std::string stage;
    ReadYamlScalar(applied[k], file, key, &stage);
    if (std::find(names.begin(), names.end(), stage) == names.end()) {
      ThrowInputError(file, YamlLine(applied[k]), key,
                      "unknown stage '" + stage +
                          "' (expected one of: " + Join(names, ", ") + ")");
    }
    stages.push_back(stage);
  }
  return stages;
}

std::string ProvenanceYaml(const Map& map) {
  return "# stages dpba applied to this map, in order\napplied: [" +
         Join(map.applied_stages, ", ") + "]\n";
}

std::vector<Image> LoadFrameImages(const Map& map) {
  spdlog::info("loading {} images from {}", map.frames.size(), map.directory);
  const auto start = std::chrono::steady_clock::now();
  std::vector<Image> images;
  images.reserve(map.frames.size());
  for (const Frame& frame : map.frames) {
    images.push_back(LoadImage(map.directory + "/" + frame.image));
  }
  spdlog::info("loaded {} images in {:.2f} s", images.size(),
               SecondsSince(start));
  return images;
}

Map ReadMap(const std::string& directory, const MapReadOptions& options) {
  if (!fs::is_directory(directory)) {
    ThrowInputError(directory, 0, "", "map directory not found");
  }
  Map map;
  map.directory = directory;
  const MapFiles files = ReadMapYaml(directory, &map);
  ReadFrames(files.frames, directory, options, &map);
  ReadPoints(files.points, &map);
  ReadObservations(files.observations, &map);
  if (!files.loops.empty()) ReadLoops(files.loops, &map);
  if (!files.groundtruth.empty()) map.groundtruth = ReadTum(files.groundtruth);
  const fs::path provenance = fs::path(directory) / kProvenanceFile;
  if (PathExists(provenance)) {
    map.applied_stages = ReadProvenance(provenance.string());
  }
  return map;
}

void WriteMap(const Map& map, const std::string& directory,
              const std::vector<cv::Mat>* images) {
  if (images != nullptr && images->size() != map.frames.size()) {
    throw std::invalid_argument("WriteMap: " + std::to_string(images->size()) +
                                " images for " +
                                std::to_string(map.frames.size()) + " frames");
  }
  fs::path target = fs::absolute(directory).lexically_normal();
  if (!target.has_filename()) target = target.parent_path();  // "dir/"
  const bool replace = fs::exists(target);
  if (replace &&
      (!fs::is_directory(target) ||
       (!fs::is_empty(target) && !fs::exists(target / "map.yaml")))) {
    ThrowInputError(target.string(), 0, "",
                    "exists and is not a map directory; not replacing it");
  }
  CreateDirectories(target.parent_path().string());

  fs::path temp;
  std::error_code error;
  do {
    temp = FreshSiblingPath(target.string(), "tmp");
  } while (!fs::create_directory(temp, error) && !error);
  if (error) {
    ThrowInputError(temp.string(), 0, "",
                    "cannot create directory: " + error.message());
  }
  try {
    WriteFileAtomic((temp / "map.yaml").string(), MapYaml(map));
    WriteFileAtomic((temp / "frames.csv").string(), FramesCsv(map));
    WriteFileAtomic((temp / "points.csv").string(), PointsCsv(map));
    WriteFileAtomic((temp / "observations.csv").string(), ObservationsCsv(map));
    if (!map.loops.empty()) {
      WriteFileAtomic((temp / "loops.csv").string(), LoopsCsv(map));
    }
    if (!map.groundtruth.empty()) {
      WriteTum((temp / "groundtruth.tum").string(), map.groundtruth);
    }
    if (!map.applied_stages.empty()) {
      WriteFileAtomic((temp / kProvenanceFile).string(), ProvenanceYaml(map));
    }
    WriteImages(map, temp, images);
    MoveIntoPlace(temp.string(), target.string());
  } catch (...) {
    std::error_code ignored;
    fs::remove_all(temp, ignored);
    throw;
  }
}

}  // namespace dpba
