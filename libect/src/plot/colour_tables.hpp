#pragma once
// Tables of the perceptually uniform colour maps (not public API).
#include <array>

namespace ect::plot::detail_plot {

extern const std::array<std::array<float, 3>, 256> kViridis;
extern const std::array<std::array<float, 3>, 256> kCividis;

}  // namespace ect::plot::detail_plot
