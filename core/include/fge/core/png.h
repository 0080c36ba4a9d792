#pragma once
// The one PNG writer (libpng), for every image fge writes: depth and instance maps, BOP masks,
// graspability maps, overlays, previews and charts. Fixed encoder settings, so the bytes (not
// only the pixels) repeat run to run. Images are read back with OpenCV.

#include <cstddef>
#include <string>

namespace fge::png {

// Pixels in memory: `channels` of 1 (grey), 3 (blue, green, red: OpenCV's order) or 4 (BGRA), each
// of `bit_depth` 8 or 16 (host byte order), rows `stride` bytes apart. A cv::Mat `m` is
// view_of(m) below.
struct View {
  const void* data = nullptr;
  int width = 0;
  int height = 0;
  int channels = 1;
  int bit_depth = 8;
  std::size_t stride = 0;
};

// The view of an OpenCV matrix (any type with cv::Mat's data, cols, rows, channels(), elemSize1()
// and step; core itself does not depend on OpenCV).
template <class Mat>
View view_of(const Mat& m) {
  return {m.data, m.cols, m.rows, m.channels(), static_cast<int>(m.elemSize1() * 8), static_cast<std::size_t>(m.step)};
}

// Row filters: libpng's adaptive search shrinks depth maps and pictures; masks (mostly one
// value) gain nothing from it and encode several times faster without.
enum class Filter { adaptive, none };

// The PNG file's bytes. Throws fge::Error naming `what` for an unsupported view or a failure.
std::string encode(const View& image, const std::string& what, Filter filter = Filter::adaptive);

// encode() written to `path` (its folder must exist); errors name the path.
void write(const std::string& path, const View& image, Filter filter = Filter::adaptive);

}  // namespace fge::png
