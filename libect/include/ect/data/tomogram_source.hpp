#pragma once
// Gives a tomogram block by block (the reading counterpart of TomogramSink), so
// that an analysis of a long run never has to hold the run in memory whole:
// io::TomogramReader reads the blocks from a tomogram file, InMemoryTomogramSource
// hands out views of a data::Tomogram. Blocks are (n*n) x count float32, one
// column per frame, rows in flat pixel order p = row*n + col (the in-memory
// layout of PlaneTomogram), NaN outside the mask.
#include <cstddef>
#include <optional>

#include "ect/data/tomogram.hpp"

namespace ect::data {

// Frames [begin, begin + count) of one plane, column-major (n*n) x count.
struct PlaneBlock {
  const float* permittivity = nullptr;
  const float* porosity = nullptr;
  long count = 0;
};

class TomogramSource {
 public:
  virtual ~TomogramSource() = default;
  // Metadata, mask, time axis (may be empty: frames at k / frame_rate_hz) and the
  // planes with their names and range counts; do not rely on images or flags.
  virtual const Tomogram& header() const = 0;
  // Frames of every plane.
  virtual long frame_count() const = 0;
  // Frames [begin, end) of header().planes[plane]. The pointers stay valid until the
  // next call for the same plane (or the source's destruction). Throws OptionError
  // unless plane < planes and 0 <= begin < end <= frame_count(); DataError /
  // DamagedFileError from a file.
  virtual PlaneBlock frames(std::size_t plane, long begin, long end) = 0;
};

// Views of a tomogram in memory (no copy); the tomogram must outlive the source
// unless it was moved in.
class InMemoryTomogramSource final : public TomogramSource {
 public:
  explicit InMemoryTomogramSource(const Tomogram& tomogram) : t_(&tomogram) {}
  explicit InMemoryTomogramSource(Tomogram&& tomogram) : own_(std::move(tomogram)), t_(&*own_) {}
  InMemoryTomogramSource(const InMemoryTomogramSource&) = delete;
  InMemoryTomogramSource& operator=(const InMemoryTomogramSource&) = delete;

  const Tomogram& header() const override { return *t_; }
  long frame_count() const override;
  PlaneBlock frames(std::size_t plane, long begin, long end) override;

 private:
  std::optional<Tomogram> own_;
  const Tomogram* t_;
};

// Throws OptionError unless plane < planes and 0 <= begin < end <= frames (`who`
// names the source in the message).
void check_block_request(const std::string& who, std::size_t plane, std::size_t planes, long begin, long end,
                         long frames);

}  // namespace ect::data
