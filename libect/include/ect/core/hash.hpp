#pragma once
// SHA-256 digests (OpenSSL) for provenance: every output records the hash of
// the sensor file it was made from, so that a sensitivity matrix made for one
// sensor is detected when applied to recordings of another.
#include <string>
#include <string_view>

namespace ect {

// Lower-case hex SHA-256 of a byte string.
std::string sha256_hex(std::string_view bytes);

// Lower-case hex SHA-256 of a file's contents; throws ect::DataError if the
// file cannot be read.
std::string sha256_file_hex(const std::string& path);

// "<path> sha256:<hex>": how outputs name the files they were made from.
std::string file_source(const std::string& path);

}  // namespace ect
