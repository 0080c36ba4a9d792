// Sensor speed: camera (primary) and projector-shadow rays per second, single-ray calls against
// 4x4 packets and 64-ray streams in the same run, on one and two threads; whole-frame time; the
// cost of re-committing poses after a re-pile. Times are wall clock (UseRealTime); the CPU column
// is the whole process's CPU time (MeasureProcessCPUTime), so it counts every worker thread.
//
// The scene is a 30-part "pile" for timing only: 3 instanced part meshes at random, NON-PHYSICAL
// poses (parts interpenetrate) stacked over a floor, seen at 640x480 from 350 mm. datasets/ makes
// real physics piles; ray cost depends on depth complexity and triangle counts, not on physics.
#include <benchmark/benchmark.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <thread>
#include <vector>

#include <embree3/rtcore.h>
#include <pmmintrin.h>
#include <xmmintrin.h>

#include "fge/core/random.h"
#include "fge/raycast_sensor/primitives.h"
#include "fge/raycast_sensor/sensor.h"

namespace fge::sensor {
namespace {

constexpr int kWidth = 640, kHeight = 480;

Scene make_pile(std::uint64_t seed, int parts = 30) {
  Scene scene;
  scene.meshes.push_back(make_floor(800.0f));
  scene.meshes.push_back(make_box(40.0f, 25.0f, 15.0f));
  scene.meshes.push_back(make_cylinder(12.0f, 30.0f, 96));
  scene.meshes.push_back(make_cylinder(5.0f, 70.0f, 48));
  scene.instances.push_back({});  // the floor, id 0
  CounterRng rng(derive_key(seed, 0));
  for (int i = 0; i < parts; ++i) {
    Instance instance;
    instance.mesh = 1 + i % 3;
    instance.instance_id = i + 1;
    const Eigen::Vector3f axis = Eigen::Vector3f(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1)).normalized();
    instance.pose.linear() = Eigen::AngleAxisf(static_cast<float>(rng.uniform(0, 6.283)), axis).matrix();
    instance.pose.translation() = Eigen::Vector3f(rng.uniform(-110, 110), rng.uniform(-80, 80), rng.uniform(0, 60));
    scene.instances.push_back(instance);
  }
  return scene;
}

struct Fixture {
  Scene scene = make_pile(7);
  Sensor sensor{scene};
  SensorConfig config;
  RTCScene rtc = static_cast<RTCScene>(sensor.embree_scene());
  Eigen::Matrix3f camera_rotation = config.camera_pose.linear().cast<float>();
  Eigen::Vector3f camera_centre = config.camera_pose.translation().cast<float>();
  Eigen::Vector3f projector_centre = config.projector.pose.translation().cast<float>();
  // Shadow-ray set: from every camera hit towards the projector (as the sensor casts them).
  std::vector<Eigen::Vector3f> shadow_origin, shadow_direction;
  std::vector<float> shadow_length;

  Eigen::Vector3f pixel_direction(int x, int y) const {
    const auto& c = config.camera;
    return camera_rotation * Eigen::Vector3f(static_cast<float>((x - c.cx) / c.fx), static_cast<float>((y - c.cy) / c.fy), 1.0f);
  }

  Fixture() {
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    for (int y = 0; y < kHeight; ++y)
      for (int x = 0; x < kWidth; ++x) {
        RTCRayHit rh = primary_ray(x, y);
        rtcIntersect1(rtc, &context, &rh);
        if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) continue;
        const Eigen::Vector3f d = pixel_direction(x, y);
        const Eigen::Vector3f point = camera_centre + (rh.ray.tfar - 0.01f) * d;  // just in front of the surface
        const Eigen::Vector3f to_projector = projector_centre - point;
        shadow_origin.push_back(point);
        shadow_length.push_back(to_projector.norm());
        shadow_direction.push_back(to_projector / to_projector.norm());
      }
  }

  RTCRayHit primary_ray(int x, int y) const {
    RTCRayHit rh{};
    const Eigen::Vector3f d = pixel_direction(x, y);
    rh.ray.org_x = camera_centre.x(), rh.ray.org_y = camera_centre.y(), rh.ray.org_z = camera_centre.z();
    rh.ray.dir_x = d.x(), rh.ray.dir_y = d.y(), rh.ray.dir_z = d.z();
    rh.ray.tnear = 0.0f;
    rh.ray.tfar = std::numeric_limits<float>::infinity();
    rh.ray.mask = 0xffffffffu;
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
    return rh;
  }

  RTCRay shadow_ray(std::size_t i) const {
    RTCRay r{};
    r.org_x = shadow_origin[i].x(), r.org_y = shadow_origin[i].y(), r.org_z = shadow_origin[i].z();
    r.dir_x = shadow_direction[i].x(), r.dir_y = shadow_direction[i].y(), r.dir_z = shadow_direction[i].z();
    r.tnear = 0.0f;
    r.tfar = shadow_length[i];
    r.mask = 0xffffffffu;
    return r;
  }
};

Fixture& fixture() {
  static Fixture f;
  return f;
}

// Runs work(chunk) for chunks 0..count-1 on `threads` threads (flush-to-zero set in each).
template <class Work>
void parallel_chunks(int threads, int count, Work&& work) {
  std::atomic<int> next{0};
  auto run = [&] {
    const unsigned ftz = _MM_GET_FLUSH_ZERO_MODE(), daz = _MM_GET_DENORMALS_ZERO_MODE();
    _MM_SET_FLUSH_ZERO_MODE(_MM_FLUSH_ZERO_ON);
    _MM_SET_DENORMALS_ZERO_MODE(_MM_DENORMALS_ZERO_ON);
    for (int c; (c = next.fetch_add(1)) < count;) work(c);
    _MM_SET_FLUSH_ZERO_MODE(ftz);
    _MM_SET_DENORMALS_ZERO_MODE(daz);
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(run);
  run();
  for (auto& t : pool) t.join();
}

enum Mode { kSingle = 0, kPacket16 = 1, kStream64 = 2 };
const char* mode_name(int mode) { return mode == kSingle ? "single" : mode == kPacket16 ? "packet16" : "stream64"; }

// One full 640x480 pass of camera rays; chunks are 16-pixel-high row bands. Returns hit count.
long primary_pass(const Fixture& f, int mode, int threads) {
  std::atomic<long> hits{0};
  parallel_chunks(threads, kHeight / 16, [&](int band) {
    long local = 0;
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    if (mode != kSingle) context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
    for (int bx = 0; bx < kWidth; bx += (mode == kStream64 ? 8 : 4))
      for (int by = band * 16; by < band * 16 + 16; by += (mode == kStream64 ? 8 : 4)) {
        if (mode == kSingle) {
          for (int y = by; y < by + 4; ++y)
            for (int x = bx; x < bx + 4; ++x) {
              RTCRayHit rh = f.primary_ray(x, y);
              rtcIntersect1(f.rtc, &context, &rh);
              local += rh.hit.geomID != RTC_INVALID_GEOMETRY_ID;
            }
        } else if (mode == kPacket16) {
          alignas(64) RTCRayHit16 rays;
          alignas(64) int valid[16];
          for (int lane = 0; lane < 16; ++lane) {
            const RTCRayHit rh = f.primary_ray(bx + lane % 4, by + lane / 4);
            valid[lane] = -1;
            rays.ray.org_x[lane] = rh.ray.org_x, rays.ray.org_y[lane] = rh.ray.org_y, rays.ray.org_z[lane] = rh.ray.org_z;
            rays.ray.dir_x[lane] = rh.ray.dir_x, rays.ray.dir_y[lane] = rh.ray.dir_y, rays.ray.dir_z[lane] = rh.ray.dir_z;
            rays.ray.tnear[lane] = 0.0f, rays.ray.tfar[lane] = rh.ray.tfar, rays.ray.time[lane] = 0.0f;
            rays.ray.mask[lane] = 0xffffffffu, rays.ray.id[lane] = lane, rays.ray.flags[lane] = 0;
            rays.hit.geomID[lane] = RTC_INVALID_GEOMETRY_ID;
            rays.hit.instID[0][lane] = RTC_INVALID_GEOMETRY_ID;
          }
          rtcIntersect16(valid, f.rtc, &context, &rays);
          for (int lane = 0; lane < 16; ++lane) local += rays.hit.geomID[lane] != RTC_INVALID_GEOMETRY_ID;
        } else {
          RTCRayHit rays[64];
          for (int i = 0; i < 64; ++i) rays[i] = f.primary_ray(bx + i % 8, by + i / 8);
          rtcIntersect1M(f.rtc, &context, rays, 64, sizeof(RTCRayHit));
          for (const auto& rh : rays) local += rh.hit.geomID != RTC_INVALID_GEOMETRY_ID;
        }
      }
    hits += local;
  });
  return hits;
}

// All shadow rays of the fixture; chunks of 1024 consecutive rays (neighbouring pixels).
// The shadow context stays incoherent: Debian's Embree 3.13.5 hangs in coherent rtcOccluded16
// on an instanced scene (see raycast_sensor/src/sensor.cpp).
long shadow_pass(const Fixture& f, int mode, int threads) {
  const int count = static_cast<int>(f.shadow_origin.size());
  std::atomic<long> occluded{0};
  parallel_chunks(threads, (count + 1023) / 1024, [&](int chunk) {
    long local = 0;
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    const int begin = chunk * 1024, end = std::min(count, begin + 1024);
    if (mode == kSingle) {
      for (int i = begin; i < end; ++i) {
        RTCRay r = f.shadow_ray(i);
        rtcOccluded1(f.rtc, &context, &r);
        local += r.tfar < 0;
      }
    } else if (mode == kPacket16) {
      for (int i = begin; i < end; i += 16) {
        alignas(64) RTCRay16 rays;
        alignas(64) int valid[16];
        for (int lane = 0; lane < 16; ++lane) {
          const bool on = i + lane < end;
          const RTCRay r = f.shadow_ray(on ? i + lane : begin);
          valid[lane] = on ? -1 : 0;
          rays.org_x[lane] = r.org_x, rays.org_y[lane] = r.org_y, rays.org_z[lane] = r.org_z;
          rays.dir_x[lane] = r.dir_x, rays.dir_y[lane] = r.dir_y, rays.dir_z[lane] = r.dir_z;
          rays.tnear[lane] = 0.0f, rays.tfar[lane] = r.tfar, rays.time[lane] = 0.0f;
          rays.mask[lane] = 0xffffffffu, rays.id[lane] = lane, rays.flags[lane] = 0;
        }
        rtcOccluded16(valid, f.rtc, &context, &rays);
        for (int lane = 0; lane < 16; ++lane) local += valid[lane] && rays.tfar[lane] < 0;
      }
    } else {
      RTCRay rays[64];
      for (int i = begin; i < end; i += 64) {
        const int n = std::min(64, end - i);
        for (int k = 0; k < n; ++k) rays[k] = f.shadow_ray(i + k);
        rtcOccluded1M(f.rtc, &context, rays, n, sizeof(RTCRay));
        for (int k = 0; k < n; ++k) local += rays[k].tfar < 0;
      }
    }
    occluded += local;
  });
  return occluded;
}

void BM_PrimaryRays(benchmark::State& state) {
  const Fixture& f = fixture();
  const int mode = static_cast<int>(state.range(0)), threads = static_cast<int>(state.range(1));
  for (auto _ : state) benchmark::DoNotOptimize(primary_pass(f, mode, threads));
  state.SetItemsProcessed(state.iterations() * kWidth * kHeight);  // items/s = rays/s
  state.SetLabel(mode_name(mode));
}
BENCHMARK(BM_PrimaryRays)->ArgsProduct({{kSingle, kPacket16, kStream64}, {1, 2}})->ArgNames({"mode", "threads"})
    ->UseRealTime()->MeasureProcessCPUTime()->Unit(benchmark::kMillisecond);

void BM_ShadowRays(benchmark::State& state) {
  const Fixture& f = fixture();
  const int mode = static_cast<int>(state.range(0)), threads = static_cast<int>(state.range(1));
  for (auto _ : state) benchmark::DoNotOptimize(shadow_pass(f, mode, threads));
  state.SetItemsProcessed(state.iterations() * static_cast<long>(f.shadow_origin.size()));
  state.SetLabel(mode_name(mode));
}
BENCHMARK(BM_ShadowRays)->ArgsProduct({{kSingle, kPacket16, kStream64}, {1, 2}})->ArgNames({"mode", "threads"})
    ->UseRealTime()->MeasureProcessCPUTime()->Unit(benchmark::kMillisecond);

// Packet/stream against single rays measured back to back in each iteration, so the ratio holds
// even when the machine's load changes during the run.
void BM_PacketOverSingleRatio(benchmark::State& state) {
  const Fixture& f = fixture();
  const int threads = static_cast<int>(state.range(0));
  using clock = std::chrono::steady_clock;
  double t[2][3] = {};
  for (auto _ : state)
    for (int mode : {kSingle, kPacket16, kStream64}) {
      auto t0 = clock::now();
      benchmark::DoNotOptimize(primary_pass(f, mode, threads));
      auto t1 = clock::now();
      benchmark::DoNotOptimize(shadow_pass(f, mode, threads));
      auto t2 = clock::now();
      t[0][mode] += std::chrono::duration<double>(t1 - t0).count();
      t[1][mode] += std::chrono::duration<double>(t2 - t1).count();
    }
  const double n = static_cast<double>(state.iterations());
  state.counters["primary_single_Mrays"] = kWidth * kHeight * n / t[0][kSingle] * 1e-6;
  state.counters["primary_packet16_Mrays"] = kWidth * kHeight * n / t[0][kPacket16] * 1e-6;
  state.counters["primary_stream64_Mrays"] = kWidth * kHeight * n / t[0][kStream64] * 1e-6;
  state.counters["shadow_single_Mrays"] = f.shadow_origin.size() * n / t[1][kSingle] * 1e-6;
  state.counters["shadow_packet16_Mrays"] = f.shadow_origin.size() * n / t[1][kPacket16] * 1e-6;
  state.counters["shadow_stream64_Mrays"] = f.shadow_origin.size() * n / t[1][kStream64] * 1e-6;
  state.counters["ratio_primary_packet16"] = t[0][kSingle] / t[0][kPacket16];
  state.counters["ratio_primary_stream64"] = t[0][kSingle] / t[0][kStream64];
  state.counters["ratio_shadow_packet16"] = t[1][kSingle] / t[1][kPacket16];
  state.counters["ratio_shadow_stream64"] = t[1][kSingle] / t[1][kStream64];
  const double total_rays = kWidth * kHeight + static_cast<double>(f.shadow_origin.size());
  state.counters["primary_plus_shadow_packet16_Mrays"] = total_rays * n / (t[0][kPacket16] + t[1][kPacket16]) * 1e-6;
}
BENCHMARK(BM_PacketOverSingleRatio)->Arg(1)->Arg(2)->ArgName("threads")->UseRealTime()->MeasureProcessCPUTime()->Unit(benchmark::kMillisecond);

// The whole sensor: camera + shadow packets, noise model, edge effects, 16-bit quantisation.
void BM_Frame(benchmark::State& state) {
  const Fixture& f = fixture();
  SensorConfig config = f.config;
  config.threads = static_cast<int>(state.range(0));
  config.pattern_mode = static_cast<PatternMode>(state.range(1));
  long valid = 0;
  Frame frame;  // buffers reused from frame to frame, as a dataset generator would
  for (auto _ : state) {
    f.sensor.render_into(config, 1, frame);
    valid = 0;
    for (auto v : frame.valid.pixels()) valid += v;
    benchmark::DoNotOptimize(valid);
  }
  state.counters["valid_fraction"] = static_cast<double>(valid) / (kWidth * kHeight);
  state.counters["frames_per_s"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.SetLabel(state.range(1) == 0 ? "noise_model" : state.range(1) == 1 ? "gray_code" : "gray_code_phase_shift");
}
BENCHMARK(BM_Frame)->ArgsProduct({{1, 2}, {0}})->ArgNames({"threads", "pattern"})->UseRealTime()->MeasureProcessCPUTime()->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Frame)->Args({2, 2})->ArgNames({"threads", "pattern"})->UseRealTime()->MeasureProcessCPUTime()->Unit(benchmark::kMillisecond);

// Re-piling: new poses for the same 31 instances = re-commit the top-level scene only.
void BM_RecommitPoses(benchmark::State& state) {
  Scene scene = make_pile(7);
  Sensor sensor(scene);
  std::uint64_t k = 0;
  for (auto _ : state) {
    state.PauseTiming();
    scene.instances = make_pile(++k).instances;
    state.ResumeTiming();
    sensor.set_instances(scene.instances);
  }
}
BENCHMARK(BM_RecommitPoses)->Unit(benchmark::kMicrosecond);

// Building the Embree scenes of a fresh pile (what a one-shot sensor::render pays per scene).
void BM_BuildSensor(benchmark::State& state) {
  const Scene scene = make_pile(7);
  for (auto _ : state) {
    Sensor sensor(scene);
    benchmark::DoNotOptimize(sensor.embree_scene());
  }
}
BENCHMARK(BM_BuildSensor)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace fge::sensor
BENCHMARK_MAIN();
