// Issue 11: the noise the front end estimates from a generated frame (a physics pile rendered by
// the structured-light sensor, 16-bit quantised) against the noise the sensor was configured with,
// at several levels of its noise model (0.5x to 4x the default decoding sigma).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "fge/datasets/generate.h"
#include "fge/pipeline/noise.h"

namespace fge::analysis {
namespace {

// The depth noise the sensor's model gives on a surface facing the camera at depth z: a decoding
// error of sigma_u projector columns moves the triangulated depth by sigma_u z^2 / (f_p b).
double configured_sigma_mm(const sensor::SensorConfig& s, double z_mm) {
  const Eigen::Vector3d baseline = s.projector.pose.translation() - s.camera_pose.translation();
  return s.noise.decoding_sigma_px * z_mm * z_mm / (s.projector.fx() * baseline.norm());
}

TEST(FrameNoise, Estimate_matches_the_configured_sensor_noise_within_20_percent) {
  datasets::DatasetConfig config;
  config.seed = 11;
  config.pile.count = 8;
  config.pile.parts = {{.kind = "box"}, {.kind = "nut"}};
  const std::vector<datasets::Part> models = datasets::make_models(config);
  datasets::GenerateOptions options;
  options.render = false;
  const datasets::GeneratedScene scene = datasets::generate_scene(config, models, 0, options);
  const sensor::Sensor sensor(scene.scene);
  const double floor_depth = config.sensor.camera_pose.translation().z();  // the floor's top is z = 0
  for (const double scale : {0.5, 1.0, 2.0, 4.0}) {
    sensor::SensorConfig s = config.sensor;
    s.noise.decoding_sigma_px *= scale;
    const sensor::Frame frame = sensor.render(s, 7);
    const pipeline::NoiseEstimate e = pipeline::estimate_noise(frame.depth_mm, frame.camera, {});
    ASSERT_TRUE(e.valid) << e.message;
    EXPECT_NEAR(e.quantisation_step_mm, s.camera.depth_scale, 1e-3) << "noise x" << scale;
    // Configured: the model's sigma plus the 16-bit quantisation's own scatter.
    const double model = configured_sigma_mm(s, floor_depth);
    const double configured = std::hypot(model, s.camera.depth_scale / std::sqrt(12.0));
    const double estimated = e.sigma_at(floor_depth);
    EXPECT_NEAR(estimated, configured, 0.2 * configured) << "noise x" << scale << ": model " << model << " mm";
    std::printf("noise x%.1f at %.0f mm: estimated %.3f mm, configured %.3f mm (model %.3f, 16-bit step %.2f)\n",
                scale, floor_depth, estimated, configured, model, e.quantisation_step_mm);
  }
}

}  // namespace
}  // namespace fge::analysis
