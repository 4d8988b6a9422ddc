// A map's points and observations moved to a file while a long stage needs
// only its frames (the dpba master's outer loop, docs/design.md "Master
// memory"), and read back when it ends.
#pragma once

#include <cstddef>
#include <string>

#include "common/map/map.h"

namespace dpba {

class SpilledMapStructure {
 public:
  // Writes map->points and map->observations to a new file next to
  // `path_prefix` (FreshSiblingPath), then frees them and rebuilds the
  // map's index, which from then on knows the frames only. Throws
  // InputError naming the file when it cannot be written; the map is then
  // unchanged.
  SpilledMapStructure(Map* map, const std::string& path_prefix);
  // Removes the file when Restore() did not.
  ~SpilledMapStructure();
  SpilledMapStructure(const SpilledMapStructure&) = delete;
  SpilledMapStructure& operator=(const SpilledMapStructure&) = delete;

  // Reads the points and observations back into the map, rebuilds its index
  // and removes the file. Throws InputError naming the file when it cannot
  // be read or is not the one written (its header, its length).
  void Restore();

  const std::string& path() const { return path_; }
  size_t bytes() const { return bytes_; }

 private:
  Map* map_;
  std::string path_;
  size_t num_points_ = 0;
  size_t num_observations_ = 0;
  size_t bytes_ = 0;
  bool restored_ = false;
};

}  // namespace dpba
