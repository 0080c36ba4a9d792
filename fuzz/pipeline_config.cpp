// Pipeline configuration (pipeline/pipeline.h): load_pipeline_config and validate, a JSON round
// trip, then the whole pipeline with that configuration on a small synthetic frame for both
// kinds of gripper, as `fge grasp --config` would run it. Orientations are capped at 16 for the
// run (not for the checks) so that one input stays cheap.

#include <algorithm>

#include <nlohmann/json.hpp>

#include "fge/pipeline/grippers/two_finger.h"
#include "fge/pipeline/grippers/vacuum.h"
#include "fge/pipeline/pipeline.h"
#include "fge/pipeline/synthetic_scene.h"
#include "fuzz_input.h"

namespace {

using namespace fge::pipeline;

struct Frame {
  fge::CameraIntrinsics camera;
  fge::Image<float> depth;
};

const Frame& frame() {
  static const Frame f = [] {
    SyntheticScene scene;
    scene.camera.fx = scene.camera.fy = 80.0;
    scene.camera.cx = 31.5;
    scene.camera.cy = 23.5;
    scene.camera.width = 64;
    scene.camera.height = 48;
    scene.camera.depth_scale = 0.1;
    SyntheticObject box;
    box.x_mm = -40;
    box.length_mm = 50;
    box.width_mm = 30;
    box.height_mm = 20;
    SyntheticObject cylinder;
    cylinder.kind = SyntheticObject::Kind::cylinder;
    cylinder.x_mm = 40;
    cylinder.y_mm = 20;
    cylinder.length_mm = 60;
    cylinder.width_mm = 25;
    cylinder.angle_rad = 0.5;
    scene.objects = {box, cylinder};
    return Frame{scene.camera, render_depth(scene)};
  }();
  return f;
}

GripperDescription two_finger() { return two_finger_gripper({.opening_mm = 24, .finger_width_mm = 10, .finger_thickness_mm = 5}, 8); }

GripperDescription vacuum() { return vacuum_gripper({.pad_diameter_mm = 12}); }

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = fge::fuzz::write_scratch("config.json", data, size);
  fge::fuzz::expect_only_fge_errors([&] {
    PipelineConfig config = load_pipeline_config(path);
    validate(config);
    PipelineConfig back;
    from_json(to_json(config), back, "round trip");
    fge::fuzz::require(to_json(back) == to_json(config), "configuration survives a JSON round trip");
    config.graspability.orientations = std::min(config.graspability.orientations, 16);
    for (const GripperDescription& g : {two_finger(), vacuum()}) {
      const PipelineResult r = run_pipeline(frame().depth, frame().camera, g, config);
      for (std::size_t k = 1; k < r.grasps.size(); ++k)
        fge::fuzz::require(r.grasps[k - 1].score >= r.grasps[k].score, "grasps are ranked best first");
    }
  });
  return 0;
}
