#include "depth_input.h"

#include "fge/core/error.h"
#include "fge/pipeline/synthetic_scene.h"

namespace fge::cli {

DepthInput read_depth_input(const std::string& depth_path, const std::string& camera_path,
                            const pipeline::DepthInputConfig& config) {
  DepthInput in;
  if (depth_path.empty()) {
    if (!camera_path.empty()) throw Error("--camera", "given without --depth");
    const pipeline::SyntheticScene scene = pipeline::builtin_scene();
    in.camera = scene.camera;
    in.depth_mm = pipeline::render_depth(scene);
    in.source = "builtin";
    return in;
  }
  if (camera_path.empty()) throw Error("--camera", "required with --depth (BOP camera.json or a 3x3 matrix file)");
  in.camera = load_camera(camera_path);
  in.depth_mm = pipeline::load_depth(depth_path, in.camera, config);
  in.source = depth_path;
  return in;
}

}  // namespace fge::cli
