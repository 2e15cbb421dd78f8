#include "chunk_codec.hpp"

#include <zlib.h>

#include <cstring>
#include <string>

#include "ect/core/error.hpp"

namespace ect::io::detail {
namespace {

void append_checksum(std::vector<unsigned char>& out) {
  const std::uint32_t f = fletcher32(out.data(), out.size());
  for (int k = 0; k < 4; ++k) out.push_back(static_cast<unsigned char>(f >> (8 * k)));
}

}  // namespace

std::uint32_t fletcher32(const unsigned char* data, std::size_t size) {
  std::uint32_t sum1 = 0, sum2 = 0;
  std::size_t words = size / 2;
  // 360 words keep both sums below 2^32 before the reduction.
  while (words > 0) {
    std::size_t block = words > 360 ? 360 : words;
    words -= block;
    do {
      sum1 += (static_cast<std::uint32_t>(data[0]) << 8) | data[1];
      data += 2;
      sum2 += sum1;
    } while (--block);
    sum1 = (sum1 & 0xffff) + (sum1 >> 16);
    sum2 = (sum2 & 0xffff) + (sum2 >> 16);
  }
  if (size % 2) {  // a last odd byte is the high byte of a word
    sum1 += static_cast<std::uint32_t>(*data) << 8;
    sum2 += sum1;
    sum1 = (sum1 & 0xffff) + (sum1 >> 16);
    sum2 = (sum2 & 0xffff) + (sum2 >> 16);
  }
  sum1 = (sum1 & 0xffff) + (sum1 >> 16);
  sum2 = (sum2 & 0xffff) + (sum2 >> 16);
  return (sum2 << 16) | sum1;
}

void encode_chunk(const ChunkCodec& codec, const void* data, std::size_t bytes, std::size_t element_size,
                  std::vector<unsigned char>& scratch, std::vector<unsigned char>& out) {
  const auto* in = static_cast<const unsigned char*>(data);
  if (!codec.compress) {
    out.assign(in, in + bytes);
    if (codec.checksum) append_checksum(out);
    return;
  }
  // Shuffle. HDF5 leaves trailing bytes that do not form a whole element in place.
  const std::size_t count = element_size > 0 ? bytes / element_size : 0;
  scratch.resize(bytes);
  if (element_size > 1 && count > 1) {
    for (std::size_t j = 0; j < element_size; ++j) {
      unsigned char* dst = scratch.data() + j * count;
      const unsigned char* src = in + j;
      for (std::size_t i = 0; i < count; ++i) dst[i] = src[i * element_size];
    }
    std::memcpy(scratch.data() + count * element_size, in + count * element_size, bytes - count * element_size);
  } else {
    std::memcpy(scratch.data(), in, bytes);
  }
  z_stream z{};
  if (deflateInit2(&z, codec.level, Z_DEFLATED, 15, 8, codec.rle ? Z_RLE : Z_DEFAULT_STRATEGY) != Z_OK)
    throw Error("deflate: cannot initialise zlib (level " + std::to_string(codec.level) + ")");
  out.resize(deflateBound(&z, static_cast<uLong>(bytes)));
  z.next_in = scratch.data();
  z.avail_in = static_cast<uInt>(bytes);
  z.next_out = out.data();
  z.avail_out = static_cast<uInt>(out.size());
  const int rc = deflate(&z, Z_FINISH);
  const std::size_t written = out.size() - z.avail_out;
  deflateEnd(&z);
  if (rc != Z_STREAM_END) throw Error("deflate: zlib failed on a chunk of " + std::to_string(bytes) + " bytes");
  out.resize(written);
  if (codec.checksum) append_checksum(out);
}

void decode_chunk(const void* data, std::size_t size, std::size_t bytes, std::size_t element_size, bool checksum,
                  std::vector<unsigned char>& scratch, void* out) {
  if (checksum) {
    const auto* b = static_cast<const unsigned char*>(data);
    if (size < 4) throw DataError("a chunk of " + std::to_string(size) + " bytes is shorter than its checksum");
    size -= 4;
    std::uint32_t stored = 0;
    for (int k = 0; k < 4; ++k) stored |= static_cast<std::uint32_t>(b[size + k]) << (8 * k);
    if (fletcher32(b, size) != stored) throw DataError("Fletcher32 checksum mismatch in a chunk");
  }
  scratch.resize(bytes);
  z_stream z{};
  if (inflateInit(&z) != Z_OK) throw Error("inflate: cannot initialise zlib");
  z.next_in = const_cast<Bytef*>(static_cast<const Bytef*>(data));
  z.avail_in = static_cast<uInt>(size);
  z.next_out = scratch.data();
  z.avail_out = static_cast<uInt>(bytes);
  const int rc = inflate(&z, Z_FINISH);
  const std::size_t produced = bytes - z.avail_out;
  inflateEnd(&z);
  if (rc != Z_STREAM_END || produced != bytes)
    throw DataError("inflate: a chunk of " + std::to_string(size) + " bytes decodes to " + std::to_string(produced) +
                    " bytes, expected " + std::to_string(bytes) + " (corrupt or truncated?)");
  auto* dst = static_cast<unsigned char*>(out);
  const std::size_t count = element_size > 0 ? bytes / element_size : 0;
  if (element_size > 1 && count > 1) {
    for (std::size_t j = 0; j < element_size; ++j) {
      const unsigned char* src = scratch.data() + j * count;
      unsigned char* d = dst + j;
      for (std::size_t i = 0; i < count; ++i) d[i * element_size] = src[i];
    }
    std::memcpy(dst + count * element_size, scratch.data() + count * element_size, bytes - count * element_size);
  } else {
    std::memcpy(dst, scratch.data(), bytes);
  }
}

}  // namespace ect::io::detail
