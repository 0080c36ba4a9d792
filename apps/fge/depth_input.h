#pragma once
// The depth a command works on: a file with its camera, or (neither given) the built-in
// synthetic scene. Shared by the commands that take `--depth/--camera`.

#include <string>

#include "fge/core/camera.h"
#include "fge/core/image.h"
#include "fge/pipeline/depth_io.h"

namespace fge::cli {

struct DepthInput {
  CameraIntrinsics camera;
  Image<float> depth_mm;
  std::string source;  // the depth file, or "builtin"
};

// Throws fge::Error for --camera without --depth, --depth without --camera, or a bad file.
DepthInput read_depth_input(const std::string& depth_path, const std::string& camera_path,
                            const pipeline::DepthInputConfig& config);

}  // namespace fge::cli
