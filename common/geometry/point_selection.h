// DSO-style selection of candidate points in a keyframe image: the image is
// cut into square blocks and each block yields its pixel of largest
// gradient magnitude, provided it exceeds an adaptive threshold (the median
// gradient of its region plus an offset, smoothed over neighbouring regions,
// as in DSO's PixelSelector). The block size is adapted until about the
// requested number of points is found; a surplus is dropped at random.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace cv {
class Mat;
}

namespace dpba {

struct PointSelectionOptions {
  int num_points = 400;  // points per keyframe at most, > 0
  // Pixels from the image border to a selected pixel, >= 3 so that the
  // 8-pixel pattern (radius 2) and its gradients stay inside the image.
  int border = 4;
  int region_size = 32;  // px, side of the adaptive threshold regions, >= 4
  double gradient_offset = 7.0;  // grey levels added to the region median

  template <class Visitor>
  void VisitFields(Visitor& v) {
    v("num_points", &num_points, "points per keyframe at most, > 0");
    v("border", &border,
      "px from the image border to a selected pixel, >= 3 (pattern radius 2)");
    v("region_size", &region_size,
      "px, side of the regions of the adaptive gradient threshold, >= 4");
    v("gradient_offset", &gradient_offset,
      "grey levels added to the region's median gradient, >= 0");
  }
  bool Check(std::string* why) const;
};

// Selected pixels (x, y) of an 8-bit single-channel image, sorted by row
// then column. Pixels where `valid` (same size, CV_8U, may be empty) is 0
// are skipped. `random_seed` drives the removal of a surplus.
std::vector<Eigen::Vector2i> SelectPoints(const cv::Mat& image,
                                          const cv::Mat& valid,
                                          const PointSelectionOptions& options,
                                          uint64_t random_seed);

}  // namespace dpba
