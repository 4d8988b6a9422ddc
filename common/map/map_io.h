// Reader and writer for the map directory format (docs/map_format.md).
#pragma once

#include <string>
#include <vector>

#include "common/geometry/image.h"
#include "common/map/map.h"

namespace cv {
class Mat;
}
namespace YAML {
class Node;
}

namespace dpba {

// Beside map.yaml: the stages already applied (Map::applied_stages), written
// when there are any.
constexpr char kProvenanceFile[] = "provenance.yaml";

struct MapReadOptions {
  // Open every image to check that it is readable and has the camera's
  // size. Costs one decode per frame; the images are not kept.
  bool check_images = true;
};

// Reads and validates a map directory. Any violation of the spec throws
// InputError whose message names the file, the line and the field.
Map ReadMap(const std::string& directory, const MapReadOptions& options = {});

// The camera block (`camera:` with model, width, height, intrinsics,
// distortion) of a YAML file in map.yaml's format: a map's own map.yaml or
// a file holding only that block. Throws InputError naming the file, line
// and field.
Camera ReadCameraBlock(const std::string& yaml_file);

// The distortion coefficients under `parent[key]` of a YAML `file`: a
// list of finite numbers of a count that `model` takes
// (DistortionCountMismatch). Throws InputError naming the file, the line
// and the field prefix + key otherwise. Used by map.yaml's camera block and
// EuRoC's sensor.yaml.
std::vector<double> ReadDistortion(const YAML::Node& parent,
                                   const std::string& file,
                                   const std::string& prefix,
                                   const std::string& key, CameraModel model);

// The images of map.frames, in map order, from map.directory (logged with
// the time it took). Throws InputError naming an image that cannot be read.
std::vector<Image> LoadFrameImages(const Map& map);

// Writes `map` to `directory` atomically: all files go to a temporary
// sibling directory that replaces `directory` only once complete. Frame i's
// image comes from images[i] when `images` is given (written as PNG at
// frames[i].image); otherwise it is hard-linked, or copied, from
// map.directory/frames[i].image.
void WriteMap(const Map& map, const std::string& directory,
              const std::vector<cv::Mat>* images = nullptr);

}  // namespace dpba
