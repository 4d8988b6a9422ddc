// Peak memory and time of ReadMap on one map, against the loaded map's own
// size: the capacity of its vectors plus the heap of its strings. The ratio
// (peak RSS - RSS before reading) / map size is what reading costs beyond
// the result. The map's id index (private hash tables) is not in that size;
// it is measured apart, as the heap that rebuilding it allocates.
//
// Usage: dpba_bench_map_read --map DIR [--check-images]
#include <malloc.h>

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "common/map/map.h"
#include "common/map/map_io.h"
#include "common/util/cli.h"
#include "common/util/memory.h"

namespace dpba {
namespace {

// Heap bytes of `text` beyond the std::string itself (none when it fits the
// small-string buffer).
size_t StringHeapBytes(const std::string& text) {
  return text.capacity() > std::string().capacity() ? text.capacity() + 1 : 0;
}

template <typename T>
size_t VectorBytes(const std::vector<T>& vector) {
  return vector.capacity() * sizeof(T);
}

// Bytes allocated with malloc and not freed, its bookkeeping included
// (glibc). Unlike the RSS, it does not depend on how much freed memory the
// heap holds.
size_t HeapBytesInUse() {
  const struct mallinfo2 info = mallinfo2();
  return info.uordblks + info.hblkhd;
}

size_t MapBytes(const Map& map) {
  size_t bytes = sizeof(Map) + StringHeapBytes(map.directory) +
                 VectorBytes(map.frames) + VectorBytes(map.points) +
                 VectorBytes(map.observations) + VectorBytes(map.loops) +
                 VectorBytes(map.groundtruth);
  for (const Frame& frame : map.frames) bytes += StringHeapBytes(frame.image);
  return bytes;
}

// The heap that the id index of `map` takes, rebuilt on its frames and
// points once the rest of `map` is freed (so as not to raise the peak RSS).
size_t IndexBytes(Map map) {
  Map indexed;
  indexed.frames = std::move(map.frames);
  indexed.points = std::move(map.points);
  map = Map();
  const size_t heap_without_index = HeapBytesInUse();
  indexed.RebuildIndex();
  return HeapBytesInUse() - heap_without_index;
}

int Main(int argc, char** argv) {
  CLI::App app("Peak RSS and time of reading a map, against the map's size",
               "dpba_bench_map_read");
  std::string map_directory;
  MapReadOptions read_options;
  read_options.check_images = false;
  app.add_option("--map", map_directory, "map directory to read")->required();
  app.add_flag("--check-images", read_options.check_images,
               "also open every image, as ReadMap does by default");
  if (const std::optional<int> exit_code = ParseCommandLine(&app, argc, argv)) {
    return *exit_code;
  }
  return RunProgram(app.get_name(), [&] {
    const int64_t rss_before = CurrentRssBytes();
    const auto start = std::chrono::steady_clock::now();
    Map map = ReadMap(map_directory, read_options);
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
            .count();
    const int64_t peak_rss = PeakRssBytes();
    const size_t map_bytes = MapBytes(map);
    std::printf("map: %s\n", map_directory.c_str());
    std::printf("frames: %zu\n", map.frames.size());
    std::printf("points: %zu\n", map.points.size());
    std::printf("observations: %zu\n", map.observations.size());
    std::printf("map_bytes: %zu\n", map_bytes);
    std::printf("rss_before_bytes: %lld\n", static_cast<long long>(rss_before));
    std::printf("peak_rss_bytes: %lld\n", static_cast<long long>(peak_rss));
    std::printf("peak_over_map: %.3f\n",
                static_cast<double>(peak_rss - rss_before) / map_bytes);
    std::printf("read_seconds: %.3f\n", seconds);

    const size_t index_bytes = IndexBytes(std::move(map));
    std::printf("index_bytes: %zu\n", index_bytes);
    std::printf(
        "peak_over_map_and_index: %.3f\n",
        static_cast<double>(peak_rss - rss_before) / (map_bytes + index_bytes));
    return kExitSuccess;
  });
}

}  // namespace
}  // namespace dpba

int main(int argc, char** argv) { return dpba::Main(argc, argv); }
