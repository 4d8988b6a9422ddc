#include "common/geometry/image.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <stdexcept>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "common/util/enum_names.h"
#include "common/util/error.h"
#include "common/util/file_util.h"

namespace dpba {
namespace {

bool IsSupportedType(const cv::Mat& mat, std::string* why) {
  if (mat.depth() != CV_8U && mat.depth() != CV_16U) {
    *why = "unsupported pixel depth (need 8-bit or 16-bit unsigned)";
    return false;
  }
  if (mat.channels() != 1 && mat.channels() != 3 && mat.channels() != 4) {
    *why = "unsupported channel count " + std::to_string(mat.channels()) +
           " (need 1, 3 or 4)";
    return false;
  }
  return true;
}

// The pixels of a single-channel `grey` (any row stride) into `pixels`,
// row-major without padding.
template <typename Pixel>
void CopyRowMajor(const cv::Mat& grey, std::vector<Pixel>* pixels) {
  pixels->resize(static_cast<size_t>(grey.cols) * grey.rows);
  grey.copyTo(cv::Mat(grey.rows, grey.cols, grey.type(), pixels->data()));
}

// The cubic Hermite spline with Catmull-Rom slopes between p0 (t = 0) and
// p1 (t = 1) of the samples pm, p0, p1, p2, as coefficients of 1, t, t², t³
// (exact for integer grey levels, so that the slopes lose nothing to
// cancellation, as a sum of weighted samples would).
struct CatmullRom {
  CatmullRom(float pm, float p0, float p1, float p2)
      : c0(p0),
        c1(0.5f * (p1 - pm)),
        c2(pm - 2.5f * p0 + 2.f * p1 - 0.5f * p2),
        c3(0.5f * (p2 - pm) + 1.5f * (p0 - p1)) {}
  float Value(float t) const { return c0 + t * (c1 + t * (c2 + t * c3)); }
  float Slope(float t) const { return c1 + t * (2.f * c2 + 3.f * t * c3); }
  float c0, c1, c2, c3;
};

// (I, dI/du, dI/dv) of the bicubic interpolant in the cell whose top-left
// pixel is p, a row being w pixels (rows y-1..y+2, columns x-1..x+2); the
// slopes are left zero unless with_gradient.
template <typename Pixel>
Eigen::Vector3f Bicubic(const Pixel* p, int w, float du, float dv,
                        bool with_gradient) {
  float row_value[4], row_slope_u[4] = {};
  for (int r = 0; r < 4; ++r) {
    const Pixel* q = p + (r - 1) * w;
    const CatmullRom row(q[-1], q[0], q[1], q[2]);
    row_value[r] = row.Value(du);
    if (with_gradient) row_slope_u[r] = row.Slope(du);
  }
  const CatmullRom along_v(row_value[0], row_value[1], row_value[2],
                           row_value[3]);
  if (!with_gradient) return Eigen::Vector3f(along_v.Value(dv), 0.f, 0.f);
  const CatmullRom slope_u_along_v(row_slope_u[0], row_slope_u[1],
                                   row_slope_u[2], row_slope_u[3]);
  return Eigen::Vector3f(along_v.Value(dv), slope_u_along_v.Value(dv),
                         along_v.Slope(dv));
}

// (I, dI/du, dI/dv) of the bilinear interpolant between the corners i00
// (top-left), i10, i01 and i11.
Eigen::Vector3f Bilinear(float i00, float i10, float i01, float i11, float du,
                         float dv) {
  return Eigen::Vector3f((1.f - dv) * ((1.f - du) * i00 + du * i10) +
                             dv * ((1.f - du) * i01 + du * i11),
                         (1.f - dv) * (i10 - i00) + dv * (i11 - i01),
                         (1.f - du) * (i01 - i00) + du * (i11 - i10));
}

}  // namespace

Image::Image(const cv::Mat& grey_or_colour) {
  if (grey_or_colour.empty()) return;
  std::string why;
  if (!IsSupportedType(grey_or_colour, &why)) throw std::invalid_argument(why);
  cv::Mat grey;
  if (grey_or_colour.channels() == 3) {
    cv::cvtColor(grey_or_colour, grey, cv::COLOR_BGR2GRAY);
  } else if (grey_or_colour.channels() == 4) {
    cv::cvtColor(grey_or_colour, grey, cv::COLOR_BGRA2GRAY);
  } else {
    grey = grey_or_colour;
  }
  width_ = grey.cols;
  height_ = grey.rows;
  if (grey.depth() == CV_8U) {
    CopyRowMajor(grey, &pixels8_);
  } else {
    grey_per_unit_ = 255.0f / 65535.0f;
    CopyRowMajor(grey, &pixels16_);
  }
}

float Image::Raw(int x, int y) const {
  assert(x >= 0 && x < width_ && y >= 0 && y < height_);
  const size_t index = static_cast<size_t>(y) * width_ + x;
  return pixels8_.empty() ? pixels16_[index] : pixels8_[index];
}

float Image::Intensity(int x, int y) const {
  return grey_per_unit_ * Raw(x, y);
}

Eigen::Vector3f Image::RawPixelWithGradient(int x, int y) const {
  // Central differences inside; one-sided differences on the border rows and
  // columns (zero along a dimension of size 1).
  const int x0 = std::max(x - 1, 0);
  const int x1 = std::min(x + 1, width_ - 1);
  const int y0 = std::max(y - 1, 0);
  const int y1 = std::min(y + 1, height_ - 1);
  return Eigen::Vector3f(Raw(x, y),
                         x1 > x0 ? (Raw(x1, y) - Raw(x0, y)) / (x1 - x0) : 0.f,
                         y1 > y0 ? (Raw(x, y1) - Raw(x, y0)) / (y1 - y0) : 0.f);
}

std::string ToString(ImageInterpolation interpolation) {
  switch (interpolation) {
    case ImageInterpolation::kDso:
      return "dso";
    case ImageInterpolation::kBilinear:
      return "bilinear";
    case ImageInterpolation::kBicubic:
      return "bicubic";
  }
  return "unknown";
}

bool FromString(const std::string& name, ImageInterpolation* interpolation) {
  return EnumFromName(name,
                      {ImageInterpolation::kDso, ImageInterpolation::kBilinear,
                       ImageInterpolation::kBicubic},
                      interpolation);
}

template <typename Pixel>
Eigen::Vector3f Image::RawInterpolate(const Pixel* pixels, double u, double v,
                                      ImageInterpolation interpolation) const {
  if (width_ < 4 || height_ < 4) {
    const int x = static_cast<int>(u);
    const int y = static_cast<int>(v);
    const float du = static_cast<float>(u - x);
    const float dv = static_cast<float>(v - y);
    // At u = width-2 (v = height-2) the far column (row) has weight 0.
    const int x1 = std::min(x + 1, width_ - 1);
    const int y1 = std::min(y + 1, height_ - 1);
    if (interpolation != ImageInterpolation::kDso) {
      return Bilinear(Raw(x, y), Raw(x1, y), Raw(x, y1), Raw(x1, y1), du, dv);
    }
    return (1.f - dv) * ((1.f - du) * RawPixelWithGradient(x, y) +
                         du * RawPixelWithGradient(x1, y)) +
           dv * ((1.f - du) * RawPixelWithGradient(x, y1) +
                 du * RawPixelWithGradient(x1, y1));
  }
  // At u = width-2 the cell [width-3, width-2] with du = 1 gives the same
  // value as [width-2, width-1] with du = 0, and keeps all four corners off
  // the border, where the central differences and the bicubic's outer
  // samples apply (likewise v).
  const int x = std::min(static_cast<int>(u), width_ - 3);
  const int y = std::min(static_cast<int>(v), height_ - 3);
  const float du = static_cast<float>(u - x);
  const float dv = static_cast<float>(v - y);
  const int w = width_;
  const Pixel* p = &pixels[static_cast<size_t>(y) * w + x];
  switch (interpolation) {
    case ImageInterpolation::kBilinear:
      return Bilinear(p[0], p[1], p[w], p[w + 1], du, dv);
    case ImageInterpolation::kBicubic:
      return Bicubic(p, w, du, dv, true);
    case ImageInterpolation::kDso:
      break;
  }
  const auto corner = [w](const Pixel* q) {
    return Eigen::Vector3f(q[0], (float(q[1]) - float(q[-1])) / 2.f,
                           (float(q[w]) - float(q[-w])) / 2.f);
  };
  return (1.f - dv) * ((1.f - du) * corner(p) + du * corner(p + 1)) +
         dv * ((1.f - du) * corner(p + w) + du * corner(p + w + 1));
}

template <typename Pixel>
float Image::RawInterpolateIntensity(const Pixel* pixels, double u, double v,
                                     ImageInterpolation interpolation) const {
  // The cell of RawInterpolate: x + 1 <= width-1 and y + 1 <= height-1 in
  // both of its branches.
  const bool small = width_ < 4 || height_ < 4;
  const int x =
      small ? static_cast<int>(u) : std::min(static_cast<int>(u), width_ - 3);
  const int y =
      small ? static_cast<int>(v) : std::min(static_cast<int>(v), height_ - 3);
  const float du = static_cast<float>(u - x);
  const float dv = static_cast<float>(v - y);
  const int w = width_;
  const Pixel* p = &pixels[static_cast<size_t>(y) * w + x];
  if (!small && interpolation == ImageInterpolation::kBicubic) {
    return Bicubic(p, w, du, dv, false)[0];
  }
  return (1.f - dv) * ((1.f - du) * float(p[0]) + du * float(p[1])) +
         dv * ((1.f - du) * float(p[w]) + du * float(p[w + 1]));
}

Eigen::Vector3f Image::Interpolate(double u, double v,
                                   ImageInterpolation interpolation) const {
  assert(InBounds(u, v, 0.0));
  return grey_per_unit_ *
         (pixels8_.empty()
              ? RawInterpolate(pixels16_.data(), u, v, interpolation)
              : RawInterpolate(pixels8_.data(), u, v, interpolation));
}

float Image::InterpolateIntensity(double u, double v,
                                  ImageInterpolation interpolation) const {
  assert(InBounds(u, v, 0.0));
  return grey_per_unit_ *
         (pixels8_.empty()
              ? RawInterpolateIntensity(pixels16_.data(), u, v, interpolation)
              : RawInterpolateIntensity(pixels8_.data(), u, v, interpolation));
}

void Image::Prefetch(double u, double v, int radius) const {
  if (!(std::isfinite(u) && std::isfinite(v)) || empty()) return;
  // Interpolate's cell and its central differences reach 1 px before the
  // cell and 2 px after its corner.
  const auto clamp = [](double x, int size) {
    return static_cast<int>(std::clamp(x, 0.0, size - 1.0));
  };
  const int x_first = clamp(std::floor(u) - radius - 1, width_);
  const int x_last = clamp(std::floor(u) + radius + 2, width_);
  const int y_first = clamp(std::floor(v) - radius - 1, height_);
  const int y_last = clamp(std::floor(v) + radius + 2, height_);
  const auto prefetch_rows = [&](const auto* pixels) {
    for (int y = y_first; y <= y_last; ++y) {
      const auto* row = pixels + static_cast<size_t>(y) * width_;
      __builtin_prefetch(row + x_first);
      __builtin_prefetch(row + x_last);
    }
  };
  if (pixels8_.empty()) {
    prefetch_rows(pixels16_.data());
  } else {
    prefetch_rows(pixels8_.data());
  }
}

Image Image::HalfResolution() const {
  cv::Mat half(height_ / 2, width_ / 2, CV_16UC1);
  constexpr float kUnitsPerGrey = 65535.0f / 255.0f;
  for (int y = 0; y < half.rows; ++y) {
    for (int x = 0; x < half.cols; ++x) {
      const float mean =
          0.25f *
          (Intensity(2 * x, 2 * y) + Intensity(2 * x + 1, 2 * y) +
           Intensity(2 * x, 2 * y + 1) + Intensity(2 * x + 1, 2 * y + 1));
      half.at<uint16_t>(y, x) =
          static_cast<uint16_t>(std::lround(mean * kUnitsPerGrey));
    }
  }
  return Image(half);
}

std::vector<Image> HalfResolution(const std::vector<Image>& images) {
  std::vector<Image> half(images.size());
  for (size_t k = 0; k < images.size(); ++k) {
    if (!images[k].empty()) half[k] = images[k].HalfResolution();
  }
  return half;
}

std::vector<const Image*> ImagePointers(const std::vector<Image>& images) {
  std::vector<const Image*> pointers(images.size(), nullptr);
  for (size_t k = 0; k < images.size(); ++k) {
    if (!images[k].empty()) pointers[k] = &images[k];
  }
  return pointers;
}

size_t Image::NumBytes() const {
  return pixels8_.size() * sizeof(uint8_t) +
         pixels16_.size() * sizeof(uint16_t);
}

Image DecodeImage(const std::string& bytes, const std::string& name) {
  cv::Mat mat;
  if (!bytes.empty()) {
    const cv::Mat encoded(1, static_cast<int>(bytes.size()), CV_8U,
                          const_cast<char*>(bytes.data()));
    mat = cv::imdecode(encoded, cv::IMREAD_UNCHANGED);
  }
  if (mat.empty()) ThrowInputError(name, 0, "", "cannot decode the image");
  std::string why;
  if (!IsSupportedType(mat, &why)) ThrowInputError(name, 0, "", why);
  return Image(mat);
}

Image LoadImage(const std::string& path) {
  return DecodeImage(ReadFileBytes(path), path);
}

}  // namespace dpba
