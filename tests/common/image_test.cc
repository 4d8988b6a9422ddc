#include "common/geometry/image.h"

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

TEST(Image, InterpolateAtIntegerPositionsEqualsPixelAndGradient) {
  const cv::Mat mat = RandomImage8U(23, 17, 2);
  const Image image(mat);
  for (int y = 1; y <= 15; ++y) {
    for (int x = 1; x <= 21; ++x) {
      const Eigen::Vector3f value = image.Interpolate(x, y);
      EXPECT_EQ(value[0], mat.at<uint8_t>(y, x));
      EXPECT_EQ(value[1],
                0.5f * (mat.at<uint8_t>(y, x + 1) - mat.at<uint8_t>(y, x - 1)));
      EXPECT_EQ(value[2],
                0.5f * (mat.at<uint8_t>(y + 1, x) - mat.at<uint8_t>(y - 1, x)));
    }
  }
}

TEST(Image, InterpolateIsBilinearBetweenPixels) {
  const cv::Mat mat = RandomImage8U(23, 17, 3);
  const Image image(mat);
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> u_dist(1.0, 21.0);
  std::uniform_real_distribution<double> v_dist(1.0, 15.0);
  for (int i = 0; i < 500; ++i) {
    const double u = u_dist(rng);
    const double v = v_dist(rng);
    const int x = static_cast<int>(std::floor(u));
    const int y = static_cast<int>(std::floor(v));
    const double a = u - x;
    const double b = v - y;
    const Eigen::Vector3f expected =
        (1 - a) * (1 - b) * image.Interpolate(x, y) +
        a * (1 - b) * image.Interpolate(x + 1, y) +
        (1 - a) * b * image.Interpolate(x, y + 1) +
        a * b * image.Interpolate(x + 1, y + 1);
    EXPECT_LT((image.Interpolate(u, v) - expected).norm(), kIntensityTol)
        << u << " " << v;
  }
  // Midpoint of four pixels is their mean.
  const float mean = 0.25f * (mat.at<uint8_t>(5, 7) + mat.at<uint8_t>(5, 8) +
                              mat.at<uint8_t>(6, 7) + mat.at<uint8_t>(6, 8));
  EXPECT_NEAR(image.Interpolate(7.5, 5.5)[0], mean, kIntensityTol);
}

TEST(Image, InterpolateIntensityEqualsInterpolate) {
  // Sizes below 4 take Interpolate's other branch.
  for (const auto& [width, height] :
       {std::pair{23, 17}, std::pair{4, 4}, std::pair{3, 9}, std::pair{9, 3},
        std::pair{3, 3}}) {
    SCOPED_TRACE(std::to_string(width) + "x" + std::to_string(height));
    const Image image(RandomImage8U(width, height, 5));
    std::mt19937 rng(6);
    std::uniform_real_distribution<double> u_dist(1.0, width - 2.0);
    std::uniform_real_distribution<double> v_dist(1.0, height - 2.0);
    std::vector<std::pair<double, double>> positions = {
        {1.0, 1.0},
        {width - 2.0, height - 2.0},
        {1.0, height - 2.0},
        {width - 2.0, 1.0}};
    for (int i = 0; i < 300; ++i) {
      positions.emplace_back(u_dist(rng), v_dist(rng));
    }
    for (const auto& [u, v] : positions) {
      EXPECT_EQ(image.InterpolateIntensity(u, v), image.Interpolate(u, v)[0])
          << u << " " << v;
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
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u_dist(1.0, 38.0);
  std::uniform_real_distribution<double> v_dist(1.0, 28.0);
  for (int i = 0; i < 500; ++i) {
    const double u = u_dist(rng);
    const double v = v_dist(rng);
    const Eigen::Vector3f value = image.Interpolate(u, v);
    EXPECT_NEAR(value[0], 2 * u + 3 * v + 1, kIntensityTol);
    EXPECT_NEAR(value[1], 2.0f, kGradientTol);
    EXPECT_NEAR(value[2], 3.0f, kGradientTol);
  }
  // The far corner of the defined area reads the border pixels with zero
  // weight.
  const Eigen::Vector3f corner = image.Interpolate(38.0, 28.0);
  EXPECT_EQ(corner[0], 2 * 38 + 3 * 28 + 1);
  EXPECT_EQ(corner[1], 2.0f);
  EXPECT_EQ(corner[2], 3.0f);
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
  for (double u : {1.0, 3.25, 7.5, 14.0}) {
    for (double v : {1.0, 2.75, 10.0}) {
      EXPECT_LT((image16.Interpolate(u, v) - image8.Interpolate(u, v)).norm(),
                kIntensityTol);
      EXPECT_EQ(image16.InterpolateIntensity(u, v),
                image16.Interpolate(u, v)[0]);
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
