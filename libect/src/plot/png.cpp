#include "ect/plot/png.hpp"

#include <png.h>

#include <algorithm>
#include <cstring>

#include "ect/core/error.hpp"

namespace ect::plot {

Colour RgbaImage::at(int x, int y) const {
  x = std::clamp(x, 0, width - 1);
  y = std::clamp(y, 0, height - 1);
  const std::size_t i = (static_cast<std::size_t>(y) * width + x) * 4;
  return {rgba[i] / 255.0, rgba[i + 1] / 255.0, rgba[i + 2] / 255.0, rgba[i + 3] / 255.0};
}

RgbaImage read_png(const std::string& path) {
  png_image image;
  std::memset(&image, 0, sizeof image);
  image.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_file(&image, path.c_str()))
    throw DataError(path + ": cannot read PNG (" + std::string(image.message) + ")");
  image.format = PNG_FORMAT_RGBA;
  RgbaImage out;
  out.width = static_cast<int>(image.width);
  out.height = static_cast<int>(image.height);
  out.rgba.resize(PNG_IMAGE_SIZE(image));
  if (!png_image_finish_read(&image, nullptr, out.rgba.data(), 0, nullptr)) {
    const std::string msg = image.message;
    png_image_free(&image);
    throw DataError(path + ": cannot decode PNG (" + msg + ")");
  }
  return out;
}

}  // namespace ect::plot
