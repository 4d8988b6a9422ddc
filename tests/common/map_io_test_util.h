// Files and images for the map reader and writer tests.
#pragma once

#include <filesystem>
#include <fstream>
#include <iterator>
#include <set>
#include <string>

#include <opencv2/core.hpp>

namespace dpba {
namespace map_io_test {

namespace fs = std::filesystem;

constexpr int kWidth = 64;
constexpr int kHeight = 48;

inline std::string ReadText(const fs::path& path) {
  std::ifstream file(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(file), {});
}

inline void WriteText(const fs::path& path, const std::string& text) {
  fs::create_directories(path.parent_path());
  std::ofstream(path, std::ios::binary) << text;
}

inline std::set<std::string> Entries(const fs::path& directory) {
  std::set<std::string> names;
  for (const auto& entry : fs::directory_iterator(directory)) {
    names.insert(entry.path().filename().string());
  }
  return names;
}

inline cv::Mat PatternImage(int seed, int type = CV_8UC1, int width = kWidth,
                            int height = kHeight) {
  cv::Mat image(height, width, type);
  cv::randu(image, cv::Scalar::all(0), cv::Scalar::all(200 + seed));
  return image;
}

}  // namespace map_io_test
}  // namespace dpba
