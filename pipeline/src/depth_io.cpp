#include "fge/pipeline/depth_io.h"

#include <algorithm>
#include <cctype>
#include <cstdint>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <span>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "fge/core/error.h"
#include "fge/core/json.h"
#include "fge/core/png.h"
#include "fge/core/stats.h"
#include "image_header.h"

namespace fge::pipeline {
namespace {

std::string lower_extension(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext;
}

std::vector<char> read_file_bytes(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw Error(path, "depth file does not exist");
  if (std::filesystem::is_directory(path, ec)) throw Error(path, "is a directory, not a depth file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path, "cannot open depth file");
  std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (bytes.empty()) throw Error(path, "depth file is empty");
  return bytes;
}

double unit_to_mm(const std::string& unit, const std::string& path) {
  if (unit == "m") return 1000.0;
  if (unit == "mm") return 1.0;
  throw Error(path, "float depth unit must be \"m\" or \"mm\", not \"" + unit + "\"");
}

// A depth in mm as stored, or 0 (no measurement) for NaN, 0, negatives and what no float holds:
// a float32 depth in metres near FLT_MAX is finite as a double in mm but infinite as a float
// (found by the depth_npy fuzz target; DepthIo.A_depth_beyond_float_range_is_no_measurement).
float sanitize(double depth_mm) {
  return (depth_mm > 0.0 && depth_mm <= std::numeric_limits<float>::max()) ? static_cast<float>(depth_mm) : 0.0f;
}

// The .npy header is a Python dict literal, e.g. {'descr': '<f4', 'fortran_order': False,
// 'shape': (480, 640), }. It is read by a linear scan: std::regex recurses once per character it
// matches, so a crafted header with a long run of spaces overflowed the stack.
std::size_t skip_spaces(const std::string& text, std::size_t p) {
  while (p < text.size() && std::isspace(static_cast<unsigned char>(text[p]))) ++p;
  return p;
}

// Where the value of 'key' starts (after the colon and any spaces); npos when the key is absent.
std::size_t npy_value(const std::string& header, const char* key) {
  const std::string quoted = std::string("'") + key + "'";
  const std::size_t at = header.find(quoted);
  if (at == std::string::npos) return std::string::npos;
  const std::size_t colon = skip_spaces(header, at + quoted.size());
  if (colon >= header.size() || header[colon] != ':') return std::string::npos;
  return skip_spaces(header, colon + 1);
}

std::string npy_descr(const std::string& header, const std::string& path) {
  const std::size_t p = npy_value(header, "descr");
  const std::size_t close = p < header.size() && header[p] == '\'' ? header.find('\'', p + 1) : std::string::npos;
  if (close == std::string::npos) throw Error(path, ".npy header has no dtype");
  return header.substr(p + 1, close - p - 1);
}

// True or False as written; anything else is a corrupt header.
bool npy_fortran_order(const std::string& header, const std::string& path) {
  const std::size_t p = npy_value(header, "fortran_order");
  if (p != std::string::npos && header.compare(p, 4, "True") == 0) return true;
  if (p != std::string::npos && header.compare(p, 5, "False") == 0) return false;
  throw Error(path, ".npy header has no fortran_order True or False");
}

// (rows, cols) of a 2-D shape such as (480, 640) or (480, 640,).
std::pair<int, int> npy_shape(const std::string& header, const std::string& path) {
  std::size_t p = npy_value(header, "shape");
  if (p >= header.size() || header[p] != '(') throw Error(path, ".npy array must be 2-D (height, width)");
  std::vector<std::string> dims;
  p = skip_spaces(header, p + 1);
  while (p < header.size() && std::isdigit(static_cast<unsigned char>(header[p]))) {
    const std::size_t first = p;
    while (p < header.size() && std::isdigit(static_cast<unsigned char>(header[p]))) ++p;
    dims.push_back(header.substr(first, p - first));
    p = skip_spaces(header, p);
    if (p < header.size() && header[p] == ',') p = skip_spaces(header, p + 1);
  }
  if (p >= header.size() || header[p] != ')' || dims.size() != 2)
    throw Error(path, ".npy array must be 2-D (height, width)");
  long long n[2];
  for (int k = 0; k < 2; ++k) {
    if (dims[k].size() > 6) throw Error(path, ".npy array has an unusable shape");
    n[k] = std::stoll(dims[k]);  // at most 6 digits: no overflow
    if (n[k] <= 0 || n[k] > 100000) throw Error(path, ".npy array has an unusable shape");
  }
  return {static_cast<int>(n[0]), static_cast<int>(n[1])};
}

// A minimal reader for NumPy's .npy format (versions 1-3): a magic string, a header dict giving
// dtype, order and shape, then the raw array.
Image<float> read_npy(const std::string& path, double float_to_mm, double uint16_scale) {
  const std::vector<char> bytes = read_file_bytes(path);
  if (bytes.size() < 10 || std::memcmp(bytes.data(), "\x93NUMPY", 6) != 0)
    throw Error(path, "not a .npy file (bad magic)");
  const int major = static_cast<unsigned char>(bytes[6]);
  std::size_t header_len = 0, offset = 0;
  if (major == 1) {
    header_len = static_cast<unsigned char>(bytes[8]) | (static_cast<unsigned char>(bytes[9]) << 8);
    offset = 10;
  } else if (major == 2 || major == 3) {
    if (bytes.size() < 12) throw Error(path, "truncated .npy header");
    for (int k = 0; k < 4; ++k) header_len |= static_cast<std::size_t>(static_cast<unsigned char>(bytes[8 + k])) << (8 * k);
    offset = 12;
  } else {
    throw Error(path, "unsupported .npy version " + std::to_string(major));
  }
  if (offset + header_len > bytes.size()) throw Error(path, "truncated .npy header");
  const std::string header(bytes.data() + offset, header_len);
  const std::string descr = npy_descr(header, path);
  if (npy_fortran_order(header, path)) throw Error(path, "Fortran-ordered .npy arrays are not supported; save with C order");
  const auto [rows, cols] = npy_shape(header, path);
  std::size_t item = 0;
  if (descr == "<f4") item = 4;
  else if (descr == "<f8") item = 8;
  else if (descr == "<u2") item = 2;
  else throw Error(path, "unsupported .npy dtype '" + descr + "' (use float32, float64 or uint16)");
  const std::size_t data_offset = offset + header_len;
  const std::size_t need = static_cast<std::size_t>(rows) * static_cast<std::size_t>(cols) * item;
  if (bytes.size() - data_offset < need)
    throw Error(path, "truncated .npy data: " + std::to_string(bytes.size() - data_offset) + " of " +
                          std::to_string(need) + " bytes");
  Image<float> depth(static_cast<int>(cols), static_cast<int>(rows));
  const char* src = bytes.data() + data_offset;
  for (std::size_t k = 0; k < depth.pixels().size(); ++k) {
    double v;
    if (item == 4) {
      float f;
      std::memcpy(&f, src + 4 * k, 4);
      v = f * float_to_mm;
    } else if (item == 8) {
      std::memcpy(&v, src + 8 * k, 8);
      v *= float_to_mm;
    } else {
      std::uint16_t u;
      std::memcpy(&u, src + 2 * k, 2);
      v = u * uint16_scale;
    }
    depth.pixels()[k] = sanitize(v);
  }
  return depth;
}

// The one message for a depth image whose size is not the camera's, checked from the header
// before decoding and (for .npy, which has no header check) after it.
Error size_mismatch(const std::string& path, std::uint64_t width, std::uint64_t height, const CameraIntrinsics& camera) {
  return Error(path, "depth image is " + std::to_string(width) + "x" + std::to_string(height) +
                         " but the camera file says " + std::to_string(camera.width) + "x" +
                         std::to_string(camera.height));
}

// Rejects, before decoding, a file whose header declares another size than the camera's (when
// the camera gives one), more than kMaxDepthPixels pixels, or more than one sample per pixel.
void check_declared_size(const std::vector<char>& bytes, const std::string& ext, const CameraIntrinsics& camera,
                         const std::string& path) {
  const DeclaredSize d = declared_size(bytes, ext, path);
  const std::string declared = std::to_string(d.width) + "x" + std::to_string(d.height);
  if (d.width == 0 || d.height == 0) throw Error(path, "cannot decode image: its header declares a size of " + declared);
  if ((camera.width > 0 && d.width != std::uint64_t(camera.width)) ||
      (camera.height > 0 && d.height != std::uint64_t(camera.height)))
    throw size_mismatch(path, d.width, d.height, camera);
  constexpr std::uint64_t kMaxDepthPixels = std::uint64_t{1} << 26;  // 8192 x 8192: beyond any depth sensor
  if (d.width > kMaxDepthPixels || d.height > kMaxDepthPixels || d.width * d.height > kMaxDepthPixels)
    throw Error(path, "cannot decode image: its header declares " + declared + " pixels, more than the " +
                          std::to_string(kMaxDepthPixels) + " a depth map may have");
  if (d.samples != 1)
    throw Error(path, "depth image must have one channel, this one has " + std::to_string(d.samples));
}

Image<float> read_with_opencv(const std::string& path, const CameraIntrinsics& camera,
                              const DepthInputConfig& config, const std::string& ext) {
  const std::vector<char> bytes = read_file_bytes(path);
  check_declared_size(bytes, ext, camera, path);
  // OpenCV 4.6 decodes OpenEXR only when this is set before its first use (off by default
  // because of past security issues in the codec); a depth map is a trusted input here.
  if (ext == ".exr") setenv("OPENCV_IO_ENABLE_OPENEXR", "1", 0);
  cv::Mat raw;
  try {
    raw = cv::imdecode(cv::Mat(1, static_cast<int>(bytes.size()), CV_8UC1, const_cast<char*>(bytes.data())),
                       cv::IMREAD_ANYDEPTH | cv::IMREAD_ANYCOLOR);
  } catch (const cv::Exception& e) {
    throw Error(path, std::string("cannot decode image: ") + e.what());
  }
  if (raw.empty()) throw Error(path, "cannot decode image (corrupt, truncated or not a " + ext + " file)");
  if (raw.channels() != 1)
    throw Error(path, "depth image must have one channel, this one has " + std::to_string(raw.channels()));
  Image<float> depth(raw.cols, raw.rows);
  auto fill = [&](auto to_mm) {
    for (int y = 0; y < raw.rows; ++y)
      for (int x = 0; x < raw.cols; ++x) depth(x, y) = sanitize(to_mm(x, y));
  };
  switch (raw.depth()) {
    case CV_16U: {
      const double scale = config.depth_scale > 0 ? config.depth_scale : camera.depth_scale;
      fill([&](int x, int y) { return decode_depth16(raw.at<std::uint16_t>(y, x), scale); });
      break;
    }
    case CV_8U:
      fill([&](int x, int y) { return decode_depth8(raw.at<std::uint8_t>(y, x), config.range8); });
      break;
    case CV_32F: {
      const double k = unit_to_mm(config.float_unit, path);
      fill([&](int x, int y) { return raw.at<float>(y, x) * k; });
      break;
    }
    case CV_64F: {
      const double k = unit_to_mm(config.float_unit, path);
      fill([&](int x, int y) { return raw.at<double>(y, x) * k; });
      break;
    }
    default:
      throw Error(path, "unsupported depth pixel type (use 8/16-bit unsigned or 32/64-bit float)");
  }
  return depth;
}

}  // namespace

nlohmann::json to_json(const DepthInputConfig& c) {
  return {{"depth_scale", c.depth_scale},
          {"range8_near_mm", c.range8.near_mm},
          {"range8_far_mm", c.range8.far_mm},
          {"float_unit", c.float_unit},
          {"speck_max_px", c.speck_max_px},
          {"speck_min_aspect", c.speck_min_aspect}};
}

void from_json(const nlohmann::json& j, DepthInputConfig& c, const std::string& source) {
  json::ObjectReader r(j, source, "depth");
  r.read("depth_scale", c.depth_scale)
      .read("range8_near_mm", c.range8.near_mm)
      .read("range8_far_mm", c.range8.far_mm)
      .read("float_unit", c.float_unit)
      .read("speck_max_px", c.speck_max_px)
      .read("speck_min_aspect", c.speck_min_aspect);
  r.finish();
}

Image<float> load_depth(const std::string& path, const CameraIntrinsics& camera,
                        const DepthInputConfig& config) {
  if (config.depth_scale < 0 || !std::isfinite(config.depth_scale))
    throw Error("--depth-scale", "must be a positive number of mm per unit");
  if (!(config.range8.far_mm > config.range8.near_mm) || !(config.range8.near_mm >= 0))
    throw Error("--range8", "the 8-bit working range needs 0 <= near < far");
  const std::string ext = lower_extension(path);
  Image<float> depth;
  if (ext == ".npy") {
    const double scale = config.depth_scale > 0 ? config.depth_scale : camera.depth_scale;
    depth = read_npy(path, unit_to_mm(config.float_unit, path), scale);
  } else if (ext == ".png" || ext == ".tif" || ext == ".tiff" || ext == ".exr") {
    depth = read_with_opencv(path, camera, config, ext);
  } else {
    throw Error(path, "unknown depth format '" + ext + "' (use .png, .npy, .tif, .tiff or .exr)");
  }
  if ((camera.width > 0 && depth.width() != camera.width) || (camera.height > 0 && depth.height() != camera.height))
    throw size_mismatch(path, std::uint64_t(depth.width()), std::uint64_t(depth.height()), camera);
  std::vector<float> valid;
  for (float v : depth.pixels())
    if (v > 0.0f) valid.push_back(v);
  if (valid.empty()) throw Error(path, "depth image has no valid pixel (all zero, NaN or negative)");
  const double median = median_in_place(std::span<float>(valid));
  if (median < 1.0 || median > 100000.0)
    throw Error(path, "median valid depth is " + std::to_string(median) +
                          " mm, which is implausible: check the depth unit or scale (--depth-unit, --depth-scale)");
  return depth;
}

void save_depth_png16(const Image<float>& depth_mm, double depth_scale, const std::string& path) {
  Image<std::uint16_t> encoded = encode_depth16(depth_mm, depth_scale);
  const cv::Mat out(encoded.height(), encoded.width(), CV_16UC1, encoded.data());
  png::write(path, png::view_of(out));
}

}  // namespace fge::pipeline
