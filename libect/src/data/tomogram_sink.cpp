#include <limits>
#include <string>

#include "ect/core/error.hpp"
#include "ect/data/tomogram.hpp"

namespace ect::data {

void check_range_counts(const RangeCounts& r, const std::string& where) {
  const std::pair<const char*, long> fields[] = {{"converted", r.converted}, {"below", r.below}, {"above", r.above},
                                                 {"non_finite", r.non_finite}, {"out_of_range", r.out_of_range}};
  for (const auto& [name, v] : fields)
    if (v < 0) throw DataError(where + ": range." + name + " = " + std::to_string(v) + " violates >= 0");
  if (r.out_of_range != r.below + r.above)
    throw DataError(where + ": range.out_of_range = " + std::to_string(r.out_of_range) +
                    " violates == below + above = " + std::to_string(r.below + r.above));
  if (r.below + r.above + r.non_finite > r.converted)
    throw DataError(where + ": range.below + above + non_finite = " + std::to_string(r.below + r.above + r.non_finite) +
                    " violates <= converted = " + std::to_string(r.converted));
}

bool TomogramInfo::has_segment(const std::string& name) const {
  for (const auto& s : segments)
    if (s.name == name) return true;
  return false;
}

const Segment& TomogramInfo::segment(const std::string& name) const {
  std::string names;
  for (const auto& s : segments) {
    if (s.name == name) return s;
    names += (names.empty() ? "" : ", ") + s.name;
  }
  throw DataError("tomogram: no segment '" + name + "' (segments: " + (names.empty() ? "none" : names) + ")");
}

Tomogram Tomogram::header() const {
  Tomogram h;
  static_cast<TomogramInfo&>(h) = *this;
  for (const auto& p : planes) {
    PlaneTomogram q;
    q.name = p.name;
    q.range = p.range;
    h.planes.push_back(std::move(q));
  }
  return h;
}

void SinkOrder::begin(const Tomogram& header) {
  if (begun_) throw DataError(who_ + ": begin() called twice");
  if (header.grid_size < 1) throw DataError(who_ + ": grid_size = " + std::to_string(header.grid_size) + " violates >= 1");
  if (header.planes.empty()) throw DataError(who_ + ": the header lists no plane");
  const std::size_t np = static_cast<std::size_t>(header.grid_size) * static_cast<std::size_t>(header.grid_size);
  if (header.mask.size() != np)
    throw DataError(who_ + ": mask has " + std::to_string(header.mask.size()) + " pixels, expected n*n = " +
                    std::to_string(np));
  begun_ = true;
  frames_ = header.time_s.size();
  pixels_ = static_cast<Eigen::Index>(header.grid_size) * header.grid_size;
  next_frame_.assign(header.planes.size(), 0);
}

long SinkOrder::block(std::size_t plane, long first_frame, Eigen::Index perm_rows, Eigen::Index perm_cols,
                      Eigen::Index por_rows, Eigen::Index por_cols) {
  if (!begun_ || finished_) throw DataError(who_ + ": write_block() outside begin() ... finish()");
  if (plane >= next_frame_.size())
    throw DataError(who_ + ": plane index " + std::to_string(plane) + " violates < " + std::to_string(next_frame_.size()));
  if (first_frame != next_frame_[plane])
    throw DataError(who_ + ": plane " + std::to_string(plane) + " block starts at frame " + std::to_string(first_frame) +
                    ", expected " + std::to_string(next_frame_[plane]) + " (blocks in frame order, no gaps)");
  if (perm_rows != pixels_ || por_rows != pixels_ || perm_cols != por_cols)
    throw DataError(who_ + ": block shapes " + std::to_string(perm_rows) + "x" + std::to_string(perm_cols) + " and " +
                    std::to_string(por_rows) + "x" + std::to_string(por_cols) + ", expected two equal " +
                    std::to_string(pixels_) + " x count blocks (n*n pixels x frames)");
  const long count = static_cast<long>(perm_cols);
  if (first_frame + count > frames_)
    throw DataError(who_ + ": block [" + std::to_string(first_frame) + ", " + std::to_string(first_frame + count) +
                    ") runs past the " + std::to_string(frames_) + " frames of the header");
  next_frame_[plane] += count;
  return count;
}

void SinkOrder::finish(const std::vector<RangeCounts>& range) {
  if (!begun_ || finished_) throw DataError(who_ + ": finish() without begin(), or twice");
  if (range.size() != next_frame_.size())
    throw DataError(who_ + ": " + std::to_string(range.size()) + " range counts for " +
                    std::to_string(next_frame_.size()) + " planes");
  for (std::size_t p = 0; p < range.size(); ++p) check_range_counts(range[p], who_ + ": plane " + std::to_string(p));
  for (std::size_t p = 0; p < next_frame_.size(); ++p)
    if (next_frame_[p] != frames_)
      throw DataError(who_ + ": plane " + std::to_string(p) + " received " + std::to_string(next_frame_[p]) + " of " +
                      std::to_string(frames_) + " frames");
  finished_ = true;
}

void TomogramCollector::begin(const Tomogram& header) {
  order_.begin(header);
  tomogram_ = header;
  const Eigen::Index np = static_cast<Eigen::Index>(header.grid_size) * header.grid_size;
  const Eigen::Index nf = header.time_s.size();
  for (auto& p : tomogram_.planes) {
    p.permittivity.resize(np, nf);
    p.porosity.resize(np, nf);
    p.frame_flags.assign(static_cast<std::size_t>(nf), 0);
  }
}

void TomogramCollector::write_block(std::size_t plane, long first_frame,
                                    const Eigen::Ref<const Eigen::MatrixXf>& permittivity,
                                    const Eigen::Ref<const Eigen::MatrixXf>& porosity, const unsigned char* frame_flags) {
  const long count = order_.block(plane, first_frame, permittivity.rows(), permittivity.cols(), porosity.rows(),
                                  porosity.cols());
  auto& p = tomogram_.planes[plane];
  p.permittivity.middleCols(first_frame, count) = permittivity;
  p.porosity.middleCols(first_frame, count) = porosity;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (long f = first_frame; f < first_frame + count; ++f)  // column by column: contiguous
    for (std::size_t q = 0; q < tomogram_.mask.size(); ++q)
      if (!tomogram_.mask[q]) {
        p.permittivity(static_cast<Eigen::Index>(q), f) = nan;
        p.porosity(static_cast<Eigen::Index>(q), f) = nan;
      }
  for (long f = 0; f < count; ++f) p.frame_flags[static_cast<std::size_t>(first_frame + f)] = frame_flags[f];
}

void TomogramCollector::finish(const std::vector<RangeCounts>& range) {
  order_.finish(range);
  for (std::size_t p = 0; p < range.size(); ++p) tomogram_.planes[p].range = range[p];
}

}  // namespace ect::data
