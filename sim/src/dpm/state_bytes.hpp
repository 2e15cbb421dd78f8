#pragma once
// Byte streams for checkpoints (private to the sim library): little-endian host layout, values
// and arrays with their lengths, and an FNV-1a 64 checksum over the whole stream. A reader
// checks every length against what is left, so truncated or damaged bytes throw DataError
// instead of reading past the end.
#include <cstdint>
#include <cstring>
#include <string>
#include <type_traits>
#include <vector>

#include "ect/core/error.hpp"

namespace ect::sim::state {

inline std::uint64_t fnv1a(const std::uint8_t* b, std::size_t n) {
  std::uint64_t h = 1469598103934665603ULL;
  for (std::size_t i = 0; i < n; ++i) {
    h ^= b[i];
    h *= 1099511628211ULL;
  }
  return h;
}

class ByteWriter {
 public:
  template <class T>
  void put(const T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    const auto* p = reinterpret_cast<const std::uint8_t*>(&v);
    bytes_.insert(bytes_.end(), p, p + sizeof(T));
  }
  template <class T>
  void put_array(const std::vector<T>& v) {
    put<std::uint64_t>(v.size());
    const auto* p = reinterpret_cast<const std::uint8_t*>(v.data());
    bytes_.insert(bytes_.end(), p, p + v.size() * sizeof(T));
  }
  void put_string(const std::string& s) {
    put<std::uint64_t>(s.size());
    bytes_.insert(bytes_.end(), s.begin(), s.end());
  }
  // Appends the checksum of everything so far and returns the stream.
  std::vector<std::uint8_t> finish() {
    put<std::uint64_t>(fnv1a(bytes_.data(), bytes_.size()));
    return std::move(bytes_);
  }

 private:
  std::vector<std::uint8_t> bytes_;
};

class ByteReader {
 public:
  // Verifies the trailing checksum; `what` names the stream in messages.
  ByteReader(const std::vector<std::uint8_t>& bytes, std::string what) : b_(bytes), what_(std::move(what)) {
    if (b_.size() < 8) throw DataError(what_ + ": " + std::to_string(b_.size()) + " bytes, too short");
    std::uint64_t sum = 0;
    std::memcpy(&sum, b_.data() + b_.size() - 8, 8);
    if (sum != fnv1a(b_.data(), b_.size() - 8)) throw DataError(what_ + ": checksum mismatch (damaged or truncated)");
    end_ = b_.size() - 8;
  }
  template <class T>
  T get() {
    need(sizeof(T));
    T v;
    std::memcpy(&v, b_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    return v;
  }
  template <class T>
  std::vector<T> get_array() {
    const auto n = get<std::uint64_t>();
    if (n > (end_ - pos_) / sizeof(T)) throw DataError(what_ + ": array of " + std::to_string(n) + " longer than the data");
    std::vector<T> v(n);
    std::memcpy(v.data(), b_.data() + pos_, n * sizeof(T));
    pos_ += n * sizeof(T);
    return v;
  }
  std::string get_string() {
    const auto n = get<std::uint64_t>();
    need(n);
    std::string s(reinterpret_cast<const char*>(b_.data() + pos_), n);
    pos_ += n;
    return s;
  }
  // Reads an array that must have `n` elements (`field` names it in the message).
  template <class T>
  std::vector<T> get_array(std::size_t n, const std::string& field) {
    auto v = get_array<T>();
    if (v.size() != n)
      throw DataError(what_ + ": " + field + " has " + std::to_string(v.size()) + " values, expected " + std::to_string(n));
    return v;
  }
  bool at_end() const { return pos_ == end_; }

 private:
  void need(std::size_t n) const {
    if (n > end_ - pos_) throw DataError(what_ + ": truncated");
  }
  const std::vector<std::uint8_t>& b_;
  std::string what_;
  std::size_t pos_ = 0, end_ = 0;
};

}  // namespace ect::sim::state
