// Floor: a bird's-eye grey image of the floor the camera looks at (lines, obstacles).
//
// The floor covers the world rectangle [min_x, min_x + width] x [max_y - height, max_y]
// [m] at px_per_m; pixel (col, row) is the world point (min_x + (col + 0.5)/ppm,
// max_y - (row + 0.5)/ppm). Painting allocates nothing after construction; the image
// (width*height*ppm^2 bytes) is owned here. OpenCV stays behind the pimpl.
#pragma once

#include <array>
#include <cstdint>
#include <memory>

namespace rig::camera {

struct FloorExtent {
  double min_x_m = 0.0;   // [m] world X of the left edge
  double max_y_m = 0.0;   // [m] world Y of the top edge
  double width_m = 1.0;   // [m]
  double height_m = 1.0;  // [m]
  double px_per_m = 200.0;
};

class Floor {
 public:
  Floor(const FloorExtent& extent, std::uint8_t grey);
  ~Floor();
  Floor(Floor&&) noexcept;
  Floor& operator=(Floor&&) noexcept;

  void fill(std::uint8_t grey);
  // A painted stripe of width_m from (x0,y0) to (x1,y1) [m] with round caps.
  void paint_segment(double x0_m, double y0_m, double x1_m, double y1_m, double width_m,
                     std::uint8_t grey);
  // An axis-aligned filled square of side_m centred on (x, y) [m].
  void paint_square(double x_m, double y_m, double side_m, std::uint8_t grey);
  // Copies every pixel of `src` (same extent) into this floor; allocation-free once sizes
  // match. For a painted base kept aside under a layer that moves (firmware_sim's bodies).
  void copy_from(const Floor& src);
  // Copies from `src` (same extent) the pixels a paint_square(x_m, y_m, side_m) could have
  // touched, anti-aliased edge included: undoes such a square over what `src` holds.
  void copy_square_from(const Floor& src, double x_m, double y_m, double side_m);

  const FloorExtent& extent() const { return extent_; }
  // Row-major 3x3 matrix taking floor pixel (col, row, 1) to world (X, Y, 1).
  std::array<double, 9> pixel_to_world() const;
  // Grey value at world (X, Y) [m]; 0 outside the floor. For tests.
  std::uint8_t grey_at(double x_m, double y_m) const;

  struct Image;  // the cv::Mat, defined in camera_emu.cpp
  const Image& image() const { return *image_; }

 private:
  FloorExtent extent_;
  std::unique_ptr<Image> image_;
};

}  // namespace rig::camera
