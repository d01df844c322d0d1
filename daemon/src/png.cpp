// SPDX-License-Identifier: Apache-2.0
#include "png.hpp"

#include <zlib.h>

#include <cstring>

namespace bimprojd {
namespace {

void put32(std::vector<uint8_t>& o, uint32_t v) {
  for (int s = 24; s >= 0; s -= 8) o.push_back(static_cast<uint8_t>(v >> s));
}

void chunk(std::vector<uint8_t>& o, const char type[4], const uint8_t* data, size_t n) {
  put32(o, static_cast<uint32_t>(n));
  const size_t start = o.size();
  o.insert(o.end(), type, type + 4);
  if (n) o.insert(o.end(), data, data + n);
  put32(o, static_cast<uint32_t>(crc32(0, o.data() + start, static_cast<uInt>(n + 4))));
}

}  // namespace

std::vector<uint8_t> encode_png_gray8(const uint8_t* gray, int width, int height, int zlib_level) {
  if (!gray || width <= 0 || height <= 0) return {};
  // Filter type 0 (none) on every row: the frames are mostly flat black, which deflate
  // handles well without PNG's predictors.
  const size_t row = static_cast<size_t>(width) + 1;
  std::vector<uint8_t> raw(row * static_cast<size_t>(height));
  for (int y = 0; y < height; ++y) {
    raw[y * row] = 0;
    std::memcpy(&raw[y * row + 1], gray + static_cast<size_t>(y) * width, static_cast<size_t>(width));
  }
  uLongf zn = compressBound(static_cast<uLong>(raw.size()));
  std::vector<uint8_t> z(zn);
  if (compress2(z.data(), &zn, raw.data(), static_cast<uLong>(raw.size()), zlib_level) != Z_OK) return {};
  z.resize(zn);
  std::vector<uint8_t> o = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  uint8_t ihdr[13];
  for (int i = 0; i < 4; ++i) {
    ihdr[i] = static_cast<uint8_t>(static_cast<uint32_t>(width) >> (24 - 8 * i));
    ihdr[4 + i] = static_cast<uint8_t>(static_cast<uint32_t>(height) >> (24 - 8 * i));
  }
  ihdr[8] = 8;  // bit depth
  ihdr[9] = 0;  // grayscale
  ihdr[10] = ihdr[11] = ihdr[12] = 0;
  chunk(o, "IHDR", ihdr, sizeof ihdr);
  chunk(o, "IDAT", z.data(), z.size());
  chunk(o, "IEND", nullptr, 0);
  return o;
}

}  // namespace bimprojd
