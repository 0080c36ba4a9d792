#pragma once
// Depth input (ALGORITHM.md section 1): whatever the file format, the pipeline receives z-depth
// along the optical axis in millimetres as float, with 0 meaning "no measurement".

#include <string>

#include <nlohmann/json_fwd.hpp>

#include "fge/core/camera.h"
#include "fge/core/depth_codec.h"
#include "fge/core/image.h"

namespace fge::pipeline {

struct DepthInputConfig {
  // 16-bit PNG: mm per unit; 0 = take depth_scale from the camera file.
  double depth_scale = 0.0;
  // 8-bit PNG: the working range its 255 levels span (core/depth_codec.h: 255 = near).
  WorkingRange range8{300.0, 400.0};
  // Float inputs (.npy, TIFF, EXR): "m" or "mm".
  std::string float_unit = "m";
  // Junk specks (specks.h), removed before the height map: regions of at most speck_max_px pixels
  // (0 = keep every pixel) standing in front of everything around them by more than speck_min_aspect
  // times their own width.
  int speck_max_px = 100;
  double speck_min_aspect = 20.0;
};

nlohmann::json to_json(const DepthInputConfig& c);
void from_json(const nlohmann::json& j, DepthInputConfig& c, const std::string& source);

// Reads a depth file by its extension: .png (16-bit: BOP scale; 8-bit: working range),
// .npy (float32/float64, C order, 2-D; or uint16 scaled like a PNG), .tif/.tiff/.exr (float,
// through OpenCV). Non-finite and non-positive values become 0 (invalid).
// Throws fge::Error naming `path` for a missing, unreadable, corrupt or truncated file, an
// unsupported pixel type, or an implausible unit (median valid depth outside 1 mm .. 100 m).
// When the camera has a size, the depth must have that size.
Image<float> load_depth(const std::string& path, const CameraIntrinsics& camera,
                        const DepthInputConfig& config);

// Writes depth in mm as a 16-bit PNG with `depth_scale` mm per unit (0 = invalid).
void save_depth_png16(const Image<float>& depth_mm, double depth_scale, const std::string& path);

}  // namespace fge::pipeline
