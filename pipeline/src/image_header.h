#pragma once
// Image headers read before any decoder sees the file: the depth loader's first line of defence.
// A corrupt or hostile file of a few bytes can declare 2^30 pixels, which OpenCV allows (found by
// fuzz_depth_tiff: a 6.6 GB allocation), and cv::imdecode picks its codec from the content, so a
// ".tiff" holding a JPEG 2000 stream was decoded as one. declared_size checks that the file is
// what its extension says and returns the size its header declares, without allocating for it.
// PNG (chunk list, then IHDR), TIFF and BigTIFF (first IFD), OpenEXR (dataWindow).

#include <cstdint>
#include <string>
#include <vector>

namespace fge::pipeline {

struct DeclaredSize {
  std::uint64_t width = 0, height = 0, samples = 1;  // samples: per pixel, when the header says
};

// ext is lower-case with its dot (".png", ".tif", ".tiff", ".exr"). Throws fge::Error naming path
// for a file that is truncated, not of that format, or lacks the size.
DeclaredSize declared_size(const std::vector<char>& bytes, const std::string& ext, const std::string& path);

}  // namespace fge::pipeline
