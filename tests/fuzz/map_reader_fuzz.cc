// The map reader (docs/map_format.md) on map.yaml and the files it names;
// the images are not opened (MapReadOptions::check_images), the map is
// summarised as the stages do before they use it.
#include "common/map/map_io.h"
#include "common/map/map_stats.h"
#include "tests/fuzz/fuzz_files.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static dpba::fuzz::FuzzFiles files({"map.yaml", "frames.csv", "points.csv",
                                      "observations.csv", "loops.csv",
                                      "groundtruth.tum", "provenance.yaml"});
  files.Write(data, size);
  dpba::fuzz::ExpectOnlyInputError([&] {
    dpba::MapReadOptions options;
    options.check_images = false;
    const dpba::Map map = dpba::ReadMap(files.directory(), options);
    dpba::ComputeMapStats(map);
  });
  return 0;
}
