#include "report/png.hpp"

#include <zlib.h>

#include <cstdlib>
#include <cstring>

#include "coxa/error.hpp"

namespace coxa::report {

namespace {

void put_u32(std::string& out, std::uint32_t v) {
  for (int s = 24; s >= 0; s -= 8) out.push_back(static_cast<char>((v >> s) & 0xff));
}

std::uint32_t get_u32(std::string_view b, std::size_t at) {
  return (static_cast<std::uint32_t>(static_cast<unsigned char>(b[at])) << 24) |
         (static_cast<std::uint32_t>(static_cast<unsigned char>(b[at + 1])) << 16) |
         (static_cast<std::uint32_t>(static_cast<unsigned char>(b[at + 2])) << 8) |
         static_cast<std::uint32_t>(static_cast<unsigned char>(b[at + 3]));
}

void put_chunk(std::string& out, const char type[4], const std::string& data) {
  put_u32(out, static_cast<std::uint32_t>(data.size()));
  std::string body(type, 4);
  body += data;
  out += body;
  const uLong crc = crc32(0L, reinterpret_cast<const Bytef*>(body.data()),
                          static_cast<uInt>(body.size()));
  put_u32(out, static_cast<std::uint32_t>(crc));
}

constexpr char kSignature[] = "\x89PNG\r\n\x1a\n";

int paeth(int a, int b, int c) {
  const int p = a + b - c, pa = std::abs(p - a), pb = std::abs(p - b), pc = std::abs(p - c);
  if (pa <= pb && pa <= pc) return a;
  return pb <= pc ? b : c;
}

}  // namespace

std::string encode_png(const Image& image) {
  if (image.width <= 0 || image.height <= 0 || (image.channels != 3 && image.channels != 4) ||
      image.pixels.size() != static_cast<std::size_t>(image.width) *
                                 static_cast<std::size_t>(image.height) *
                                 static_cast<std::size_t>(image.channels))
    throw IoError("encode_png: image size and pixel buffer do not match");
  const std::size_t row = static_cast<std::size_t>(image.width) * static_cast<std::size_t>(image.channels);
  std::string raw;
  raw.reserve((row + 1) * static_cast<std::size_t>(image.height));
  for (int y = 0; y < image.height; ++y) {
    raw.push_back('\0');  // filter type 0 (none)
    raw.append(reinterpret_cast<const char*>(image.pixels.data()) + static_cast<std::size_t>(y) * row, row);
  }
  uLongf packed_size = compressBound(static_cast<uLong>(raw.size()));
  std::string packed(packed_size, '\0');
  if (compress2(reinterpret_cast<Bytef*>(packed.data()), &packed_size,
                reinterpret_cast<const Bytef*>(raw.data()), static_cast<uLong>(raw.size()), 6) != Z_OK)
    throw IoError("encode_png: deflate failed");
  packed.resize(packed_size);

  std::string out(kSignature, 8);
  std::string ihdr;
  put_u32(ihdr, static_cast<std::uint32_t>(image.width));
  put_u32(ihdr, static_cast<std::uint32_t>(image.height));
  ihdr.push_back(8);                                     // bit depth
  ihdr.push_back(image.channels == 3 ? 2 : 6);           // colour type
  ihdr.push_back(0);                                     // deflate
  ihdr.push_back(0);                                     // adaptive filtering
  ihdr.push_back(0);                                     // no interlace
  put_chunk(out, "IHDR", ihdr);
  put_chunk(out, "IDAT", packed);
  put_chunk(out, "IEND", "");
  return out;
}

Image decode_png(std::string_view b) {
  if (b.size() < 8 || std::memcmp(b.data(), kSignature, 8) != 0)
    throw InputError("not a PNG file (bad signature)");
  Image img;
  int depth = 0, colour = -1, interlace = 0;
  std::string packed;
  std::size_t at = 8;
  bool ended = false;
  while (!ended) {
    if (at + 12 > b.size()) throw InputError("PNG: truncated chunk");
    const std::uint32_t len = get_u32(b, at);
    if (at + 12 + len > b.size()) throw InputError("PNG: truncated chunk");
    const std::string_view type = b.substr(at + 4, 4);
    const std::string_view data = b.substr(at + 8, len);
    const uLong crc = crc32(0L, reinterpret_cast<const Bytef*>(b.data() + at + 4), len + 4);
    if (static_cast<std::uint32_t>(crc) != get_u32(b, at + 8 + len))
      throw InputError("PNG: CRC mismatch in chunk " + std::string(type));
    if (type == "IHDR") {
      if (len != 13) throw InputError("PNG: bad IHDR");
      img.width = static_cast<int>(get_u32(data, 0));
      img.height = static_cast<int>(get_u32(data, 4));
      depth = static_cast<unsigned char>(data[8]);
      colour = static_cast<unsigned char>(data[9]);
      interlace = static_cast<unsigned char>(data[12]);
    } else if (type == "IDAT") {
      packed.append(data);
    } else if (type == "IEND") {
      ended = true;
    }
    at += 12 + len;
  }
  if (depth != 8 || (colour != 2 && colour != 6) || interlace != 0)
    throw InputError("PNG: only 8-bit RGB/RGBA, non-interlaced images are read");
  img.channels = colour == 2 ? 3 : 4;
  const std::size_t row = static_cast<std::size_t>(img.width) * static_cast<std::size_t>(img.channels);
  std::string raw((row + 1) * static_cast<std::size_t>(img.height), '\0');
  uLongf raw_size = static_cast<uLongf>(raw.size());
  if (uncompress(reinterpret_cast<Bytef*>(raw.data()), &raw_size,
                 reinterpret_cast<const Bytef*>(packed.data()), static_cast<uLong>(packed.size())) != Z_OK ||
      raw_size != raw.size())
    throw InputError("PNG: corrupt image data");
  img.pixels.assign(row * static_cast<std::size_t>(img.height), 0);
  const int bpp = img.channels;
  for (int y = 0; y < img.height; ++y) {
    const auto filter = static_cast<unsigned char>(raw[static_cast<std::size_t>(y) * (row + 1)]);
    const auto* src = reinterpret_cast<const std::uint8_t*>(raw.data()) + static_cast<std::size_t>(y) * (row + 1) + 1;
    std::uint8_t* dst = img.pixels.data() + static_cast<std::size_t>(y) * row;
    const std::uint8_t* up = y > 0 ? dst - row : nullptr;
    for (std::size_t x = 0; x < row; ++x) {
      const int a = x >= static_cast<std::size_t>(bpp) ? dst[x - static_cast<std::size_t>(bpp)] : 0;
      const int u = up ? up[x] : 0;
      const int c = up && x >= static_cast<std::size_t>(bpp) ? up[x - static_cast<std::size_t>(bpp)] : 0;
      int v = src[x];
      switch (filter) {
        case 0: break;
        case 1: v += a; break;
        case 2: v += u; break;
        case 3: v += (a + u) / 2; break;
        case 4: v += paeth(a, u, c); break;
        default: throw InputError("PNG: unknown filter type");
      }
      dst[x] = static_cast<std::uint8_t>(v & 0xff);
    }
  }
  return img;
}

}  // namespace coxa::report
