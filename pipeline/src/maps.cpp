// Inspectable maps on disk (maps.h): .npy arrays and false-colour PNGs of every recorded map.

#include "fge/pipeline/maps.h"

#include <algorithm>
#include <bit>
#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>

#include "fge/core/error.h"
#include "fge/core/json.h"
#include "fge/core/png.h"

namespace fge::pipeline {
namespace {

namespace fs = std::filesystem;

template <class T>
const char* npy_type();
template <>
const char* npy_type<std::uint8_t>() { return "u1"; }
template <>
const char* npy_type<std::int32_t>() { return "i4"; }
template <>
const char* npy_type<float>() { return "f4"; }

template <class T>
void write_npy_stack(const std::string& path, const std::vector<Image<T>>& images, bool squeeze) {
  const Size size = images.empty() ? Size{} : images.front().size();
  for (const Image<T>& image : images)
    if (!(image.size() == size)) throw Error(path, "the maps of one array differ in size");
  const char order = std::endian::native == std::endian::little ? '<' : '>';
  std::string shape = std::to_string(size.height) + ", " + std::to_string(size.width);
  if (!(squeeze && images.size() == 1)) shape = std::to_string(images.size()) + ", " + shape;
  std::string header = std::string("{'descr': '") + (sizeof(T) == 1 ? '|' : order) + npy_type<T>() +
                       "', 'fortran_order': False, 'shape': (" + shape + "), }";
  // Magic (6) + version (2) + length (2) + header, padded with spaces to a multiple of 64, ending in '\n'.
  const std::size_t total = 10 + header.size() + 1;
  header.append((64 - total % 64) % 64, ' ');
  header.push_back('\n');
  std::ofstream out(path, std::ios::binary);
  if (!out) throw Error(path, "cannot write");
  out.write("\x93NUMPY\x01\x00", 8);
  const std::uint16_t length = static_cast<std::uint16_t>(header.size());
  const char length_bytes[2] = {static_cast<char>(length & 0xff), static_cast<char>(length >> 8)};
  out.write(length_bytes, 2);
  out.write(header.data(), static_cast<std::streamsize>(header.size()));
  for (const Image<T>& image : images)
    out.write(reinterpret_cast<const char*>(image.data()),
              static_cast<std::streamsize>(image.pixels().size() * sizeof(T)));
  out.close();
  if (!out) throw Error(path, "error while writing");
}

void write_png(const fs::path& path, const cv::Mat& image) { png::write(path.string(), png::view_of(image)); }

// value / top on a 0..255 scale through viridis (top <= 0: all dark).
template <class T>
cv::Mat false_colour(const Image<T>& image, double top) {
  cv::Mat grey(image.height(), image.width(), CV_8U);
  for (int y = 0; y < image.height(); ++y)
    for (int x = 0; x < image.width(); ++x) {
      const double v = top > 0 ? std::clamp(static_cast<double>(image(x, y)) / top, 0.0, 1.0) : 0.0;
      grey.at<std::uint8_t>(y, x) = static_cast<std::uint8_t>(std::lround(255.0 * v));
    }
  cv::Mat colour;
  cv::applyColorMap(grey, colour, cv::COLORMAP_VIRIDIS);
  return colour;
}

cv::Mat black_white(const Image<std::uint8_t>& image) {
  cv::Mat grey(image.height(), image.width(), CV_8U);
  for (int y = 0; y < image.height(); ++y)
    for (int x = 0; x < image.width(); ++x) grey.at<std::uint8_t>(y, x) = image(x, y) ? 255 : 0;
  return grey;
}

nlohmann::json rect_json(Rect r) { return {r.x, r.y, r.width, r.height}; }

void write_one(const CandidateMaps& m, const GripperModel& gripper, const fs::path& folder) {
  write_npy((folder / "W_t.npy").string(), std::vector{m.contact_region}, true);
  write_png(folder / "W_t.png", black_white(m.contact_region));
  if (!m.collision_region.empty()) {
    write_npy((folder / "W_c.npy").string(), std::vector{m.collision_region}, true);
    write_png(folder / "W_c.png", black_white(m.collision_region));
  }
  write_npy((folder / "T.npy").string(), m.contact_counts);
  if (!m.collision_counts.empty()) write_npy((folder / "C.npy").string(), m.collision_counts);
  write_npy((folder / "graspable.npy").string(), m.graspable);
  write_npy((folder / "G.npy").string(), m.graspability);
  for (std::size_t i = 0; i < m.contact_counts.size(); ++i) {
    const std::string n = std::to_string(i);
    write_png(folder / ("T_" + n + ".png"), false_colour(m.contact_counts[i], gripper.contact_area.at(i)));
    if (!m.collision_counts.empty()) {
      std::int32_t area = 0;
      for (std::uint8_t b : gripper.collision.at(i).pixels()) area += b;
      write_png(folder / ("C_" + n + ".png"), false_colour(m.collision_counts[i], area));
    }
    write_png(folder / ("graspable_" + n + ".png"), black_white(m.graspable[i]));
    write_png(folder / ("G_" + n + ".png"), false_colour(m.graspability[i], 1.0));
  }
}

}  // namespace

void write_npy(const std::string& path, const std::vector<Image<std::uint8_t>>& images, bool squeeze) {
  write_npy_stack(path, images, squeeze);
}
void write_npy(const std::string& path, const std::vector<Image<std::int32_t>>& images, bool squeeze) {
  write_npy_stack(path, images, squeeze);
}
void write_npy(const std::string& path, const std::vector<Image<float>>& images, bool squeeze) {
  write_npy_stack(path, images, squeeze);
}

void write_candidate_maps(const PipelineResult& result, const std::string& dir) {
  // Every evaluated candidate has maps when they were recorded (skipped ones never do).
  for (const CandidateGrasp& c : result.candidates)
    if (c.skipped.empty() && !c.maps)
      throw Error(dir, "the result holds no maps (plan with graspability.record_maps on)");
  const fs::path root(dir);
  std::error_code ec;
  fs::create_directories(root, ec);
  if (ec || !fs::is_directory(root)) throw Error(dir, "cannot create the maps directory");
  nlohmann::json index = nlohmann::json::array();
  for (const CandidateGrasp& c : result.candidates) {
    nlohmann::json entry{{"candidate", c.candidate}, {"found", c.found}, {"skipped", c.skipped}};
    if (c.maps) {
      const std::string name = "candidate_" + std::to_string(c.candidate);
      const fs::path folder = root / name;
      fs::create_directories(folder, ec);
      if (ec || !fs::is_directory(folder)) throw Error(folder.string(), "cannot create the folder");
      write_one(*c.maps, result.gripper, folder);
      entry["folder"] = name;
      entry["roi"] = rect_json(c.roi);
      entry["window"] = rect_json(c.maps->window);
      entry["thetas_rad"] = result.gripper.thetas;
      entry["contact_threshold"] = c.maps->contact_threshold;
      entry["counts_collision"] = !c.maps->collision_counts.empty();
      if (c.found) entry["peak"] = {{"pixel", {c.x, c.y}}, {"orientation", c.orientation}, {"score", c.score}};
    }
    index.push_back(entry);
  }
  const nlohmann::json doc{{"gripper", result.gripper.description.name},
                           {"orientations", result.gripper.orientations()},
                           {"gaussian_sigma_px", result.gaussian_sigma_px},
                           {"candidates", index}};
  const fs::path path = root / "maps.json";
  std::ofstream out(path);
  if (!out) throw Error(path.string(), "cannot write");
  out << json::dump(doc);
  out.close();
  if (!out) throw Error(path.string(), "error while writing");
}

}  // namespace fge::pipeline
