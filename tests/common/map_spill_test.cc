// SpilledMapStructure: the points and observations leave the map for a file
// and come back bit for bit; a file that is not the one written is an error
// naming it.
#include "common/map/map_spill.h"

#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "common/util/error.h"
#include "tests/support/temp_dir.h"

namespace dpba {
namespace {

namespace fs = std::filesystem;
using test_support::ScopedTempDir;

// More points and observations than one chunk of the file's columns, with
// values that print inexactly and extremes of their types.
Map MakeMap() {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> uniform(0.0, 640.0);
  Map map;
  for (FrameId id = 0; id < 12; ++id) {
    map.frames.push_back({10 * id, 0.5 * id, "f.png", SE3(), 0.0, 0.0});
  }
  for (PointId q = 0; q < 70001; ++q) {
    map.points.push_back({3 * q + 1, 10 * (q % 12),
                          Vec2(uniform(rng), uniform(rng) / 3.0),
                          1.0 / (1.0 + uniform(rng))});
  }
  map.points.back().uv_host = Vec2(std::numeric_limits<double>::denorm_min(),
                                   std::numeric_limits<double>::max());
  map.points.back().id = std::numeric_limits<PointId>::max();
  for (size_t n = 0; n < 140003; ++n) {
    map.observations.push_back(
        {map.points[n % 70001].id, static_cast<FrameId>(10 * ((n + 5) % 12))});
  }
  map.RebuildIndex();
  return map;
}

bool SameBits(double x, double y) {
  return std::memcmp(&x, &y, sizeof(double)) == 0;
}

void ExpectSameStructure(const Map& expected, const Map& actual) {
  ASSERT_EQ(expected.points.size(), actual.points.size());
  for (size_t q = 0; q < expected.points.size(); ++q) {
    const Point& e = expected.points[q];
    const Point& a = actual.points[q];
    ASSERT_EQ(e.id, a.id) << q;
    ASSERT_EQ(e.host, a.host) << q;
    ASSERT_TRUE(SameBits(e.uv_host.x(), a.uv_host.x())) << q;
    ASSERT_TRUE(SameBits(e.uv_host.y(), a.uv_host.y())) << q;
    ASSERT_TRUE(SameBits(e.inv_dist_host, a.inv_dist_host)) << q;
  }
  ASSERT_EQ(expected.observations.size(), actual.observations.size());
  for (size_t n = 0; n < expected.observations.size(); ++n) {
    ASSERT_EQ(expected.observations[n].point, actual.observations[n].point);
    ASSERT_EQ(expected.observations[n].target, actual.observations[n].target);
  }
}

TEST(SpilledMapStructure, LeavesTheFramesAndRestoresTheRestBitForBit) {
  const ScopedTempDir dir("dpba_map_spill_test");
  const Map original = MakeMap();
  Map map = original;
  SpilledMapStructure spilled(&map, dir.File("structure"));
  EXPECT_TRUE(map.points.empty());
  EXPECT_TRUE(map.observations.empty());
  EXPECT_EQ(map.points.capacity(), 0u);
  EXPECT_EQ(map.observations.capacity(), 0u);
  ASSERT_EQ(map.frames.size(), original.frames.size());
  EXPECT_EQ(map.FrameById(110).timestamp, 5.5);  // the index knows the frames
  EXPECT_EQ(map.PointIndex(1), -1);              // and no point
  ASSERT_TRUE(fs::is_regular_file(spilled.path()));
  EXPECT_EQ(fs::file_size(spilled.path()), spilled.bytes());
  EXPECT_EQ(spilled.bytes(), 24u + 8u * (5 * 70001 + 2 * 140003));

  spilled.Restore();
  ExpectSameStructure(original, map);
  EXPECT_EQ(map.PointIndex(original.points[7].id), 7);
  EXPECT_FALSE(fs::exists(spilled.path()));
}

TEST(SpilledMapStructure, RemovesItsFileWhenNotRestored) {
  const ScopedTempDir dir("dpba_map_spill_test");
  Map map = MakeMap();
  std::string path;
  {
    SpilledMapStructure spilled(&map, dir.File("structure"));
    path = spilled.path();
    ASSERT_TRUE(fs::exists(path));
  }
  EXPECT_FALSE(fs::exists(path));
}

TEST(SpilledMapStructure, AnEmptyMapRoundTrips) {
  const ScopedTempDir dir("dpba_map_spill_test");
  Map map;
  map.RebuildIndex();
  SpilledMapStructure spilled(&map, dir.File("structure"));
  spilled.Restore();
  EXPECT_TRUE(map.points.empty());
  EXPECT_TRUE(map.observations.empty());
}

TEST(SpilledMapStructure, AFileThatCannotBeWrittenLeavesTheMapAsItWas) {
  const ScopedTempDir dir("dpba_map_spill_test");
  const Map original = MakeMap();
  Map map = original;
  try {
    SpilledMapStructure spilled(&map, dir.File("no/such/folder/structure"));
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("no/such/folder/structure.spill"),
              std::string::npos)
        << e.what();
  }
  ExpectSameStructure(original, map);
}

// A spill file changed behind the master's back: shortened, lengthened,
// another header, gone.
TEST(SpilledMapStructure, AFileThatIsNotTheOneWrittenIsAnErrorNamingIt) {
  const ScopedTempDir dir("dpba_map_spill_test");
  const auto expect_error = [&](const auto& change, const std::string& what) {
    Map map = MakeMap();
    SpilledMapStructure spilled(&map, dir.File("structure"));
    change(spilled.path());
    try {
      spilled.Restore();
      FAIL() << "no error";
    } catch (const InputError& e) {
      const std::string message = e.what();
      EXPECT_NE(message.find(spilled.path()), std::string::npos) << message;
      EXPECT_NE(message.find(what), std::string::npos) << message;
    }
    EXPECT_TRUE(map.points.empty());
  };
  expect_error(
      [](const std::string& path) {
        fs::resize_file(path, fs::file_size(path) - 8);
      },
      "not as long");
  expect_error(
      [](const std::string& path) {
        std::ofstream(path, std::ios::binary | std::ios::app) << 'x';
      },
      "not as long");
  expect_error(
      [](const std::string& path) {
        std::fstream file(path,
                          std::ios::binary | std::ios::in | std::ios::out);
        file.seekp(8);
        const uint64_t points = 3;
        file.write(reinterpret_cast<const char*>(&points), sizeof(points));
      },
      "header");
  expect_error([](const std::string& path) { fs::remove(path); },
               "cannot open");
}

}  // namespace
}  // namespace dpba
