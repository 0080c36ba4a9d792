#include "fge/core/png.h"

#include <bit>
#include <csetjmp>

#include <png.h>

#include "fge/core/error.h"
#include "fge/core/files.h"

namespace fge::png {

std::string encode(const View& image, const std::string& what, Filter filter) {
  const int c = image.channels, bits = image.bit_depth;
  if (!image.data || image.width <= 0 || image.height <= 0)
    throw Error(what, "PNG encoding needs a non-empty image");
  if (c != 1 && c != 3 && c != 4) throw Error(what, "PNG encoding needs 1, 3 or 4 channels, not " + std::to_string(c));
  if (bits != 8 && bits != 16) throw Error(what, "PNG encoding needs 8- or 16-bit channels, not " + std::to_string(bits));
  if (image.stride < std::size_t(image.width) * std::size_t(c * bits / 8))
    throw Error(what, "PNG encoding: row stride shorter than a row");
  struct Writer {
    png_structp png = nullptr;
    png_infop info = nullptr;
    ~Writer() { png_destroy_write_struct(&png, &info); }
  } w;
  std::string out;
  w.png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  if (w.png) w.info = png_create_info_struct(w.png);
  if (!w.png || !w.info) throw Error(what, "PNG encoding failed (out of memory)");
  if (setjmp(png_jmpbuf(w.png))) throw Error(what, "PNG encoding failed");
  png_set_write_fn(
      w.png, &out,
      [](png_structp p, png_bytep data, png_size_t n) {
        static_cast<std::string*>(png_get_io_ptr(p))->append(reinterpret_cast<const char*>(data), n);
      },
      [](png_structp) {});
  png_set_filter(w.png, PNG_FILTER_TYPE_BASE, filter == Filter::none ? PNG_FILTER_NONE : PNG_ALL_FILTERS);
  png_set_compression_level(w.png, 3);
  const int type = c == 1 ? PNG_COLOR_TYPE_GRAY : c == 3 ? PNG_COLOR_TYPE_RGB : PNG_COLOR_TYPE_RGB_ALPHA;
  png_set_IHDR(w.png, w.info, static_cast<png_uint_32>(image.width), static_cast<png_uint_32>(image.height), bits, type,
               PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_BASE, PNG_FILTER_TYPE_BASE);
  png_write_info(w.png, w.info);
  if (c > 1) png_set_bgr(w.png);
  if (bits == 16 && std::endian::native == std::endian::little) png_set_swap(w.png);  // PNG: 16-bit big-endian
  const auto* rows = static_cast<const unsigned char*>(image.data);
  for (int r = 0; r < image.height; ++r) png_write_row(w.png, const_cast<png_bytep>(rows + std::size_t(r) * image.stride));
  png_write_end(w.png, nullptr);
  return out;
}

void write(const std::string& path, const View& image, Filter filter) { write_file(path, encode(image, path, filter)); }

}  // namespace fge::png
