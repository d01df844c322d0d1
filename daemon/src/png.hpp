// SPDX-License-Identifier: Apache-2.0
// Minimal PNG writer for 8-bit grayscale frames (zlib only): what the offscreen display
// publishes in projector_frame_t (ENCODING_PNG), compact even at 1920x1080.
#pragma once

#include <cstdint>
#include <vector>

namespace bimprojd {

/// Encodes `gray` (width * height bytes, row-major) as a PNG; empty on failure.
std::vector<uint8_t> encode_png_gray8(const uint8_t* gray, int width, int height, int zlib_level = 1);

}  // namespace bimprojd
