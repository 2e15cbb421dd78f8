#pragma once
// Decoding PNG files (libpng simplified API), used to check written pictures.
#include <cstdint>
#include <string>
#include <vector>

#include "ect/plot/chart.hpp"

namespace ect::plot {

struct RgbaImage {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgba;  // row-major, 4 bytes per pixel, row 0 at the top, not premultiplied
  // Colour of pixel (x, y), components in [0, 1]; x, y clamped to the image.
  Colour at(int x, int y) const;
};

// Throws ect::DataError naming the file if it cannot be read or decoded.
RgbaImage read_png(const std::string& path);

}  // namespace ect::plot
