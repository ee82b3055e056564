// PNG images: an 8-bit RGB encoder (zlib deflate + crc32, no other library) and a decoder for
// the tests and tools that read screenshots back (8-bit RGB / RGBA, non-interlaced).
#pragma once
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace coxa::report {

struct Image {
  int width = 0, height = 0;
  int channels = 3;                // 3 = RGB, 4 = RGBA
  std::vector<std::uint8_t> pixels;  // row-major, top row first, `channels` bytes a pixel
};

// The PNG file bytes of an RGB or RGBA image (filter 0 per row, deflate level 6).
std::string encode_png(const Image& image);

// Decodes a PNG file (bit depth 8, colour type 2 RGB or 6 RGBA, no interlace; every chunk's
// CRC checked). Throws InputError on anything else or a corrupt file.
Image decode_png(std::string_view bytes);

}  // namespace coxa::report
