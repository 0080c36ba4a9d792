// Writing a Frame as files a person and the pipeline can read (BOP-style PNGs plus JSON).
#include <algorithm>
#include <cmath>
#include <filesystem>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "fge/core/error.h"
#include "fge/core/files.h"
#include "fge/core/json.h"
#include "fge/core/png.h"
#include "fge/raycast_sensor/sensor.h"

namespace fge::sensor {
namespace {

void write_png(const std::string& path, const cv::Mat& image) { png::write(path, png::view_of(image)); }

}  // namespace

Image<std::uint8_t> shaded_preview_bgr(const Frame& frame) {
  const int width = frame.depth_mm.width(), height = frame.depth_mm.height();
  Image<std::uint8_t> out(3 * width, height, 0);
  const double near = frame.config.working_range.near_mm, far = frame.config.working_range.far_mm;
  const Eigen::Vector3f light = Eigen::Vector3f(-0.3f, -0.4f, -1.0f).normalized();  // camera frame, from above-left
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      std::uint8_t* bgr = out.row(y) + 3 * x;
      if (!frame.valid(x, y)) {
        const bool seen = frame.ideal_depth_mm(x, y) > 0;  // hole in a surface (shadow...) vs nothing there
        bgr[0] = 0, bgr[1] = 0, bgr[2] = seen ? 110 : 30;
        continue;
      }
      // Lambert shading, darker with distance so stacked tops stand out from the floor.
      const float shade = std::max(0.0f, frame.normal(x, y).dot(light));
      const float closeness = std::clamp(static_cast<float>((far - frame.depth_mm(x, y)) / (far - near)), 0.0f, 1.0f);
      const float grey = std::clamp(30.0f + 225.0f * shade * (0.45f + 0.55f * closeness), 0.0f, 255.0f);
      const bool was_filled = !frame.filled.empty() && frame.filled(x, y);  // hole-filled: tinted blue
      bgr[0] = static_cast<std::uint8_t>(grey);
      bgr[1] = bgr[2] = static_cast<std::uint8_t>(was_filled ? 0.7f * grey : grey);
    }
  }
  return out;
}

void write_frame(const Frame& frame, const std::string& directory) {
  namespace fs = std::filesystem;
  create_directories(directory);
  const int width = frame.depth_mm.width(), height = frame.depth_mm.height();
  if (width == 0 || height == 0) throw Error(directory, "frame is empty");
  const fs::path dir(directory);

  Image<std::uint16_t> encoded = encode_depth16(frame.depth_mm, frame.camera.depth_scale, &frame.valid);
  const cv::Mat depth16(height, width, CV_16UC1, encoded.data());
  cv::Mat valid(height, width, CV_8UC1), ids(height, width, CV_16UC1), depth8(height, width, CV_8UC1);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      const bool ok = frame.valid(x, y) != 0;
      depth8.at<std::uint8_t>(y, x) = ok ? encode_depth8(frame.depth_mm(x, y), frame.config.working_range) : 0;
      valid.at<std::uint8_t>(y, x) = ok ? 255 : 0;
      ids.at<std::uint16_t>(y, x) = frame.instance_id(x, y);
    }
  }
  write_png((dir / "depth.png").string(), depth16);
  if (frame.config.quantisation == Quantisation::depth8) write_png((dir / "depth8.png").string(), depth8);
  write_png((dir / "valid.png").string(), valid);
  write_png((dir / "instance.png").string(), ids);
  Image<std::uint8_t> preview = shaded_preview_bgr(frame);
  write_png((dir / "preview.png").string(), cv::Mat(height, width, CV_8UC3, preview.data()));
  save_camera(frame.camera, (dir / "camera.json").string());

  json::write_file((dir / "sensor.json").string(), {{"sensor", to_json(frame.config)}, {"seed", frame.seed}});
}

}  // namespace fge::sensor
