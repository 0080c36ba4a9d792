#include "fge/datasets/generate.h"

#include "fge/core/error.h"
#include "fge/core/random.h"

namespace fge::datasets {

std::vector<Part> make_models(const DatasetConfig& config) {
  std::vector<Part> models;
  for (std::size_t i = 0; i < config.pile.parts.size(); ++i)
    models.push_back(make_part(config.pile.parts[i], derive_key(config.seed, kModelStream + i)));
  return models;
}

GeneratedScene generate_scene(const DatasetConfig& config, int scene_index) {
  config.validate("config");
  return generate_scene(config, make_models(config), scene_index);
}

GeneratedScene generate_scene(const DatasetConfig& config, const std::vector<Part>& models, int scene_index,
                              const GenerateOptions& options) {
  if (scene_index < 0) throw Error("scene " + std::to_string(scene_index), "scene index must be non-negative");
  GeneratedScene out;
  out.scene_index = scene_index;
  out.scene_key = derive_key(config.seed, static_cast<std::uint64_t>(scene_index));
  out.pile = pile_parts(config.pile, models, out.scene_key);
  out.scene = make_scene(config.pile.bin, models, out.pile);
  const Eigen::Isometry3d world_to_camera = config.sensor.camera_pose.inverse();
  for (const auto& part : out.pile.parts) out.model_to_camera.push_back(world_to_camera * part.pose.cast<double>());
  if (options.render) {
    sensor::SensorConfig sensor_config = config.sensor;
    sensor_config.threads = options.sensor_threads;
    out.frame = sensor::render(out.scene, sensor_config, derive_key(out.scene_key, kRenderStream));
  }
  return out;
}

}  // namespace fge::datasets
