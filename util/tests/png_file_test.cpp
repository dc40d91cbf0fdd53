#include <gtest/gtest.h>
#include <png.h>

#include <cstring>
#include <filesystem>
#include <vector>

#include "util/png_file.hpp"

namespace rig::util {
namespace {

// Reads a PNG back with libpng's decoder, as RGB, to compare with what was written.
std::vector<std::uint8_t> read_rgb(const std::string& path, int& width, int& height) {
  png_image image;
  std::memset(&image, 0, sizeof image);
  image.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_file(&image, path.c_str())) return {};
  image.format = PNG_FORMAT_RGB;
  std::vector<std::uint8_t> rgb(PNG_IMAGE_SIZE(image));
  if (!png_image_finish_read(&image, nullptr, rgb.data(), 0, nullptr)) return {};
  width = static_cast<int>(image.width);
  height = static_cast<int>(image.height);
  return rgb;
}

TEST(PngFile, GreyAndBgrImagesReadBackAsWritten) {
  const auto path = (std::filesystem::temp_directory_path() / "png_file_test.png").string();
  std::vector<std::uint8_t> grey(5 * 3);
  for (std::size_t i = 0; i < grey.size(); ++i) grey[i] = static_cast<std::uint8_t>(17 * i);
  std::string error;
  ASSERT_TRUE(write_png(path, grey, 5, 3, PngColour::Grey, &error)) << error;
  int w = 0, h = 0;
  std::vector<std::uint8_t> back = read_rgb(path, w, h);
  ASSERT_EQ(w, 5);
  ASSERT_EQ(h, 3);
  for (std::size_t i = 0; i < grey.size(); ++i) EXPECT_EQ(back[3 * i], grey[i]) << i;
  // BGR in memory (OpenCV's order) is stored as RGB.
  const std::vector<std::uint8_t> bgr = {10, 20, 30, 40, 50, 60};
  ASSERT_TRUE(write_png(path, bgr, 2, 1, PngColour::Bgr, &error)) << error;
  back = read_rgb(path, w, h);
  EXPECT_EQ(back, (std::vector<std::uint8_t>{30, 20, 10, 60, 50, 40}));
  std::filesystem::remove(path);
}

TEST(PngFile, ErrorsNameThePath) {
  std::string error;
  const std::vector<std::uint8_t> rgb(6);
  EXPECT_FALSE(write_png("/tmp/x.png", rgb, 3, 1, PngColour::Rgb, &error));
  EXPECT_NE(error.find("/tmp/x.png: pixel buffer of 6 bytes is smaller than 3x1x3"), std::string::npos) << error;
  EXPECT_FALSE(write_png("/nonexistent-dir/y.png", rgb, 2, 1, PngColour::Rgb, &error));
  EXPECT_NE(error.find("/nonexistent-dir/y.png: cannot write PNG"), std::string::npos) << error;
}

}  // namespace
}  // namespace rig::util
