#pragma once
// Encoding of one HDF5 chunk outside HDF5, so that the chunks of a tomogram can be
// compressed on several threads and stored with H5Dwrite_chunk (private to io).
// The bytes are exactly what HDF5's own filters would store, so every HDF5
// reader (h5py, MATLAB, h5dump) decodes them with its built-in filters:
//   shuffle (H5Z_FILTER_SHUFFLE): byte j of element i moves to j * count + i;
//   deflate (H5Z_FILTER_DEFLATE): one zlib stream (RFC 1950) of the shuffled bytes;
//   fletcher32 (H5Z_FILTER_FLETCHER32): the Fletcher-32 checksum of the bytes so far
//   (16-bit big-endian words, sums reduced mod 65535 as in HDF5's H5_checksum_fletcher32),
//   appended as 4 little-endian bytes.
// Two encoders of the same zlib stream format: libdeflate (whole-buffer, several times
// faster than zlib at a similar ratio; levels 1..12) and zlib (levels 1..9, standard
// strategy: byte for byte what HDF5's own deflate filter writes with the same zlib).
// Chunks are always decoded by libdeflate, which reads any zlib stream.
#include <cstddef>
#include <cstdint>
#include <vector>

namespace ect::io::detail {

struct ChunkCodec {
  bool compress = true;  // false: bytes stored as given (dataset without filters)
  bool libdeflate = true;  // encoder: libdeflate (level 1..12) or zlib (level 1..9)
  int level = 1;
  bool checksum = true;  // append the Fletcher32 checksum (dataset with H5Z_FILTER_FLETCHER32 last)
  // libdeflate only: the first `stored_low_bytes` shuffled byte planes (the low-order bytes
  // of little-endian elements: for float32 images the last 16 mantissa bits, which are
  // noise and shrink by ~14 % at best) go into deflate "stored" blocks, only the rest is
  // compressed. Still one standard zlib stream (stored blocks, then libdeflate's blocks,
  // then the Adler-32 of all bytes), which any inflater decodes; 3x faster to write for
  // ~13 % more bytes (docs/benchmarks.md).
  int stored_low_bytes = 0;
};

// HDF5's Fletcher-32 of `size` bytes.
std::uint32_t fletcher32(const unsigned char* data, std::size_t size);

// Encodes `bytes` bytes of elements of `element_size` bytes into `out` (resized to
// the encoded size; `scratch` is reused between calls). Throws ect::Error if deflate fails.
void encode_chunk(const ChunkCodec& codec, const void* data, std::size_t bytes, std::size_t element_size,
                  std::vector<unsigned char>& scratch, std::vector<unsigned char>& out);

// Inverse of encode_chunk for a shuffle + deflate (+ fletcher32 if `checksum`) chunk:
// checks the checksum, inflates `size` bytes into exactly `bytes` bytes (DataError
// otherwise: corrupt or truncated chunk) and unshuffles them into `out` (at least
// `bytes` bytes). `scratch` is reused between calls.
void decode_chunk(const void* data, std::size_t size, std::size_t bytes, std::size_t element_size, bool checksum,
                  std::vector<unsigned char>& scratch, void* out);

}  // namespace ect::io::detail
