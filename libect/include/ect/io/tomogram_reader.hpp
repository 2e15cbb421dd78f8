#pragma once
// Reads a tomogram file (layout: tomogram_file.hpp, data-schema/tomogram.md)
// block by block for analyses that stream over a run (ect analyze): the file
// stays open, the header is read once, and each block is read and decoded into
// buffers the reader owns (one per plane, grown to the largest block asked for),
// so memory does not depend on the run's length. Reads cover whole chunks (64
// frames as written) and the chunks read last are kept per plane, so that blocks of
// any size, chunk-aligned or not (even one frame at a time), decode each chunk once
// when they follow each other; the buffers hold the largest block asked for,
// rounded out to whole chunks.
#include <memory>
#include <string>

#include "ect/data/tomogram_source.hpp"

namespace ect::io {

class TomogramReader final : public data::TomogramSource {
 public:
  // Opens the file and reads its header (read_tomogram_header). Throws DataError.
  explicit TomogramReader(const std::string& path);
  ~TomogramReader() override;
  TomogramReader(const TomogramReader&) = delete;
  TomogramReader& operator=(const TomogramReader&) = delete;

  const data::Tomogram& header() const override;
  long frame_count() const override;
  // Frames [begin, end) of header().planes[plane], both quantities (see TomogramSource).
  data::PlaneBlock frames(std::size_t plane, long begin, long end) override;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace ect::io
