#include "util/png_file.hpp"

#include <png.h>

#include <cstring>

namespace rig::util {

namespace {

int channels_of(PngColour c) { return c == PngColour::Grey ? 1 : 3; }

png_uint_32 format_of(PngColour c) {
  switch (c) {
    case PngColour::Grey: return PNG_FORMAT_GRAY;
    case PngColour::Rgb: return PNG_FORMAT_RGB;
    case PngColour::Bgr: return PNG_FORMAT_BGR;
  }
  return PNG_FORMAT_GRAY;
}

}  // namespace

bool write_png(const std::string& path, std::span<const std::uint8_t> pixels, int width, int height,
               PngColour colour, std::string* error) {
  const std::size_t row_bytes = static_cast<std::size_t>(width) * static_cast<std::size_t>(channels_of(colour));
  if (width <= 0 || height <= 0 || pixels.size() < row_bytes * static_cast<std::size_t>(height)) {
    if (error)
      *error = path + ": pixel buffer of " + std::to_string(pixels.size()) + " bytes is smaller than " +
               std::to_string(width) + "x" + std::to_string(height) + "x" + std::to_string(channels_of(colour));
    return false;
  }
  png_image image;
  std::memset(&image, 0, sizeof image);
  image.version = PNG_IMAGE_VERSION;
  image.width = static_cast<png_uint_32>(width);
  image.height = static_cast<png_uint_32>(height);
  image.format = format_of(colour);
  if (png_image_write_to_file(&image, path.c_str(), 0, pixels.data(), static_cast<png_int_32>(row_bytes),
                              nullptr) != 0)
    return true;
  if (error) *error = path + ": cannot write PNG (" + image.message + ")";
  png_image_free(&image);
  return false;
}

}  // namespace rig::util
