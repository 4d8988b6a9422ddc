#include "common/geometry/point_selection.h"

#include <algorithm>
#include <cmath>
#include <random>

#include <opencv2/core.hpp>

#include "common/geometry/random.h"
#include "common/util/options.h"

namespace dpba {
namespace {

// Block-size adaptation rounds, and the accepted surplus over num_points.
constexpr int kMaxBlockRounds = 8;
constexpr double kAcceptedSurplus = 1.25;

}  // namespace

bool PointSelectionOptions::Check(std::string* why) const {
  return CheckField(num_points > 0, "num_points", "> 0", num_points, why) &&
         CheckField(border >= 3, "border",
                    ">= 3 (pattern radius 2 plus the gradient)", border, why) &&
         CheckField(region_size >= 4, "region_size", ">= 4", region_size,
                    why) &&
         CheckField(gradient_offset >= 0.0, "gradient_offset", ">= 0",
                    gradient_offset, why);
}

std::vector<Eigen::Vector2i> SelectPoints(const cv::Mat& image,
                                          const cv::Mat& valid,
                                          const PointSelectionOptions& options,
                                          uint64_t random_seed) {
  CV_Assert(image.type() == CV_8UC1);
  CV_Assert(valid.empty() ||
            (valid.type() == CV_8UC1 && valid.size() == image.size()));
  const int w = image.cols;
  const int h = image.rows;
  const int border = options.border;
  if (w <= 2 * border || h <= 2 * border) return {};

  // Gradient magnitude by central differences.
  std::vector<float> gradient(static_cast<size_t>(w) * h, 0.0f);
  for (int y = 1; y < h - 1; ++y) {
    const uint8_t* row = image.ptr<uint8_t>(y);
    const uint8_t* up = image.ptr<uint8_t>(y - 1);
    const uint8_t* down = image.ptr<uint8_t>(y + 1);
    for (int x = 1; x < w - 1; ++x) {
      const float dx = 0.5f * (static_cast<float>(row[x + 1]) - row[x - 1]);
      const float dy = 0.5f * (static_cast<float>(down[x]) - up[x]);
      gradient[static_cast<size_t>(y) * w + x] = std::sqrt(dx * dx + dy * dy);
    }
  }

  // Adaptive threshold: region medians, smoothed over 3x3 regions.
  const int region = options.region_size;
  const int nrx = (w + region - 1) / region;
  const int nry = (h + region - 1) / region;
  std::vector<float> median(static_cast<size_t>(nrx) * nry, 0.0f);
  std::vector<float> values;
  for (int ry = 0; ry < nry; ++ry) {
    for (int rx = 0; rx < nrx; ++rx) {
      values.clear();
      for (int y = std::max(1, ry * region);
           y < std::min(h - 1, (ry + 1) * region); ++y) {
        for (int x = std::max(1, rx * region);
             x < std::min(w - 1, (rx + 1) * region); ++x) {
          values.push_back(gradient[static_cast<size_t>(y) * w + x]);
        }
      }
      if (values.empty()) continue;
      std::nth_element(values.begin(), values.begin() + values.size() / 2,
                       values.end());
      median[static_cast<size_t>(ry) * nrx + rx] = values[values.size() / 2];
    }
  }
  std::vector<float> threshold(median.size(), 0.0f);
  for (int ry = 0; ry < nry; ++ry) {
    for (int rx = 0; rx < nrx; ++rx) {
      double sum = 0.0;
      int count = 0;
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) {
          const int qx = rx + dx;
          const int qy = ry + dy;
          if (qx < 0 || qy < 0 || qx >= nrx || qy >= nry) continue;
          sum += median[static_cast<size_t>(qy) * nrx + qx];
          ++count;
        }
      }
      threshold[static_cast<size_t>(ry) * nrx + rx] =
          static_cast<float>(sum / count + options.gradient_offset);
    }
  }

  const auto select = [&](int block) {
    std::vector<Eigen::Vector2i> points;
    for (int by = border; by <= h - 1 - border; by += block) {
      for (int bx = border; bx <= w - 1 - border; bx += block) {
        float best = 0.0f;
        Eigen::Vector2i best_pixel(-1, -1);
        for (int y = by; y < std::min(by + block, h - border); ++y) {
          for (int x = bx; x < std::min(bx + block, w - border); ++x) {
            if (!valid.empty() && valid.at<uint8_t>(y, x) == 0) continue;
            const float g = gradient[static_cast<size_t>(y) * w + x];
            const float t =
                threshold[static_cast<size_t>(y / region) * nrx + x / region];
            if (g > t && g > best) {
              best = g;
              best_pixel = Eigen::Vector2i(x, y);
            }
          }
        }
        if (best_pixel.x() >= 0) points.push_back(best_pixel);
      }
    }
    return points;
  };

  // Adapt the block size to the number of points.
  const int wanted = options.num_points;
  const double area = static_cast<double>(w - 2 * border) * (h - 2 * border);
  int block =
      std::max(1, static_cast<int>(std::lround(std::sqrt(area / wanted))));
  std::vector<Eigen::Vector2i> best;
  bool best_enough = false;
  for (int round = 0; round < kMaxBlockRounds; ++round) {
    std::vector<Eigen::Vector2i> points = select(block);
    const int n = static_cast<int>(points.size());
    const bool enough = n >= wanted;
    if ((enough && (!best_enough || n < static_cast<int>(best.size()))) ||
        (!enough && !best_enough && n > static_cast<int>(best.size()))) {
      best = std::move(points);
      best_enough = enough;
    }
    if (enough && n <= kAcceptedSurplus * wanted) break;
    if (!enough && block == 1) break;
    int next = static_cast<int>(std::lround(
        block * std::sqrt(static_cast<double>(std::max(n, 1)) / wanted)));
    if (next == block) next = enough ? block + 1 : block - 1;
    block = std::max(1, next);
  }

  // Drop a surplus at random (partial Fisher-Yates), then sort.
  if (static_cast<int>(best.size()) > wanted) {
    std::mt19937_64 engine(random_seed);
    for (int i = 0; i < wanted; ++i) {
      const size_t remaining = best.size() - i;
      const size_t j =
          i + static_cast<size_t>(ToUnit(engine()) * remaining) % remaining;
      std::swap(best[i], best[j]);
    }
    best.resize(wanted);
  }
  std::sort(best.begin(), best.end(),
            [](const Eigen::Vector2i& a, const Eigen::Vector2i& b) {
              return a.y() != b.y() ? a.y() < b.y() : a.x() < b.x();
            });
  return best;
}

}  // namespace dpba
