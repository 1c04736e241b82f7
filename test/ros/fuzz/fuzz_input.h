#pragma once
// What both fuzz targets share: the reader that turns the fuzzer's bytes into values (zeros past
// the end of the input) and the seed generator each target defines for replay_main.cpp.
#include <algorithm>
#include <cstdint>
#include <cstring>
#include <string>
#include <utility>
#include <vector>

namespace clic::fuzz {

/// A named seed input; replay_main.cpp --write-seeds writes them into the seed corpus.
using Seed = std::pair<std::string, std::vector<uint8_t>>;
std::vector<Seed> FuzzSeeds();

/// Reads the input front to back; past its end every read yields zeros.
class ByteReader {
 public:
  ByteReader(const uint8_t* data, size_t size) : p_(data), end_(data + size) {}
  size_t Remaining() const { return static_cast<size_t>(end_ - p_); }
  uint8_t U8() { return p_ < end_ ? *p_++ : 0; }
  uint16_t U16() { return Raw<uint16_t>(); }
  uint32_t U32() { return Raw<uint32_t>(); }
  double F64() { return Raw<double>(); }
  /// A size or offset: a byte below 0xE0 is the value; 0xE0..0xFE: a uint16 follows; 0xFF: a uint32.
  uint32_t Size() {
    const uint8_t b = U8();
    if (b < 0xE0) return b;
    return b < 0xFF ? U16() : U32();
  }
  /// Up to n bytes (fewer at the end of the input).
  std::vector<uint8_t> Bytes(size_t n) {
    n = std::min(n, Remaining());
    std::vector<uint8_t> out(p_, p_ + n);
    p_ += n;
    return out;
  }

  /// A value of T from the next sizeof(T) bytes.
  template <typename T>
  T Raw() {
    uint8_t b[sizeof(T)] = {};  // zeros past the end
    const size_t n = std::min(sizeof(T), Remaining());
    if (n > 0) std::memcpy(b, p_, n);
    p_ += n;
    T v;
    std::memcpy(&v, b, sizeof(T));
    return v;
  }

 private:
  const uint8_t* p_;
  const uint8_t* end_;
};

}  // namespace clic::fuzz
