#include "image_header.h"

#include <algorithm>
#include <cstring>

#include "fge/core/error.h"

namespace fge::pipeline {
namespace {

// Walks a PNG's chunk list before libpng sees it, so a truncated or cut file gets our one-line
// error rather than libpng's own message on stderr.
void check_png_structure(const std::vector<char>& bytes, const std::string& path) {
  static const unsigned char signature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (bytes.size() < 8 || std::memcmp(bytes.data(), signature, 8) != 0)
    throw Error(path, "cannot decode image: not a PNG file (bad signature)");
  std::size_t pos = 8;
  while (true) {
    if (pos + 8 > bytes.size()) throw Error(path, "cannot decode image: truncated PNG (no IEND chunk)");
    const auto* b = reinterpret_cast<const unsigned char*>(bytes.data() + pos);
    const std::size_t length = (std::size_t{b[0]} << 24) | (std::size_t{b[1]} << 16) | (std::size_t{b[2]} << 8) | b[3];
    const std::string type(bytes.data() + pos + 4, 4);
    if (pos + 12 + length > bytes.size())
      throw Error(path, "cannot decode image: truncated PNG (chunk " + type + " runs past the end of the file)");
    pos += 12 + length;
    if (type == "IEND") return;
  }
}

// An unsigned integer of `bytes` bytes at pos, or an error naming `what` when the file ends first.
std::uint64_t read_uint(const std::vector<char>& b, std::size_t pos, int bytes, bool big_endian,
                        const std::string& path, const char* what) {
  if (pos > b.size() || std::size_t(bytes) > b.size() - pos)
    throw Error(path, std::string("cannot decode image: truncated header (") + what + ")");
  std::uint64_t v = 0;
  for (int i = 0; i < bytes; ++i) {
    const std::uint64_t byte = static_cast<unsigned char>(b[pos + (big_endian ? i : bytes - 1 - i)]);
    v = (v << 8) | byte;
  }
  return v;
}

DeclaredSize png_declared_size(const std::vector<char>& b, const std::string& path) {
  // check_png_structure has run: the signature, then the first chunk's length and type.
  if (b.size() < 33 || std::memcmp(b.data() + 12, "IHDR", 4) != 0)
    throw Error(path, "cannot decode image: the PNG does not start with its IHDR chunk");
  const std::uint64_t colour = static_cast<unsigned char>(b[25]);
  const std::uint64_t samples = colour == 0 || colour == 3 ? 1 : colour == 4 ? 2 : colour == 2 ? 3 : 4;
  return {read_uint(b, 16, 4, true, path, "IHDR"), read_uint(b, 20, 4, true, path, "IHDR"), samples};
}

DeclaredSize tiff_declared_size(const std::vector<char>& b, const std::string& path) {
  if (b.size() < 8 || !((b[0] == 'I' && b[1] == 'I') || (b[0] == 'M' && b[1] == 'M')))
    throw Error(path, "cannot decode image: not a TIFF file (bad byte-order mark)");
  const bool big = b[0] == 'M';
  const std::uint64_t magic = read_uint(b, 2, 2, big, path, "TIFF header");
  if (magic != 42 && magic != 43) throw Error(path, "cannot decode image: not a TIFF file (bad magic number)");
  const bool bigtiff = magic == 43;
  const int offset_bytes = bigtiff ? 8 : 4, count_bytes = bigtiff ? 8 : 2, entry_bytes = bigtiff ? 20 : 12;
  const std::uint64_t ifd = read_uint(b, bigtiff ? 8 : 4, offset_bytes, big, path, "TIFF header");
  const std::uint64_t entries = read_uint(b, ifd, count_bytes, big, path, "TIFF directory");
  DeclaredSize size;
  for (std::uint64_t e = 0; e < entries; ++e) {
    if (e > b.size() / entry_bytes) throw Error(path, "cannot decode image: truncated header (TIFF directory)");
    const std::size_t at = ifd + count_bytes + e * entry_bytes;
    const std::uint64_t tag = read_uint(b, at, 2, big, path, "TIFF directory");
    if (tag != 256 && tag != 257 && tag != 277) continue;  // ImageWidth, ImageLength, SamplesPerPixel
    const std::uint64_t type = read_uint(b, at + 2, 2, big, path, "TIFF directory");
    const int value_bytes = type == 3 ? 2 : type == 4 ? 4 : type == 16 ? 8 : 0;  // SHORT, LONG, LONG8
    if (value_bytes == 0) throw Error(path, "cannot decode image: TIFF size tag of unexpected type " + std::to_string(type));
    const std::uint64_t v = read_uint(b, at + 4 + offset_bytes, value_bytes, big, path, "TIFF directory");
    (tag == 256 ? size.width : tag == 257 ? size.height : size.samples) = v;
  }
  return size;
}

DeclaredSize exr_declared_size(const std::vector<char>& b, const std::string& path) {
  static const unsigned char magic[4] = {0x76, 0x2f, 0x31, 0x01};
  if (b.size() < 8 || std::memcmp(b.data(), magic, 4) != 0)
    throw Error(path, "cannot decode image: not an OpenEXR file (bad magic number)");
  std::size_t pos = 8;  // attributes: name\0 type\0 size value, until an empty name
  auto text = [&](const char* what) {
    const auto end = std::find(b.begin() + static_cast<std::ptrdiff_t>(std::min(pos, b.size())), b.end(), '\0');
    if (end == b.end()) throw Error(path, std::string("cannot decode image: truncated header (") + what + ")");
    std::string t(b.begin() + static_cast<std::ptrdiff_t>(pos), end);
    pos = static_cast<std::size_t>(end - b.begin()) + 1;
    return t;
  };
  while (true) {
    const std::string name = text("EXR attribute");
    if (name.empty()) break;
    const std::string type = text("EXR attribute");
    const std::uint64_t bytes = read_uint(b, pos, 4, false, path, "EXR attribute");
    pos += 4;
    if (name == "dataWindow" && type == "box2i" && bytes == 16) {
      auto coordinate = [&](int i) {
        return static_cast<std::int64_t>(static_cast<std::int32_t>(read_uint(b, pos + 4 * i, 4, false, path, "EXR dataWindow")));
      };
      const std::int64_t w = coordinate(2) - coordinate(0) + 1, h = coordinate(3) - coordinate(1) + 1;
      if (w <= 0 || h <= 0) throw Error(path, "cannot decode image: OpenEXR dataWindow is empty");
      return {std::uint64_t(w), std::uint64_t(h), 1};
    }
    if (bytes > b.size() - std::min(pos, b.size())) throw Error(path, "cannot decode image: truncated header (EXR attribute)");
    pos += bytes;
  }
  throw Error(path, "cannot decode image: OpenEXR header has no dataWindow");
}

}  // namespace

DeclaredSize declared_size(const std::vector<char>& bytes, const std::string& ext, const std::string& path) {
  if (ext == ".png") {
    check_png_structure(bytes, path);
    return png_declared_size(bytes, path);
  }
  if (ext == ".exr") return exr_declared_size(bytes, path);
  if (ext == ".tif" || ext == ".tiff") return tiff_declared_size(bytes, path);
  throw Error(path, "no header reader for '" + ext + "' files");
}

}  // namespace fge::pipeline
