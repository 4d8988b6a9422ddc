#include "common/geometry/image.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <random>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "common/util/error.h"
#include "tests/support/temp_dir.h"

namespace dpba {
namespace {

using test_support::ScopedTempDir;

// Float interpolation of grey levels 0..255.
constexpr float kIntensityTol = 1e-4f;
// Gradients of exact ramps, in grey levels per pixel.
constexpr float kGradientTol = 1e-4f;

cv::Mat RandomImage8U(int width, int height, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> level(0, 255);
  cv::Mat mat(height, width, CV_8UC1);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) mat.at<uint8_t>(y, x) = level(rng);
  }
  return mat;
}

// I(x, y) = 2 x + 3 y + 1.
cv::Mat RampImage(int width, int height) {
  cv::Mat mat(height, width, CV_8UC1);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) mat.at<uint8_t>(y, x) = 2 * x + 3 * y + 1;
  }
  return mat;
}

constexpr char kTempPrefix[] = "dpba_image_test";

// `count` positions uniform in [1, u_max] x [1, v_max].
std::vector<std::pair<double, double>> RandomPositions(int count, double u_max,
                                                       double v_max,
                                                       unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u_dist(1.0, u_max);
  std::uniform_real_distribution<double> v_dist(1.0, v_max);
  std::vector<std::pair<double, double>> positions;
  for (int i = 0; i < count; ++i) {
    const double u = u_dist(rng);
    positions.emplace_back(u, v_dist(rng));
  }
  return positions;
}

TEST(Image, DefaultAndEmptyMatAreEmpty) {
  EXPECT_TRUE(Image().empty());
  const Image image{cv::Mat()};
  EXPECT_TRUE(image.empty());
  EXPECT_EQ(image.NumBytes(), 0u);
}

// Each pixel of the half-resolution image is the mean of its 2x2 block, to
// the 16-bit step; an odd last row and column are dropped.
TEST(Image, HalfResolutionAveragesBlocks) {
  cv::Mat mat(5, 7, CV_8UC1);
  for (int y = 0; y < mat.rows; ++y) {
    for (int x = 0; x < mat.cols; ++x) {
      mat.at<uint8_t>(y, x) = static_cast<uint8_t>(13 * x + 31 * y);
    }
  }
  const Image image(mat);
  const Image half = image.HalfResolution();
  ASSERT_EQ(half.width(), 3);
  ASSERT_EQ(half.height(), 2);
  for (int y = 0; y < half.height(); ++y) {
    for (int x = 0; x < half.width(); ++x) {
      const float mean = 0.25f * (image.Intensity(2 * x, 2 * y) +
                                  image.Intensity(2 * x + 1, 2 * y) +
                                  image.Intensity(2 * x, 2 * y + 1) +
                                  image.Intensity(2 * x + 1, 2 * y + 1));
      EXPECT_NEAR(half.Intensity(x, y), mean, 0.5f * 255.0f / 65535.0f);
    }
  }
}

TEST(Image, IntensityEqualsPixels) {
  const cv::Mat mat = RandomImage8U(23, 17, 1);
  const Image image(mat);
  ASSERT_EQ(image.width(), 23);
  ASSERT_EQ(image.height(), 17);
  for (int y = 0; y < 17; ++y) {
    for (int x = 0; x < 23; ++x) {
      EXPECT_EQ(image.Intensity(x, y), mat.at<uint8_t>(y, x));
    }
  }
}

constexpr ImageInterpolation kDso = ImageInterpolation::kDso;
constexpr ImageInterpolation kBilinear = ImageInterpolation::kBilinear;
constexpr ImageInterpolation kBicubic = ImageInterpolation::kBicubic;
constexpr ImageInterpolation kAllInterpolations[] = {kDso, kBilinear, kBicubic};

// DSO's gradient and the bicubic's slopes are the central differences at
// the pixels.
TEST(Image, InterpolateAtIntegerPositionsEqualsPixelAndCentralDifferences) {
  const cv::Mat mat = RandomImage8U(23, 17, 2);
  const Image image(mat);
  for (const ImageInterpolation interpolation : {kDso, kBicubic}) {
    SCOPED_TRACE(ToString(interpolation));
    for (int y = 1; y <= 15; ++y) {
      for (int x = 1; x <= 21; ++x) {
        const Eigen::Vector3f value = image.Interpolate(x, y, interpolation);
        EXPECT_NEAR(value[0], mat.at<uint8_t>(y, x), kIntensityTol);
        EXPECT_NEAR(
            value[1],
            0.5f * (mat.at<uint8_t>(y, x + 1) - mat.at<uint8_t>(y, x - 1)),
            kIntensityTol);
        EXPECT_NEAR(
            value[2],
            0.5f * (mat.at<uint8_t>(y + 1, x) - mat.at<uint8_t>(y - 1, x)),
            kIntensityTol);
      }
    }
  }
}

TEST(Image, InterpolateIsBilinearBetweenPixels) {
  const cv::Mat mat = RandomImage8U(23, 17, 3);
  const Image image(mat);
  for (const auto& [u, v] : RandomPositions(500, 21.0, 15.0, 4)) {
    const int x = static_cast<int>(std::floor(u));
    const int y = static_cast<int>(std::floor(v));
    const double a = u - x;
    const double b = v - y;
    // DSO's: intensity and gradient interpolated alike.
    const Eigen::Vector3f expected =
        (1 - a) * (1 - b) * image.Interpolate(x, y, kDso) +
        a * (1 - b) * image.Interpolate(x + 1, y, kDso) +
        (1 - a) * b * image.Interpolate(x, y + 1, kDso) +
        a * b * image.Interpolate(x + 1, y + 1, kDso);
    EXPECT_LT((image.Interpolate(u, v, kDso) - expected).norm(), kIntensityTol)
        << u << " " << v;
    // Bilinear: the same intensity, and its own derivative.
    const auto pixel = [&](int dx, int dy) {
      return image.Intensity(x + dx, y + dy);
    };
    const Eigen::Vector3f bilinear = image.Interpolate(u, v, kBilinear);
    EXPECT_NEAR(bilinear[0], expected[0], kIntensityTol);
    EXPECT_NEAR(
        bilinear[1],
        (1 - b) * (pixel(1, 0) - pixel(0, 0)) + b * (pixel(1, 1) - pixel(0, 1)),
        kIntensityTol);
    EXPECT_NEAR(
        bilinear[2],
        (1 - a) * (pixel(0, 1) - pixel(0, 0)) + a * (pixel(1, 1) - pixel(1, 0)),
        kIntensityTol);
  }
  // Midpoint of four pixels is their mean.
  const float mean = 0.25f * (mat.at<uint8_t>(5, 7) + mat.at<uint8_t>(5, 8) +
                              mat.at<uint8_t>(6, 7) + mat.at<uint8_t>(6, 8));
  EXPECT_NEAR(image.Interpolate(7.5, 5.5, kDso)[0], mean, kIntensityTol);
}

// The gradient the residual's Jacobian uses (eq. 2) against the central
// difference quotient of the intensity, inside cells: the bilinear and
// bicubic gradients are the intensity's derivative; DSO's is not, by more
// than a grey level per pixel somewhere on a random image.
TEST(Image, GradientIsTheIntensitysDerivativeExceptDsos) {
  const Image image(RandomImage8U(23, 17, 10));
  std::mt19937 rng(11);
  std::uniform_int_distribution<int> x_dist(1, 20);
  std::uniform_int_distribution<int> y_dist(1, 14);
  std::uniform_real_distribution<double> fraction(0.05, 0.95);
  constexpr double kStep = 1e-3;
  for (const ImageInterpolation interpolation : kAllInterpolations) {
    SCOPED_TRACE(ToString(interpolation));
    double largest_difference = 0.0;
    for (int i = 0; i < 300; ++i) {
      const double u = x_dist(rng) + fraction(rng);
      const double v = y_dist(rng) + fraction(rng);
      const auto intensity = [&](double du, double dv) {
        return static_cast<double>(
            image.InterpolateIntensity(u + du, v + dv, interpolation));
      };
      const Eigen::Vector2d quotient(
          (intensity(kStep, 0) - intensity(-kStep, 0)) / (2 * kStep),
          (intensity(0, kStep) - intensity(0, -kStep)) / (2 * kStep));
      const Eigen::Vector3f value = image.Interpolate(u, v, interpolation);
      const double difference =
          (value.tail<2>().cast<double>() - quotient).norm();
      largest_difference = std::max(largest_difference, difference);
      if (interpolation != kDso) {
        // Float round-off of 255-level values over the step.
        EXPECT_LT(difference, 0.05) << u << " " << v;
      }
    }
    if (interpolation == kDso) EXPECT_GT(largest_difference, 1.0);
  }
}

// Catmull-Rom is C1: value and gradient agree on both sides of a pixel
// column and row.
TEST(Image, BicubicIsContinuousAcrossCells) {
  const Image image(RandomImage8U(23, 17, 12));
  constexpr double kEpsilon = 1e-5;
  for (int x = 2; x <= 20; x += 3) {
    for (const double v : {3.3, 8.7, 12.5}) {
      const Eigen::Vector3f before =
          image.Interpolate(x - kEpsilon, v, kBicubic);
      const Eigen::Vector3f after =
          image.Interpolate(x + kEpsilon, v, kBicubic);
      EXPECT_LT((before - after).norm(), 0.02) << x << " " << v;
      const Eigen::Vector3f above =
          image.Interpolate(v, x * 0.7 - kEpsilon, kBicubic);
      const Eigen::Vector3f below =
          image.Interpolate(v, x * 0.7 + kEpsilon, kBicubic);
      EXPECT_LT((above - below).norm(), 0.02) << v << " " << x * 0.7;
    }
  }
}

TEST(Image, InterpolateIntensityEqualsInterpolate) {
  // Sizes below 4 take Interpolate's other branch.
  for (const auto& [width, height] :
       {std::pair{23, 17}, std::pair{4, 4}, std::pair{3, 9}, std::pair{9, 3},
        std::pair{3, 3}}) {
    SCOPED_TRACE(std::to_string(width) + "x" + std::to_string(height));
    const Image image(RandomImage8U(width, height, 5));
    std::vector<std::pair<double, double>> positions =
        RandomPositions(300, width - 2.0, height - 2.0, 6);
    positions.insert(positions.end(), {{1.0, 1.0},
                                       {width - 2.0, height - 2.0},
                                       {1.0, height - 2.0},
                                       {width - 2.0, 1.0}});
    for (const ImageInterpolation interpolation : kAllInterpolations) {
      SCOPED_TRACE(ToString(interpolation));
      for (const auto& [u, v] : positions) {
        EXPECT_EQ(image.InterpolateIntensity(u, v, interpolation),
                  image.Interpolate(u, v, interpolation)[0])
            << u << " " << v;
      }
    }
  }
}

TEST(Image, GradientOfLinearRampEqualsSlope) {
  const Image image(RampImage(40, 30));
  for (int y = 0; y < 30; ++y) {
    for (int x = 0; x < 40; ++x) {
      ASSERT_EQ(image.Intensity(x, y), 2 * x + 3 * y + 1);
    }
  }
  for (const ImageInterpolation interpolation : kAllInterpolations) {
    SCOPED_TRACE(ToString(interpolation));
    for (const auto& [u, v] : RandomPositions(500, 38.0, 28.0, 5)) {
      const Eigen::Vector3f value = image.Interpolate(u, v, interpolation);
      EXPECT_NEAR(value[0], 2 * u + 3 * v + 1, kIntensityTol);
      EXPECT_NEAR(value[1], 2.0f, kGradientTol);
      EXPECT_NEAR(value[2], 3.0f, kGradientTol);
    }
    // The far corner of the defined area reads the border pixels with zero
    // weight.
    const Eigen::Vector3f corner = image.Interpolate(38.0, 28.0, interpolation);
    EXPECT_NEAR(corner[0], 2 * 38 + 3 * 28 + 1, kIntensityTol);
    EXPECT_NEAR(corner[1], 2.0f, kGradientTol);
    EXPECT_NEAR(corner[2], 3.0f, kGradientTol);
  }
}

TEST(ImageInterpolation, NamesRoundTrip) {
  for (const ImageInterpolation interpolation : kAllInterpolations) {
    ImageInterpolation parsed = ImageInterpolation::kDso;
    ASSERT_TRUE(FromString(ToString(interpolation), &parsed));
    EXPECT_EQ(parsed, interpolation);
  }
  ImageInterpolation unchanged = kBicubic;
  EXPECT_FALSE(FromString("cubic", &unchanged));
  EXPECT_EQ(unchanged, kBicubic);
}

TEST(Image, InBoundsCoversInterpolationArea) {
  const Image image(RandomImage8U(20, 10, 6));
  EXPECT_TRUE(image.InBounds(1.0, 1.0, 0.0));
  EXPECT_TRUE(image.InBounds(18.0, 8.0, 0.0));
  EXPECT_FALSE(image.InBounds(0.999, 5.0, 0.0));
  EXPECT_FALSE(image.InBounds(5.0, 0.999, 0.0));
  EXPECT_FALSE(image.InBounds(18.001, 5.0, 0.0));
  EXPECT_FALSE(image.InBounds(5.0, 8.001, 0.0));
  EXPECT_TRUE(image.InBounds(3.0, 3.0, 2.0));
  EXPECT_FALSE(image.InBounds(2.999, 3.0, 2.0));
  EXPECT_TRUE(image.InBounds(16.0, 6.0, 2.0));
  EXPECT_FALSE(image.InBounds(16.001, 6.0, 2.0));
  EXPECT_FALSE(image.InBounds(5.0, 6.001, 2.0));
}

TEST(Image, SixteenBitIsScaledTo255) {
  cv::Mat mat(4, 5, CV_16UC1, cv::Scalar(13107));  // 13107 = 65535 / 5.
  mat.at<uint16_t>(2, 3) = 65535;
  mat.at<uint16_t>(1, 1) = 0;
  const Image image(mat);
  EXPECT_NEAR(image.Intensity(0, 0), 51.0f, kIntensityTol);
  EXPECT_NEAR(image.Intensity(3, 2), 255.0f, kIntensityTol);
  EXPECT_EQ(image.Intensity(1, 1), 0.0f);
}

TEST(Image, ColourIsConvertedToGrey) {
  cv::Mat mat(3, 4, CV_8UC3, cv::Scalar(10, 200, 30));  // B, G, R.
  mat.at<cv::Vec3b>(1, 2) = cv::Vec3b(255, 255, 255);
  const Image image(mat);
  // 0.299 R + 0.587 G + 0.114 B, rounded to 8 bits by OpenCV.
  EXPECT_NEAR(image.Intensity(0, 0), 0.299 * 30 + 0.587 * 200 + 0.114 * 10,
              0.5);
  EXPECT_EQ(image.Intensity(2, 1), 255.0f);

  cv::Mat bgra(3, 4, CV_8UC4, cv::Scalar(10, 200, 30, 77));
  EXPECT_EQ(Image(bgra).Intensity(1, 1), image.Intensity(0, 0));
}

TEST(Image, RejectsUnsupportedTypes) {
  EXPECT_THROW(Image(cv::Mat(4, 4, CV_32FC1, cv::Scalar(1.0))),
               std::invalid_argument);
  EXPECT_THROW(Image(cv::Mat(4, 4, CV_8UC2, cv::Scalar(1, 2))),
               std::invalid_argument);
}

TEST(Image, NumBytesCountsSourcePixels) {
  EXPECT_EQ(Image(RandomImage8U(20, 10, 7)).NumBytes(), 20u * 10u);
  EXPECT_EQ(Image(cv::Mat(10, 20, CV_16UC1, cv::Scalar(1))).NumBytes(),
            20u * 10u * 2u);
  // Colour is stored as one grey channel.
  EXPECT_EQ(Image(cv::Mat(10, 20, CV_8UC3, cv::Scalar(1, 2, 3))).NumBytes(),
            20u * 10u);
}

TEST(Image, SixteenBitInterpolationMatchesEightBit) {
  const cv::Mat mat8 = RandomImage8U(16, 12, 9);
  cv::Mat mat16;
  mat8.convertTo(mat16, CV_16U, 257.0);  // 255 -> 65535
  const Image image8(mat8);
  const Image image16(mat16);
  for (const ImageInterpolation interpolation : kAllInterpolations) {
    for (double u : {1.0, 3.25, 7.5, 14.0}) {
      for (double v : {1.0, 2.75, 10.0}) {
        EXPECT_LT((image16.Interpolate(u, v, interpolation) -
                   image8.Interpolate(u, v, interpolation))
                      .norm(),
                  kIntensityTol);
      }
    }
  }
}

TEST(LoadImage, ReadsEightAndSixteenBitPng) {
  const ScopedTempDir dir(kTempPrefix);
  const cv::Mat mat8 = RandomImage8U(12, 9, 8);
  const std::string path8 = dir.File("grey8.png");
  ASSERT_TRUE(cv::imwrite(path8, mat8));
  const Image image8 = LoadImage(path8);
  ASSERT_EQ(image8.width(), 12);
  ASSERT_EQ(image8.height(), 9);
  EXPECT_EQ(image8.Intensity(4, 7), mat8.at<uint8_t>(7, 4));

  cv::Mat mat16(9, 12, CV_16UC1, cv::Scalar(65535));
  const std::string path16 = dir.File("grey16.png");
  ASSERT_TRUE(cv::imwrite(path16, mat16));
  EXPECT_NEAR(LoadImage(path16).Intensity(3, 3), 255.0f, kIntensityTol);

  cv::Mat colour(9, 12, CV_8UC3, cv::Scalar(10, 200, 30));
  const std::string path_colour = dir.File("colour.png");
  ASSERT_TRUE(cv::imwrite(path_colour, colour));
  EXPECT_EQ(LoadImage(path_colour).Intensity(0, 0),
            Image(colour).Intensity(0, 0));
}

TEST(LoadImage, MissingFileThrowsInputErrorNamingPath) {
  const ScopedTempDir dir(kTempPrefix);
  const std::string path = dir.File("no_such_image.png");
  try {
    LoadImage(path);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
}

TEST(LoadImage, UndecodableFileThrowsInputErrorNamingPath) {
  const ScopedTempDir dir(kTempPrefix);
  const std::string path = dir.File("garbage.png");
  std::ofstream(path) << "this is not an image";
  try {
    LoadImage(path);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
}

TEST(LoadImage, UnsupportedDepthThrowsInputError) {
  const ScopedTempDir dir(kTempPrefix);
  const std::string path = dir.File("float.tiff");
  ASSERT_TRUE(cv::imwrite(path, cv::Mat(4, 4, CV_32FC1, cv::Scalar(0.5))));
  try {
    LoadImage(path);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("depth"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace dpba
