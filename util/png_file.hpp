// write_png: an 8-bit image (grey, RGB or BGR) to a PNG file, with libpng's simplified
// API (Debian's libpng16). Why libpng and not OpenCV's imgcodecs: imgcodecs pulls in 139
// shared libraries (GDAL, GDCM, codecs of every kind), whose loading alone took 15 s of
// the robot's start inside the QEMU VM; libpng needs libz and libm.
//
// Contract: pixels holds height rows of width * channels bytes, row-major, no padding.
// Returns false and sets *error (naming the path) when the buffer is too small or the
// file cannot be written; allocates only inside libpng.
#pragma once

#include <cstdint>
#include <span>
#include <string>

namespace rig::util {

enum class PngColour { Grey, Rgb, Bgr };

bool write_png(const std::string& path, std::span<const std::uint8_t> pixels, int width, int height,
               PngColour colour, std::string* error);

}  // namespace rig::util
