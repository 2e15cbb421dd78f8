#include "ect/data/tomogram_source.hpp"

#include <string>

#include "ect/core/error.hpp"

namespace ect::data {

void check_block_request(const std::string& who, std::size_t plane, std::size_t planes, long begin, long end,
                         long frames) {
  require(plane < planes, who, "plane index", plane, "< planes = " + std::to_string(planes));
  require(0 <= begin && begin < end && end <= frames, who, "frame range",
          "[" + std::to_string(begin) + ", " + std::to_string(end) + ")",
          "0 <= begin < end <= frames = " + std::to_string(frames));
}

long InMemoryTomogramSource::frame_count() const {
  return t_->planes.empty() ? 0 : static_cast<long>(t_->planes.front().porosity.cols());
}

PlaneBlock InMemoryTomogramSource::frames(std::size_t plane, long begin, long end) {
  check_block_request("tomogram in memory", plane, t_->planes.size(), begin, end, frame_count());
  const PlaneTomogram& p = t_->planes[plane];
  // Shapes are those of the first plane's porosity (checked by the analyses'
  // check_tomogram); guard the pointer arithmetic anyway.
  require(p.porosity.cols() >= end && p.permittivity.cols() >= end &&
              p.porosity.rows() == p.permittivity.rows(),
          "tomogram in memory", "frames of plane " + p.name, p.porosity.cols(),
          ">= " + std::to_string(end) + " with equal pixel rows in both quantities");
  const Eigen::Index rows = p.porosity.rows();
  return {p.permittivity.data() + begin * rows, p.porosity.data() + begin * rows, end - begin};
}

}  // namespace ect::data
