// Grayscale image with interpolation of intensity and gradient together
// (the idea of DSO's getInterpolatedElement33). Intensities are
// grey levels in 0..255. The images are a large part of a problem's memory,
// so only the source pixels are stored, at their own depth (1 byte per
// pixel for 8-bit images, 2 for 16-bit ones; a float image with gradients
// would take 12); Interpolate reads the 2x2 or 4x4 neighbourhood it needs
// on the fly and converts to grey levels at the end.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace cv {
class Mat;
}

namespace dpba {

// How Image::Interpolate reads between pixels (photometric.interpolation,
// docs/design.md "Residual").
enum class ImageInterpolation {
  // DSO's: bilinear intensity, and as its gradient the bilinear
  // interpolation of the pixels' central differences, which is not the
  // intensity's derivative.
  kDso,
  // Bilinear intensity and its derivative (piecewise linear across a cell).
  kBilinear,
  // Catmull-Rom bicubic intensity (Ceres' BiCubicInterpolator: a cubic
  // Hermite spline through the pixels with central differences as their
  // slopes) and its derivative, continuous across cells.
  kBicubic,
};
// "dso" | "bilinear" | "bicubic"; FromString is false on unknown.
std::string ToString(ImageInterpolation interpolation);
bool FromString(const std::string& name, ImageInterpolation* interpolation);

class Image {
 public:
  Image() = default;
  // From an 8-bit (CV_8U: 0..255) or 16-bit (CV_16U: scaled by 255/65535)
  // single-channel image; colour (CV_8UC3, BGR) is converted to grey.
  explicit Image(const cv::Mat& grey_or_colour);

  int width() const { return width_; }
  int height() const { return height_; }
  bool empty() const { return width_ == 0; }

  // Pixel intensity at integer coordinates (no bounds check beyond assert).
  float Intensity(int x, int y) const;

  // True when (u, v) is at least `margin` pixels inside the area where
  // Interpolate is defined (1 <= u <= width-2, likewise v, shrunk by margin).
  bool InBounds(double u, double v, double margin) const {
    return u >= 1.0 + margin && v >= 1.0 + margin && u <= width_ - 2 - margin &&
           v <= height_ - 2 - margin;
  }

  // (I, dI/du, dI/dv) at (u, v) by `interpolation`. The central
  // differences are one-sided on the border rows and columns and zero along
  // a dimension of size 1; an image narrower or lower than 4 px is read
  // bilinearly in every mode but kDso. Requires InBounds(u, v, 0).
  Eigen::Vector3f Interpolate(double u, double v,
                              ImageInterpolation interpolation) const;

  // Interpolate(u, v, interpolation)[0] (the same cell and arithmetic, so
  // bit for bit) without the gradient, for residual-only evaluations.
  // Requires InBounds(u, v, 0).
  float InterpolateIntensity(double u, double v,
                             ImageInterpolation interpolation) const;

  // Asks the memory system for the pixels Interpolate reads at points within
  // `radius` px of (u, v) (any u, v; those outside the image are clamped to
  // it), without waiting for them: a hint that changes no result. Called
  // some work ahead of the reads, it overlaps their cache misses with that
  // work.
  void Prefetch(double u, double v, int radius) const;

  // The image at half the resolution, for a coarse-to-fine pyramid: pixel
  // (x, y) is the mean grey level of pixels 2x..2x+1, 2y..2y+1 (an odd last
  // row or column is dropped), kept as 16-bit (1/257 grey level), so pixel
  // centres map as u_half = (u + 0.5) / 2 - 0.5.
  Image HalfResolution() const;

  // Bytes held by the pixel data (for memory reports).
  size_t NumBytes() const;

 private:
  int width_ = 0;
  int height_ = 0;
  // Source pixel (x, y) in its own units.
  float Raw(int x, int y) const;
  // (I, dI/dx, dI/dy) of pixel (x, y) in source units, with the border rule
  // of Interpolate.
  Eigen::Vector3f RawPixelWithGradient(int x, int y) const;
  template <typename Pixel>
  Eigen::Vector3f RawInterpolate(const Pixel* pixels, double u, double v,
                                 ImageInterpolation interpolation) const;
  template <typename Pixel>
  float RawInterpolateIntensity(const Pixel* pixels, double u, double v,
                                ImageInterpolation interpolation) const;

  // Row-major pixels of an 8-bit or of a 16-bit source (the other is empty).
  std::vector<uint8_t> pixels8_;
  std::vector<uint16_t> pixels16_;
  float grey_per_unit_ = 1.0f;  // 1 for 8-bit, 255 / 65535 for 16-bit
};

// Decodes an encoded image file (PNG etc.; 8/16-bit grey or colour) with
// OpenCV. Throws InputError naming `name` when it does not decode.
Image DecodeImage(const std::string& bytes, const std::string& name);

// Every image at half resolution (Image::HalfResolution), one pyramid level
// coarser; an empty image stays empty.
std::vector<Image> HalfResolution(const std::vector<Image>& images);

// Pointers to images[k], null where images[k] is empty (the form the
// photometric problem takes its images in).
std::vector<const Image*> ImagePointers(const std::vector<Image>& images);

// Reads and decodes an image file. Throws InputError naming the path when it
// is missing or unreadable.
Image LoadImage(const std::string& path);

}  // namespace dpba
