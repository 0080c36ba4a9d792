// The structured-light sensor on Embree 3: camera rays in 4x4 packets, then packets of occlusion
// rays from each hit point to the projector, then triangulation noise or a rendered Gray-code /
// phase-shift decode, edge effects, quantisation and optional hole filling.
#include "fge/raycast_sensor/sensor.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <mutex>
#include <numbers>
#include <thread>

#include <embree3/rtcore.h>
#include <pmmintrin.h>
#include <xmmintrin.h>

#include "fge/core/error.h"
#include "fge/core/random.h"

namespace fge::sensor {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr int kPacket = 16;       // rays per rtcIntersect16 / rtcOccluded16 packet: a 4x4 pixel block
constexpr int kBlock = 4;         // block side in pixels
constexpr int kTile = 16;         // tile side in pixels (the unit of work handed to a thread)
constexpr float kShadowOffsetMm = 0.01f;  // lifts shadow-ray origins off the surface they start on

// Random streams: one key per purpose, then one counter stream per pixel.
enum Stream : std::uint64_t { kDecodingNoise = 1, kEdgeDropout = 2, kIntensityNoise = 3 };

struct MeshData {
  RTCScene blas = nullptr;
  std::vector<Eigen::Vector3f> face_normals;  // unit, mesh frame (zero for degenerate triangles)
  std::string name;
};

struct InstanceData {
  int mesh = 0;
  Eigen::Matrix3f rotation = Eigen::Matrix3f::Identity();  // normals: mesh frame -> world
  std::uint16_t id = 0;
  RTCGeometry geometry = nullptr;
};

std::string mesh_label(std::size_t index, const TriangleMesh& mesh) {
  return "scene.meshes[" + std::to_string(index) + "]" + (mesh.name.empty() ? "" : " (" + mesh.name + ")");
}

void set_instance_transform(RTCGeometry geometry, const Eigen::Isometry3f& pose) {
  const Eigen::Matrix<float, 3, 4> m = pose.matrix().topRows<3>();  // Eigen is column-major, as Embree wants
  rtcSetGeometryTransform(geometry, 0, RTC_FORMAT_FLOAT3X4_COLUMN_MAJOR, m.data());
  rtcCommitGeometry(geometry);
}

// Sets flush-to-zero / denormals-are-zero for the calling thread and restores them on exit
// (Embree's traversal slows down badly on denormals).
class FlushDenormals {
 public:
  FlushDenormals() : ftz_(_MM_GET_FLUSH_ZERO_MODE()), daz_(_MM_GET_DENORMALS_ZERO_MODE()) {
    _MM_SET_FLUSH_ZERO_MODE(_MM_FLUSH_ZERO_ON);
    _MM_SET_DENORMALS_ZERO_MODE(_MM_DENORMALS_ZERO_ON);
  }
  ~FlushDenormals() {
    _MM_SET_FLUSH_ZERO_MODE(ftz_);
    _MM_SET_DENORMALS_ZERO_MODE(daz_);
  }

 private:
  unsigned ftz_, daz_;
};

// Everything a render needs, precomputed once per frame.
struct Setup {
  const SensorConfig& config;
  int width = 0, height = 0;
  int samples_per_side = 1;  // supersampling n
  int sample_count = 1;     // 1 (centre) + n*n sub-samples when n > 1
  std::vector<Eigen::Vector2f> sample_offsets = {};  // pixel offsets; [0] = centre
  Eigen::Matrix3f camera_rotation = Eigen::Matrix3f::Identity();               // camera -> world
  Eigen::Vector3f camera_centre = Eigen::Vector3f::Zero();
  Eigen::Matrix3f projector_rotation_t = Eigen::Matrix3f::Identity();  // world -> projector
  Eigen::Vector3f projector_centre = Eigen::Vector3f::Zero();
  double fxp = 0, fyp = 0, cxp = 0, cyp = 0;
  int projector_width = 0, projector_height = 0;
  // Triangulation: projector column plane normal n(u) = r0 - a(u) r2 (world), a = (u - cxp) / fxp.
  Eigen::Vector3d r0 = Eigen::Vector3d::Zero(), r2 = Eigen::Vector3d::Zero();
  double r0_dot_baseline = 0, r2_dot_baseline = 0;  // r0 . (P - C), r2 . (P - C)
  float cos_max_incidence = 0;
  std::uint64_t decoding_key = 0, dropout_key = 0, intensity_key = 0;
  int gray_bits = 1;
  double phase_attenuation = 1;  // fringe contrast left after projector blur

  // Depth along the camera axis of the camera ray with direction d (camera-frame z = 1) that meets
  // the plane of projector column u; NaN when the geometry is degenerate.
  double triangulate(double u, const Eigen::Vector3d& d) const {
    const double a = (u - cxp) / fxp;
    const double denominator = r0.dot(d) - a * r2.dot(d);
    if (std::abs(denominator) < 1e-12) return std::numeric_limits<double>::quiet_NaN();
    return (r0_dot_baseline - a * r2_dot_baseline) / denominator;
  }
};

struct Sample {
  float z = 0;  // camera-axis depth of the hit (= ray parameter, since directions have z = 1); 0 = miss
  float cos_camera = 0, cos_projector = 0;
  double u_projector = 0;  // continuous projector column of the hit
  Eigen::Vector3f normal_world = Eigen::Vector3f::Zero();  // facing the camera
  std::uint16_t id = 0;
  bool hit = false, backface = false, lit = false;
};

// A standard normal deviate from one counter draw, by inverting the normal CDF (Acklam's rational
// approximation, relative error < 1.2e-9): several times cheaper than Box-Muller's log/sqrt/cos.
inline double standard_normal(CounterRng& rng) {
  static constexpr double a[] = {-3.969683028665376e+01, 2.209460984245205e+02, -2.759285104469687e+02,
                                 1.383577518672690e+02, -3.066479806614716e+01, 2.506628277459239e+00};
  static constexpr double b[] = {-5.447609879822406e+01, 1.615858368580409e+02, -1.556989798598866e+02,
                                 6.680131188771972e+01, -1.328068155288572e+01};
  static constexpr double c[] = {-7.784894002430293e-03, -3.223964580411365e-01, -2.400758277161838e+00,
                                 -2.549732539343734e+00, 4.374664141464968e+00, 2.938163982698783e+00};
  static constexpr double d[] = {7.784695709041462e-03, 3.224671290700398e-01, 2.445134137142996e+00,
                                 3.754408661907416e+00};
  const double p = (static_cast<double>(rng.next_u64() >> 11) + 0.5) * 0x1.0p-53;  // (0, 1)
  constexpr double low = 0.02425;
  if (p < low || p > 1.0 - low) {
    const double q = std::sqrt(-2.0 * std::log(p < low ? p : 1.0 - p));
    const double x = (((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
                     ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1.0);
    return p < low ? x : -x;
  }
  const double q = p - 0.5, r = q * q;
  return (((((a[0] * r + a[1]) * r + a[2]) * r + a[3]) * r + a[4]) * r + a[5]) * q /
         (((((b[0] * r + b[1]) * r + b[2]) * r + b[3]) * r + b[4]) * r + 1.0);
}

// Gray-code bit k (0 = least significant) of stripe n.
inline int gray_bit(int n, int k) { return ((n ^ (n >> 1)) >> k) & 1; }

// The projected brightness of Gray-code image k at continuous column u, blurred by the projector
// optics: a step at every transition, smoothed by a Gaussian of std blur (in columns).
inline double gray_pattern(double u, int k, int projector_width, double blur) {
  const int stripe = std::clamp(static_cast<int>(std::floor(u + 0.5)), 0, projector_width - 1);
  const int bit = gray_bit(stripe, k);
  if (blur <= 0) return bit;
  const double half_period = std::ldexp(1.0, k);  // transitions at odd multiples of 2^k, minus 0.5
  double r = std::fmod(u + 0.5 - half_period, 2 * half_period);
  if (r < 0) r += 2 * half_period;
  const double distance = std::min(r, 2 * half_period - r);
  if (distance > 6.0 * blur) return bit;  // the blur no longer reaches this far from a transition
  const double smooth = 0.5 * std::erfc(-distance / (blur * std::numbers::sqrt2));  // Phi(distance / blur)
  return bit ? smooth : 1.0 - smooth;
}

class BlockRenderer {
 public:
  BlockRenderer(const Setup& setup, const std::vector<MeshData>& meshes, const std::vector<InstanceData>& instances,
                RTCScene scene, Frame& frame)
      : s_(setup), meshes_(meshes), instances_(instances), scene_(scene), frame_(frame),
        samples_(static_cast<std::size_t>(setup.sample_count) * kPacket) {
    rtcInitIntersectContext(&context_);
    context_.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;  // neighbouring pixels: coherent packets
    // Debian's Embree 3.13.5 hangs in rtcOccluded16 with the COHERENT flag on an instanced scene
    // (reproduced here): shadow packets use the default (incoherent) context.
    rtcInitIntersectContext(&shadow_context_);
  }

  void render_block(int x0, int y0, long& hits, long& backfaces, int& backface_instance) {
    for (int sample = 0; sample < s_.sample_count; ++sample) trace(x0, y0, sample);
    for (int lane = 0; lane < kPacket; ++lane) {
      const int x = x0 + lane % kBlock, y = y0 + lane / kBlock;
      if (x >= s_.width || y >= s_.height) continue;
      const Sample& centre = samples_[lane];
      if (centre.hit) {
        ++hits;
        if (centre.backface) {
          ++backfaces;
          backface_instance = centre.id;
        }
      }
      write_pixel(x, y, lane);
    }
  }

 private:
  Sample& sample_at(int sample, int lane) { return samples_[static_cast<std::size_t>(sample) * kPacket + lane]; }

  // One camera ray per pixel of the block at sub-pixel offset `sample`, then the shadow rays.
  void trace(int x0, int y0, int sample) {
    alignas(64) RTCRayHit16 rays;
    alignas(64) int active[kPacket];
    const Eigen::Vector2f offset = s_.sample_offsets[sample];
    const CameraIntrinsics& cam = s_.config.camera;
    for (int lane = 0; lane < kPacket; ++lane) {
      const int x = x0 + lane % kBlock, y = y0 + lane / kBlock;
      active[lane] = (x < s_.width && y < s_.height) ? -1 : 0;
      const Eigen::Vector3f d_camera(static_cast<float>((x + offset.x() - cam.cx) / cam.fx),
                                     static_cast<float>((y + offset.y() - cam.cy) / cam.fy), 1.0f);
      const Eigen::Vector3f d = s_.camera_rotation * d_camera;
      rays.ray.org_x[lane] = s_.camera_centre.x();
      rays.ray.org_y[lane] = s_.camera_centre.y();
      rays.ray.org_z[lane] = s_.camera_centre.z();
      rays.ray.dir_x[lane] = d.x();
      rays.ray.dir_y[lane] = d.y();
      rays.ray.dir_z[lane] = d.z();
      rays.ray.tnear[lane] = 0.0f;
      rays.ray.tfar[lane] = std::numeric_limits<float>::infinity();
      rays.ray.time[lane] = 0.0f;
      rays.ray.mask[lane] = 0xffffffffu;
      rays.ray.id[lane] = lane;
      rays.ray.flags[lane] = 0;
      rays.hit.geomID[lane] = RTC_INVALID_GEOMETRY_ID;
      rays.hit.instID[0][lane] = RTC_INVALID_GEOMETRY_ID;
    }
    rtcIntersect16(active, scene_, &context_, &rays);

    alignas(64) RTCRay16 shadow;
    alignas(64) int shadow_active[kPacket];
    bool any_shadow = false;
    for (int lane = 0; lane < kPacket; ++lane) {
      Sample& out = sample_at(sample, lane);
      out = Sample{};
      shadow_active[lane] = 0;
      // Inactive lanes still get harmless values: Embree's packet code may read them.
      shadow.org_x[lane] = shadow.org_y[lane] = shadow.org_z[lane] = 0.0f;
      shadow.dir_x[lane] = shadow.dir_y[lane] = 0.0f;
      shadow.dir_z[lane] = 1.0f;
      shadow.tnear[lane] = 0.0f;
      shadow.tfar[lane] = -std::numeric_limits<float>::infinity();
      shadow.time[lane] = 0.0f;
      shadow.mask[lane] = 0xffffffffu;
      shadow.id[lane] = lane;
      shadow.flags[lane] = 0;
      if (!active[lane] || rays.hit.geomID[lane] == RTC_INVALID_GEOMETRY_ID) continue;
      const unsigned instance_index = rays.hit.instID[0][lane];
      const InstanceData& instance = instances_[instance_index];
      const Eigen::Vector3f d(rays.ray.dir_x[lane], rays.ray.dir_y[lane], rays.ray.dir_z[lane]);
      const float t = rays.ray.tfar[lane];
      Eigen::Vector3f n = instance.rotation * meshes_[instance.mesh].face_normals[rays.hit.primID[lane]];
      float dn = n.dot(d);
      out.hit = true;
      out.z = t;
      out.id = instance.id;
      out.backface = dn > 0;
      if (out.backface) {
        n = -n;
        dn = -dn;
      }
      out.normal_world = n;
      out.cos_camera = -dn / d.norm();
      const Eigen::Vector3f point = s_.camera_centre + t * d;
      Eigen::Vector3f to_projector = s_.projector_centre - point;
      const float distance = to_projector.norm();
      to_projector /= distance;
      out.cos_projector = n.dot(to_projector);
      const Eigen::Vector3f in_projector = s_.projector_rotation_t * (point - s_.projector_centre);
      if (out.backface || in_projector.z() <= 0 || out.cos_projector <= 0) continue;
      const double u = s_.fxp * in_projector.x() / in_projector.z() + s_.cxp;
      const double v = s_.fyp * in_projector.y() / in_projector.z() + s_.cyp;
      if (u < -0.5 || u > s_.projector_width - 0.5 || v < -0.5 || v > s_.projector_height - 0.5) continue;
      out.u_projector = u;
      const Eigen::Vector3f origin = point + kShadowOffsetMm * n;
      shadow.org_x[lane] = origin.x();
      shadow.org_y[lane] = origin.y();
      shadow.org_z[lane] = origin.z();
      shadow.dir_x[lane] = to_projector.x();
      shadow.dir_y[lane] = to_projector.y();
      shadow.dir_z[lane] = to_projector.z();
      shadow.tnear[lane] = 0.0f;
      shadow.tfar[lane] = distance;
      shadow.time[lane] = 0.0f;
      shadow.mask[lane] = 0xffffffffu;
      shadow.id[lane] = lane;
      shadow.flags[lane] = 0;
      shadow_active[lane] = -1;
      any_shadow = true;
    }
    if (!any_shadow) return;
    rtcOccluded16(shadow_active, scene_, &shadow_context_, &shadow);
    for (int lane = 0; lane < kPacket; ++lane)
      if (shadow_active[lane]) sample_at(sample, lane).lit = shadow.tfar[lane] >= 0.0f;  // -inf = occluded
  }

  Eigen::Vector3d camera_direction(int x, int y, int sample) const {
    const CameraIntrinsics& cam = s_.config.camera;
    const Eigen::Vector2f offset = s_.sample_offsets[sample];
    return {(x + offset.x() - cam.cx) / cam.fx, (y + offset.y() - cam.cy) / cam.fy, 1.0};
  }

  bool measurable(const Sample& s) const {
    return s.hit && !s.backface && s.lit && s.cos_camera >= s_.cos_max_incidence &&
           s.cos_projector >= s_.cos_max_incidence;
  }

  bool in_range(double z) const {
    return std::isfinite(z) && z >= s_.config.working_range.near_mm && z <= s_.config.working_range.far_mm;
  }

  // Noise-model measurement of one sample: triangulated from a noisy decoded column; NaN = none.
  double measure_sample(const Sample& s, int x, int y, int sample, CounterRng& rng) const {
    if (!measurable(s)) return std::numeric_limits<double>::quiet_NaN();
    const NoiseConfig& noise = s_.config.noise;
    double z = s.z;
    if (noise.enabled && noise.decoding_sigma_px > 0) {
      // Decoding error in projector columns, larger at grazing view (the stripe image is compressed).
      const double cos_camera = std::max(s.cos_camera, 1e-3f);
      const double sigma = noise.decoding_sigma_px / (noise.grazing_exponent == 1.0 ? cos_camera
                                                                                    : std::pow(cos_camera, noise.grazing_exponent));
      rng = CounterRng(derive_key(s_.decoding_key, static_cast<std::uint64_t>(y) * s_.width + x), sample);
      z = s_.triangulate(s.u_projector + sigma * standard_normal(rng), camera_direction(x, y, sample));
    }
    return in_range(z) ? z : std::numeric_limits<double>::quiet_NaN();
  }

  double measure_noise_model(int x, int y, int lane) {
    CounterRng rng(0);
    if (s_.sample_count == 1) return measure_sample(sample_at(0, lane), x, y, 0, rng);
    // Supersampled: combine the sub-samples; a pixel straddling a depth edge mixes or drops.
    const int n = s_.sample_count - 1;
    double sum = 0, zmin = std::numeric_limits<double>::infinity(), zmax = -zmin;
    int valid = 0;
    for (int sample = 1; sample < s_.sample_count; ++sample) {
      const double z = measure_sample(sample_at(sample, lane), x, y, sample, rng);
      if (std::isnan(z)) continue;
      sum += z;
      ++valid;
      zmin = std::min(zmin, z);
      zmax = std::max(zmax, z);
    }
    if (2 * valid < n) return std::numeric_limits<double>::quiet_NaN();
    const bool straddles_edge = zmax - zmin > s_.config.edge_threshold_mm;
    if (straddles_edge) {
      if (s_.config.edge_mode == EdgeMode::drop) return std::numeric_limits<double>::quiet_NaN();
      if (s_.config.edge_mode == EdgeMode::keep) return measure_sample(sample_at(0, lane), x, y, 0, rng);
    }
    return sum / valid;
  }

  // Pattern mode: render the stripe images (and their inverses) the camera pixel sees, add camera
  // noise, decode, triangulate through the pixel centre.
  double measure_pattern(int x, int y, int lane) {
    const PatternConfig& p = s_.config.pattern;
    const bool phase = s_.config.pattern_mode == PatternMode::gray_code_phase_shift;
    const int bits = s_.gray_bits;
    double image[2 * 32 + 4] = {};  // Gray images, inverses, 4 phase images
    const int first = s_.sample_count == 1 ? 0 : 1;
    const double weight = 1.0 / (s_.sample_count - first);
    bool any_hit = false;
    for (int sample = first; sample < s_.sample_count; ++sample) {
      const Sample& s = sample_at(sample, lane);
      if (!s.hit || s.backface) continue;
      any_hit = true;
      const double base = weight * p.albedo * p.ambient;
      const double direct = s.lit ? weight * p.albedo * s.cos_projector : 0.0;
      for (int k = 0; k < bits; ++k) {
        const double value = direct > 0 ? gray_pattern(s.u_projector, k, s_.projector_width, p.blur_px) : 0.0;
        image[2 * k] += base + direct * value;
        image[2 * k + 1] += base + direct * (1.0 - value);
      }
      if (phase) {
        const double angle = 2 * kPi * s.u_projector / p.phase_period_px;
        for (int j = 0; j < 4; ++j)
          image[2 * bits + j] += base + direct * 0.5 * (1.0 + s_.phase_attenuation * std::cos(angle - j * 0.5 * kPi));
      }
    }
    const Sample& centre = sample_at(0, lane);
    if (!any_hit || (centre.hit && (centre.backface || centre.cos_camera < s_.cos_max_incidence)))
      return std::numeric_limits<double>::quiet_NaN();
    const int image_count = 2 * bits + (phase ? 4 : 0);
    if (s_.config.noise.enabled && p.intensity_noise > 0) {
      CounterRng rng(derive_key(s_.intensity_key, static_cast<std::uint64_t>(y) * s_.width + x));
      for (int i = 0; i < image_count; ++i) image[i] += p.intensity_noise * standard_normal(rng);
    }
    int gray = 0;
    for (int k = 0; k < bits; ++k) {
      const double difference = image[2 * k] - image[2 * k + 1];
      if (std::abs(difference) < p.min_contrast) return std::numeric_limits<double>::quiet_NaN();
      gray |= (difference > 0 ? 1 : 0) << k;
    }
    int stripe = 0;
    for (int g = gray; g; g >>= 1) stripe ^= g;  // Gray -> binary
    if (stripe >= s_.projector_width) return std::numeric_limits<double>::quiet_NaN();
    double u = stripe;
    if (phase) {
      const double c = image[2 * bits] - image[2 * bits + 2], s = image[2 * bits + 1] - image[2 * bits + 3];
      if (0.5 * std::hypot(c, s) < p.min_contrast) return std::numeric_limits<double>::quiet_NaN();
      const double period = p.phase_period_px;
      double wrapped = std::atan2(s, c) / (2 * kPi) * period;
      if (wrapped < 0) wrapped += period;
      u = wrapped + period * std::nearbyint((stripe - wrapped) / period);  // unwrap with the Gray code
    }
    const double z = s_.triangulate(u, camera_direction(x, y, 0));
    return in_range(z) ? z : std::numeric_limits<double>::quiet_NaN();
  }

  void write_pixel(int x, int y, int lane) {
    const Sample& centre = sample_at(0, lane);
    frame_.ideal_depth_mm(x, y) = centre.hit ? centre.z : 0.0f;
    frame_.instance_id(x, y) = centre.hit ? centre.id : 0;
    frame_.normal(x, y) = centre.hit ? Eigen::Vector3f(s_.camera_rotation.transpose() * centre.normal_world)
                                     : Eigen::Vector3f::Zero();
    const double z = s_.config.pattern_mode == PatternMode::noise_model ? measure_noise_model(x, y, lane)
                                                                         : measure_pattern(x, y, lane);
    const double quantised = std::isnan(z) ? 0.0 : quantise(z);
    frame_.depth_mm(x, y) = static_cast<float>(quantised);
    frame_.valid(x, y) = quantised > 0.0 ? 1 : 0;
  }

  // The sensor's output format: what a depth PNG would give back.
  double quantise(double z) const {
    const SensorConfig& config = s_.config;
    if (config.quantisation == Quantisation::depth16)
      return decode_depth16(encode_depth16(z, config.camera.depth_scale), config.camera.depth_scale);
    if (config.quantisation == Quantisation::depth8)
      return decode_depth8(encode_depth8(z, config.working_range), config.working_range);
    return z;
  }

  const Setup& s_;
  const std::vector<MeshData>& meshes_;
  const std::vector<InstanceData>& instances_;
  RTCScene scene_;
  Frame& frame_;
  RTCIntersectContext context_;
  RTCIntersectContext shadow_context_;
  std::vector<Sample> samples_;
};

// Drops pixels on depth edges at random (noise on), rows [y0, y1). Reads only ideal depth, which
// is final once all tiles are traced, so row bands can run in parallel.
void drop_edge_pixels(const Setup& s, Frame& frame, int y0, int y1) {
  const SensorConfig& config = s.config;
  const double dropout = config.noise.enabled ? config.noise.edge_dropout_probability : 0.0;
  if (dropout <= 0) return;
  const Image<float>& ideal = frame.ideal_depth_mm;
  const float threshold = static_cast<float>(config.edge_threshold_mm);
  for (int y = y0; y < y1; ++y) {
    for (int x = 0; x < s.width; ++x) {
      if (!frame.valid(x, y)) continue;
      const float here = ideal(x, y);
      auto jump = [&](int nx, int ny) {
        if (nx < 0 || ny < 0 || nx >= s.width || ny >= s.height) return false;
        const float there = ideal(nx, ny);
        return there == 0.0f || std::abs(there - here) > threshold;
      };
      if (!(jump(x - 1, y) || jump(x + 1, y) || jump(x, y - 1) || jump(x, y + 1))) continue;
      CounterRng rng(derive_key(s.dropout_key, static_cast<std::uint64_t>(y) * s.width + x));
      if (rng.uniform() < dropout) {
        frame.depth_mm(x, y) = 0.0f;
        frame.valid(x, y) = 0;
      }
    }
  }
}

// Runs task(worker, i) for i in [0, count) on thread_count workers (the caller is worker 0), with
// flush-to-zero set in each; the first exception is rethrown in the caller.
template <class Task>
void parallel_for(int thread_count, int count, Task&& task) {
  std::atomic<int> next{0};
  std::mutex error_mutex;
  std::exception_ptr error;
  auto worker = [&](int worker_index) {
    try {
      FlushDenormals flush;
      for (int i; (i = next.fetch_add(1)) < count;) task(worker_index, i);
    } catch (...) {
      std::lock_guard lock(error_mutex);
      if (!error) error = std::current_exception();
      next = count;
    }
  };
  std::vector<std::thread> threads;
  for (int t = 1; t < std::min(thread_count, count); ++t) threads.emplace_back(worker, t);
  worker(0);
  for (auto& thread : threads) thread.join();
  if (error) std::rethrow_exception(error);
}

Setup make_setup(const SensorConfig& config, std::uint64_t seed) {
  Setup s{config};
  s.width = config.camera.width;
  s.height = config.camera.height;
  s.samples_per_side = config.supersampling;
  s.sample_offsets.push_back(Eigen::Vector2f::Zero());
  if (config.supersampling > 1) {
    const int n = config.supersampling;
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) s.sample_offsets.emplace_back((i + 0.5f) / n - 0.5f, (j + 0.5f) / n - 0.5f);
  }
  s.sample_count = static_cast<int>(s.sample_offsets.size());
  s.camera_rotation = config.camera_pose.linear().cast<float>();
  s.camera_centre = config.camera_pose.translation().cast<float>();
  s.projector_rotation_t = config.projector.pose.linear().transpose().cast<float>();
  s.projector_centre = config.projector.pose.translation().cast<float>();
  s.fxp = config.projector.fx();
  s.fyp = config.projector.fy();
  s.cxp = config.projector.cx();
  s.cyp = config.projector.cy();
  s.projector_width = config.projector.width;
  s.projector_height = config.projector.height;
  // Triangulate in the camera frame: projector axes and baseline expressed there.
  const Eigen::Isometry3d projector_in_camera = config.camera_pose.inverse() * config.projector.pose;
  s.r0 = projector_in_camera.linear().col(0);
  s.r2 = projector_in_camera.linear().col(2);
  s.r0_dot_baseline = s.r0.dot(projector_in_camera.translation());
  s.r2_dot_baseline = s.r2.dot(projector_in_camera.translation());
  s.cos_max_incidence = static_cast<float>(std::cos(config.max_incidence_deg * kPi / 180.0));
  s.decoding_key = derive_key(seed, kDecodingNoise);
  s.dropout_key = derive_key(seed, kEdgeDropout);
  s.intensity_key = derive_key(seed, kIntensityNoise);
  s.gray_bits = 1;
  while ((1 << s.gray_bits) < config.projector.width) ++s.gray_bits;
  const double period = config.pattern.phase_period_px;
  s.phase_attenuation = std::exp(-2.0 * kPi * kPi * config.pattern.blur_px * config.pattern.blur_px / (period * period));
  return s;
}

}  // namespace

// Embree's last error message on this thread (Embree keeps error codes per thread too).
thread_local std::string last_embree_error;

// One Embree device for the process: creating one per scene costs milliseconds (thread pools),
// and datasets/ renders thousands of scenes. Devices are thread-safe.
RTCDevice shared_device() {
  static RTCDevice device = [] {
    RTCDevice d = rtcNewDevice(nullptr);
    if (!d) throw Error("embree", "cannot create an Embree device (error " + std::to_string(rtcGetDeviceError(nullptr)) + ")");
    rtcSetDeviceErrorFunction(
        d, [](void*, RTCError, const char* message) { last_embree_error = message ? message : ""; }, nullptr);
    return d;
  }();
  return device;
}

struct Sensor::Impl {
  RTCDevice device = nullptr;
  RTCScene top = nullptr;
  std::vector<MeshData> meshes;
  std::vector<InstanceData> instances;

  ~Impl() {
    if (top) rtcReleaseScene(top);
    for (auto& instance : instances)
      if (instance.geometry) rtcReleaseGeometry(instance.geometry);
    for (auto& mesh : meshes)
      if (mesh.blas) rtcReleaseScene(mesh.blas);
    if (device) rtcReleaseDevice(device);
  }

  void check(const std::string& what) {
    const RTCError code = rtcGetDeviceError(device);
    if (code != RTC_ERROR_NONE) throw Error(what, "Embree error " + std::to_string(code) + ": " + last_embree_error);
  }

  void build_mesh(const TriangleMesh& mesh, std::size_t index) {
    const std::string label = mesh_label(index, mesh);
    if (mesh.vertices.empty() || mesh.triangles.empty()) throw Error(label, "mesh has no vertices or no triangles");
    for (std::size_t v = 0; v < mesh.vertices.size(); ++v)
      if (!mesh.vertices[v].allFinite())
        throw Error(label, "vertex " + std::to_string(v) + " is not finite (NaN or infinity)");
    MeshData data;
    data.name = mesh.name;
    data.face_normals.reserve(mesh.triangles.size());
    std::size_t surface_triangles = 0;
    const int vertex_count = static_cast<int>(mesh.vertices.size());
    for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
      const Eigen::Vector3i& tri = mesh.triangles[t];
      if ((tri.array() < 0).any() || (tri.array() >= vertex_count).any())
        throw Error(label, "triangle " + std::to_string(t) + " indexes a vertex outside 0.." +
                               std::to_string(vertex_count - 1));
      const Eigen::Vector3f& a = mesh.vertices[tri[0]];
      const Eigen::Vector3f cross = (mesh.vertices[tri[1]] - a).cross(mesh.vertices[tri[2]] - a);
      const float length = cross.norm();
      const bool degenerate = !(length > 0.0f) || !std::isfinite(length);
      data.face_normals.push_back(degenerate ? Eigen::Vector3f::Zero() : Eigen::Vector3f(cross / length));
      surface_triangles += degenerate ? 0 : 1;
    }
    if (surface_triangles == 0)
      throw Error(label, "degenerate mesh: all " + std::to_string(mesh.triangles.size()) + " triangles have zero area");

    data.blas = rtcNewScene(device);
    rtcSetSceneFlags(data.blas, RTC_SCENE_FLAG_ROBUST);  // no rays slipping through shared edges
    rtcSetSceneBuildQuality(data.blas, RTC_BUILD_QUALITY_HIGH);  // built once, traced for many frames
    RTCGeometry geometry = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
    auto* vertices = static_cast<float*>(rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                                 3 * sizeof(float), mesh.vertices.size()));
    auto* indices = static_cast<unsigned*>(rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                                   3 * sizeof(unsigned), mesh.triangles.size()));
    if (!vertices || !indices) {
      rtcReleaseGeometry(geometry);
      check(label);
      throw Error(label, "Embree could not allocate the mesh buffers");
    }
    for (std::size_t v = 0; v < mesh.vertices.size(); ++v)
      for (int c = 0; c < 3; ++c) vertices[3 * v + c] = mesh.vertices[v][c];
    for (std::size_t t = 0; t < mesh.triangles.size(); ++t)
      for (int c = 0; c < 3; ++c) indices[3 * t + c] = static_cast<unsigned>(mesh.triangles[t][c]);
    rtcCommitGeometry(geometry);
    rtcAttachGeometry(data.blas, geometry);
    rtcReleaseGeometry(geometry);
    rtcCommitScene(data.blas);
    meshes.push_back(std::move(data));
    check(label);
  }

  static void validate_instances(const std::vector<Instance>& list, std::size_t mesh_count) {
    if (list.empty()) throw Error("scene", "empty scene: no instances to render");
    for (std::size_t i = 0; i < list.size(); ++i) {
      const Instance& instance = list[i];
      const std::string label = "scene.instances[" + std::to_string(i) + "]";
      if (instance.mesh < 0 || static_cast<std::size_t>(instance.mesh) >= mesh_count)
        throw Error(label, "mesh index " + std::to_string(instance.mesh) + " is outside 0.." +
                               std::to_string(static_cast<long>(mesh_count) - 1));
      if (instance.instance_id < 0 || instance.instance_id > 65535)
        throw Error(label, "instance_id " + std::to_string(instance.instance_id) + " is outside 0..65535");
      if (!instance.pose.matrix().allFinite()) throw Error(label, "pose is not finite");
      const Eigen::Matrix3f r = instance.pose.linear();
      if ((r.transpose() * r - Eigen::Matrix3f::Identity()).norm() > 1e-3f || r.determinant() <= 0)
        throw Error(label, "pose rotation is not orthonormal (a rigid pose is required)");
    }
  }

  void set_instances(const std::vector<Instance>& list) {
    validate_instances(list, meshes.size());
    const bool same_layout = list.size() == instances.size() &&
                             std::equal(list.begin(), list.end(), instances.begin(),
                                        [](const Instance& a, const InstanceData& b) { return a.mesh == b.mesh; });
    if (!same_layout) {
      // New instance list: a new top-level scene (the bottom-level scenes are kept).
      if (top) rtcReleaseScene(top);
      for (auto& instance : instances) rtcReleaseGeometry(instance.geometry);
      instances.clear();
      top = rtcNewScene(device);
      rtcSetSceneFlags(top, RTC_SCENE_FLAG_ROBUST);
      for (std::size_t i = 0; i < list.size(); ++i) {
        InstanceData data;
        data.mesh = list[i].mesh;
        data.geometry = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_INSTANCE);
        rtcSetGeometryInstancedScene(data.geometry, meshes[data.mesh].blas);
        rtcSetGeometryTimeStepCount(data.geometry, 1);
        rtcAttachGeometryByID(top, data.geometry, static_cast<unsigned>(i));
        instances.push_back(data);
      }
    }
    // Only the transforms change: re-commit the instances and the (small) top-level scene.
    for (std::size_t i = 0; i < list.size(); ++i) {
      instances[i].rotation = list[i].pose.linear();
      instances[i].id = static_cast<std::uint16_t>(list[i].instance_id);
      set_instance_transform(instances[i].geometry, list[i].pose);
    }
    rtcCommitScene(top);
    check("scene");
  }
};

Sensor::Sensor(const Scene& scene) : impl_(std::make_unique<Impl>()) {
  if (scene.meshes.empty()) throw Error("scene", "empty scene: no meshes");
  Impl::validate_instances(scene.instances, scene.meshes.size());
  impl_->device = shared_device();
  rtcRetainDevice(impl_->device);
  for (std::size_t m = 0; m < scene.meshes.size(); ++m) impl_->build_mesh(scene.meshes[m], m);
  impl_->set_instances(scene.instances);
}

Sensor::~Sensor() = default;
Sensor::Sensor(Sensor&&) noexcept = default;
Sensor& Sensor::operator=(Sensor&&) noexcept = default;

void Sensor::set_instances(const std::vector<Instance>& instances) { impl_->set_instances(instances); }

void* Sensor::embree_scene() const { return impl_->top; }

Frame Sensor::render(const SensorConfig& config, std::uint64_t seed) const {
  Frame frame;
  render_into(config, seed, frame);
  return frame;
}

void Sensor::render_into(const SensorConfig& config, std::uint64_t seed, Frame& frame) const {
  config.validate("sensor config");
  const Setup setup = make_setup(config, seed);
  const int width = setup.width, height = setup.height;
  // The tile pass writes every pixel of these, so they need no clearing.
  frame.depth_mm.resize(width, height);
  frame.valid.resize(width, height);
  frame.ideal_depth_mm.resize(width, height);
  frame.instance_id.resize(width, height);
  frame.normal.resize(width, height);
  frame.filled.reset(width, height, 0);
  frame.camera = config.camera;
  frame.camera_pose = config.camera_pose;
  frame.projector = config.projector;
  frame.config = config;
  frame.seed = seed;

  const int tiles_x = (width + kTile - 1) / kTile, tiles_y = (height + kTile - 1) / kTile;
  const int tile_count = tiles_x * tiles_y;
  const int hardware = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  const int thread_count = std::clamp(config.threads > 0 ? config.threads : hardware, 1, tile_count);
  // Each pixel's result depends only on the scene, the config, the seed and its coordinates, so
  // the order in which threads take tiles changes nothing.
  std::vector<BlockRenderer> renderers;
  for (int t = 0; t < thread_count; ++t) renderers.emplace_back(setup, impl_->meshes, impl_->instances, impl_->top, frame);
  struct Counts {
    long hits = 0, backfaces = 0;
    int backface_instance = -1;
  };
  std::vector<Counts> counts(thread_count);
  parallel_for(thread_count, tile_count, [&](int worker, int tile) {
    const int tx = (tile % tiles_x) * kTile, ty = (tile / tiles_x) * kTile;
    Counts& c = counts[worker];
    for (int by = ty; by < std::min(ty + kTile, height); by += kBlock)
      for (int bx = tx; bx < std::min(tx + kTile, width); bx += kBlock)
        renderers[worker].render_block(bx, by, c.hits, c.backfaces, c.backface_instance);
  });
  Counts total;
  for (const Counts& c : counts) {
    total.hits += c.hits;
    total.backfaces += c.backfaces;
    if (c.backface_instance >= 0) total.backface_instance = c.backface_instance;
  }
  if (total.hits > 0 && 2 * total.backfaces > total.hits)
    throw Error("scene", "the camera is inside an object: " + std::to_string(100 * total.backfaces / total.hits) +
                             "% of camera rays hit back faces (e.g. of instance id " +
                             std::to_string(total.backface_instance) + ")");
  constexpr int kRowsPerBand = 32;
  parallel_for(thread_count, (height + kRowsPerBand - 1) / kRowsPerBand, [&](int, int band) {
    drop_edge_pixels(setup, frame, band * kRowsPerBand, std::min(height, (band + 1) * kRowsPerBand));
  });
  if (config.fill_holes) fill_depth_holes(frame.depth_mm, frame.valid, frame.filled, config.fill_max_hole_pixels);
}

Frame render(const Scene& scene, const SensorConfig& config, std::uint64_t seed) {
  return Sensor(scene).render(config, seed);
}

}  // namespace fge::sensor
