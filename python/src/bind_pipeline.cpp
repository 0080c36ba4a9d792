// fge.Planner, fge.Result and the pipeline's helpers (depth, camera, gripper and configuration
// files; gripper models; the built-in scene).

#include <cmath>
#include <memory>
#include <mutex>

#include <pybind11/stl.h>

#include "bindings.h"
#include "convert.h"
#include "fge/core/error.h"
#include "fge/pipeline/depth_io.h"
#include "fge/pipeline/overlay.h"
#include "fge/pipeline/pipeline.h"
#include "fge/pipeline/synthetic_scene.h"

namespace fge::python {
namespace {

using pipeline::PipelineResult;

// What a planner was made with, shared by the results it returns.
struct Setup {
  pipeline::GripperDescription gripper;
  pipeline::PipelineConfig config;
  pipeline::HandEyeCalibration calibration;
};

// Results a planner's maps=True copies may reuse: fresh pages cost more than the copy itself
// (on the project's machine a fresh 640x480 result's page faults took 10x the copy), so a result
// that Python has let go of gives its buffers back to its planner.
struct ResultPool {
  std::mutex mutex;
  std::vector<PipelineResult> free;

  PipelineResult take() {
    std::lock_guard lock(mutex);
    if (free.empty()) return {};
    PipelineResult r = std::move(free.back());
    free.pop_back();
    return r;
  }
  void give(PipelineResult&& r) {
    std::lock_guard lock(mutex);
    if (free.size() < 2) free.push_back(std::move(r));
  }
};

// One frame's result. `maps` tells whether the images (height map, labels, masks, per-candidate
// maps) are held; without them only the small parts are (grasps, candidates, scalars).
struct Result {
  std::shared_ptr<const Setup> setup;
  CameraIntrinsics camera;
  PipelineResult r;
  bool maps = false;
  py::object grasps;  // the list of dicts, converted on first use
  std::shared_ptr<ResultPool> pool;  // where r's buffers go back to (maps=True copies)

  ~Result() {
    if (pool) pool->give(std::move(r));
  }

  void require_maps(const char* what) const {
    if (!maps)
      throw Error(what, "this result holds no maps: plan with maps=True (fge.plan always keeps them)");
  }
};

// The small parts of a result (no images), for the fast path: the planner keeps its buffers.
PipelineResult light_copy(const PipelineResult& r) {
  PipelineResult o;
  o.height_map.reference_depth_mm = r.height_map.reference_depth_mm;
  o.height_map.median_depth_mm = r.height_map.median_depth_mm;
  o.height_map.valid_count = r.height_map.valid_count;
  o.height_map.model = r.height_map.model;
  o.height_map.reference = r.height_map.reference;
  o.noise = r.noise;
  o.specks = r.specks;
  o.container = r.container;
  o.workspace_source = r.workspace_source;
  o.warnings = r.warnings;
  o.pitch_mm = r.pitch_mm;
  o.gaussian_sigma_px = r.gaussian_sigma_px;
  o.gripper.description = r.gripper.description;
  o.gripper.pitch_mm = r.gripper.pitch_mm;
  o.gripper.thetas = r.gripper.thetas;
  o.gripper.contact_area = r.gripper.contact_area;
  o.gripper.contact_threshold = r.gripper.contact_threshold;
  o.segmentation.candidates = r.segmentation.candidates;
  o.segmentation.region_count = r.segmentation.region_count;
  o.segmentation.edge_threshold_mm = r.segmentation.edge_threshold_mm;
  o.segmentation.plane_rms_tolerance_mm = r.segmentation.plane_rms_tolerance_mm;
  o.segmentation.noise_sigma_mm = r.segmentation.noise_sigma_mm;
  o.segmentation.workspace_pixels = r.segmentation.workspace_pixels;
  o.segmentation.workspace_bounds = r.segmentation.workspace_bounds;
  o.candidates.resize(r.candidates.size());
  for (std::size_t k = 0; k < r.candidates.size(); ++k) {
    const pipeline::CandidateGrasp& c = r.candidates[k];
    pipeline::CandidateGrasp& d = o.candidates[k];
    d.candidate = c.candidate;
    d.found = c.found;
    d.skipped = c.skipped;
    d.score = c.score;
    d.x = c.x;
    d.y = c.y;
    d.orientation = c.orientation;
    d.theta = c.theta;
    d.depth_below_surface_mm = c.depth_below_surface_mm;
    d.roi = c.roi;
    d.maps = c.maps;  // immutable and shared: recorded maps cost no copy
  }
  o.grasps = r.grasps;
  o.times = r.times;
  return o;
}

std::shared_ptr<const Setup> make_setup(py::handle gripper, py::handle config, py::handle calibration,
                                        py::handle background) {
  auto s = std::make_shared<Setup>();
  s->gripper = gripper_arg(gripper);
  s->config = pipeline_config_arg(config);
  s->calibration = calibration_arg(calibration);
  if (!background.is_none()) {
    auto image = std::make_shared<Image<float>>();
    depth_into(background, CameraIntrinsics{}, s->config.depth.depth_scale, *image, "background");
    s->config.height_map.background = std::move(image);
    if (s->config.height_map.background_path.empty()) s->config.height_map.background_path = "array";
  }
  pipeline::validate(s->config);
  return s;
}

// A background frame named in the configuration is read with the frame's camera, as the command
// line reads it with --camera; `setup` itself when there is none to read.
std::shared_ptr<const Setup> with_background(const std::shared_ptr<const Setup>& setup, const CameraIntrinsics& camera) {
  const pipeline::HeightMapConfig& h = setup->config.height_map;
  if (h.background || h.background_path.empty()) return setup;
  auto s = std::make_shared<Setup>(*setup);
  s->config.height_map.background =
      std::make_shared<const Image<float>>(pipeline::load_depth(h.background_path, camera, s->config.depth));
  return s;
}

// One frame's arguments, checked while the GIL is held.
struct FrameArgs {
  CameraIntrinsics camera;
  DepthArray depth;
  MaskArray mask;
  double depth_scale = 0.0;
};

FrameArgs frame_args(py::handle depth, py::handle camera, py::handle workspace_mask, py::handle depth_scale,
                     const Setup& setup) {
  FrameArgs a;
  a.camera = camera_arg(camera);
  a.depth = check_depth(depth, a.camera);
  a.mask = check_mask(workspace_mask, a.depth.size, "workspace_mask");
  a.depth_scale = depth_scale_arg(depth_scale, a.depth, setup.config.depth.depth_scale);
  return a;
}

class Planner {
 public:
  Planner(py::handle gripper, py::handle config, py::handle calibration, py::handle background)
      : setup_(make_setup(gripper, config, calibration, background)),
        planner_(std::make_unique<pipeline::GraspPlanner>(setup_->gripper, setup_->config, setup_->calibration)) {}

  std::shared_ptr<Result> plan(py::handle depth, py::handle camera, py::handle workspace_mask, py::handle depth_scale,
                               bool maps, bool candidate_maps) {
    const FrameArgs a = frame_args(depth, camera, workspace_mask, depth_scale, *setup_);
    auto out = std::make_shared<Result>();
    out->camera = a.camera;
    out->maps = maps;
    {
      py::gil_scoped_release nogil;
      std::lock_guard lock(mutex_);  // one frame at a time per planner; other planners run in parallel
      decoder_.decode(a.depth, a.camera, a.depth_scale, depth_);
      copy_mask(a.mask, mask_);
      if (auto s = with_background(setup_, a.camera); s != setup_) {
        setup_ = std::move(s);
        planner_ = std::make_unique<pipeline::GraspPlanner>(setup_->gripper, setup_->config, setup_->calibration);
        recording_planner_.reset();
      }
      const PipelineResult& r = candidate_maps ? recording_planner().plan(depth_, a.camera, mask_)
                                               : planner_->plan(depth_, a.camera, mask_);
      // With maps, a copy (into buffers of an earlier result when one came back): moving the
      // result out (release) would make the next frame rebuild the gripper model and kernels.
      if (maps) {
        out->r = pool_->take();
        out->r = r;
        out->pool = pool_;
      } else {
        out->r = light_copy(r);
      }
      out->setup = setup_;
    }
    return out;
  }

  py::object config() const { return from_json(to_json(setup_->config)); }
  py::object gripper() const { return from_json(to_json(setup_->gripper)); }
  py::object calibration() const { return from_json(to_json(setup_->calibration)); }

 private:
  // The same pipeline with graspability.record_maps on, for frames planned with
  // candidate_maps=True (the fast path's planner records nothing).
  pipeline::GraspPlanner& recording_planner() {
    if (!recording_planner_) {
      pipeline::PipelineConfig c = setup_->config;
      c.graspability.record_maps = true;
      recording_planner_ = std::make_unique<pipeline::GraspPlanner>(setup_->gripper, c, setup_->calibration);
    }
    return *recording_planner_;
  }

  std::shared_ptr<const Setup> setup_;
  std::unique_ptr<pipeline::GraspPlanner> planner_;
  std::unique_ptr<pipeline::GraspPlanner> recording_planner_;
  std::mutex mutex_;
  std::shared_ptr<ResultPool> pool_ = std::make_shared<ResultPool>();
  DepthDecoder decoder_;
  Image<float> depth_;
  Image<std::uint8_t> mask_;
};

// fge.plan: pipeline::run_pipeline, the library's one-shot; the result keeps every map.
std::shared_ptr<Result> plan_once(py::handle depth, py::handle camera, py::handle gripper, py::handle config,
                                  py::handle calibration, py::handle workspace_mask, py::handle depth_scale,
                                  py::handle background, bool candidate_maps) {
  std::shared_ptr<const Setup> setup = make_setup(gripper, config, calibration, background);
  const FrameArgs a = frame_args(depth, camera, workspace_mask, depth_scale, *setup);
  auto out = std::make_shared<Result>();
  out->camera = a.camera;
  out->maps = true;
  py::gil_scoped_release nogil;
  Image<float> image;
  Image<std::uint8_t> mask;
  DepthDecoder().decode(a.depth, a.camera, a.depth_scale, image);
  copy_mask(a.mask, mask);
  setup = with_background(setup, a.camera);
  pipeline::PipelineConfig run_config = setup->config;
  run_config.graspability.record_maps = candidate_maps;
  out->r = pipeline::run_pipeline(image, a.camera, setup->gripper, run_config, setup->calibration, mask);
  out->setup = std::move(setup);
  return out;
}

py::object graspable_maps(const Result& self, py::handle owner) {
  self.require_maps("graspable");
  py::list out;
  for (const pipeline::CandidateGrasp& c : self.r.candidates) {
    py::dict d;
    d["candidate"] = c.candidate;
    d["roi"] = py::make_tuple(c.roi.x, c.roi.y, c.roi.width, c.roi.height);
    d["graspable"] = c.graspable.empty() ? py::none() : py::object(view(c.graspable, owner));
    out.append(d);
  }
  return out;
}

py::tuple rect_tuple(const Rect& r) { return py::make_tuple(r.x, r.y, r.width, r.height); }

// Same-sized images as one C-order (count, height, width) array (the layout of --dump-maps' .npy).
template <class T>
py::object stack(const std::vector<Image<T>>& images) {
  if (images.empty()) return py::none();
  const Image<T>& first = images.front();
  py::array_t<T> a({static_cast<py::ssize_t>(images.size()), static_cast<py::ssize_t>(first.height()),
                    static_cast<py::ssize_t>(first.width())});
  T* out = a.mutable_data();
  for (const Image<T>& image : images) out = std::copy(image.data(), image.data() + image.pixels().size(), out);
  return a;
}

// Per candidate the recorded intermediate maps (graspability.record_maps), None where there are none.
py::list recorded_maps(const Result& self, py::handle owner) {
  // Every evaluated candidate has maps when they were recorded (skipped ones never do).
  for (const pipeline::CandidateGrasp& c : self.r.candidates)
    if (c.skipped.empty() && !c.maps) throw Error("candidate_maps", "this result holds no candidate maps: plan with candidate_maps=True");
  py::list out;
  for (const pipeline::CandidateGrasp& c : self.r.candidates) {
    if (!c.maps) {
      out.append(py::none());
      continue;
    }
    const pipeline::CandidateMaps& m = *c.maps;
    py::dict d;
    d["candidate"] = c.candidate;
    d["roi"] = rect_tuple(c.roi);
    d["window"] = rect_tuple(m.window);
    d["thetas"] = self.r.gripper.thetas;
    d["contact_threshold"] = m.contact_threshold;
    d["W_t"] = view(m.contact_region, owner);
    d["W_c"] = m.collision_region.empty() ? py::object(py::none()) : py::object(view(m.collision_region, owner));
    d["T"] = stack(m.contact_counts);
    d["C"] = stack(m.collision_counts);
    d["graspable"] = stack(m.graspable);
    d["G"] = stack(m.graspability);
    out.append(d);
  }
  return out;
}

py::dict gripper_model_dict(const pipeline::GripperModel& g, py::handle owner) {
  py::dict d;
  d["description"] = from_json(to_json(g.description));
  d["pitch_mm"] = g.pitch_mm;
  d["thetas"] = g.thetas;
  py::list contact, collision;
  for (const auto& mask : g.contact) contact.append(owner.is_none() ? copy(mask) : view(mask, owner));
  for (const auto& mask : g.collision) collision.append(owner.is_none() ? copy(mask) : view(mask, owner));
  d["contact"] = contact;
  d["collision"] = collision;
  d["contact_area"] = g.contact_area;
  d["contact_threshold"] = g.contact_threshold;
  d["radius_px"] = g.radius_px();
  return d;
}

py::list polygons(const std::vector<std::vector<Eigen::Vector2d>>& polys) {
  py::list out;
  for (const auto& poly : polys) {
    py::array_t<double> a({static_cast<py::ssize_t>(poly.size()), py::ssize_t{2}});
    auto v = a.mutable_unchecked<2>();
    for (std::size_t k = 0; k < poly.size(); ++k) {
      v(k, 0) = poly[k].x();
      v(k, 1) = poly[k].y();
    }
    out.append(a);
  }
  return out;
}

py::dict outline(const pipeline::GripperModel& model, double theta) {
  const pipeline::GripperOutline o = pipeline::gripper_outline(model, theta);
  py::dict d;
  d["contact"] = polygons(o.contact);
  d["collision"] = polygons(o.collision);
  return d;
}

}  // namespace

void bind_pipeline(py::module_& m) {
  py::class_<Result, std::shared_ptr<Result>>(m, "Result", R"(The result of planning on one frame.

grasps, candidates and the scalars are always there; the images (height_map, valid, labels,
workspace, graspable, gripper_model masks) only when the frame was planned with maps=True
(fge.plan always keeps them). Arrays view the result's memory (no copies).)")
      .def_property_readonly(
          "grasps",
          [](Result& self) {
            if (!self.grasps) self.grasps = from_json(pipeline::grasps_to_json(self.r.grasps));
            return self.grasps;
          },
          "Ranked grasps, best first: a list of dicts with the fields of grasps.json's \"grasps\".")
      .def_property_readonly(
          "candidates", [](const Result& self) { return from_json(pipeline::candidates_to_json(self.r, self.setup->config)); },
          "One dict per candidate segment, as grasps.json's \"candidates\".")
      .def("to_json",
           [](const Result& self) {
             return from_json(pipeline::result_to_json(self.r, self.camera, self.setup->gripper, self.setup->config,
                                                       self.setup->calibration));
           },
           "The document `fge grasp` writes to grasps.json, less fge_version, command and input.")
      .def_property_readonly("pitch_mm", [](const Result& self) { return self.r.pitch_mm; })
      .def_property_readonly("orientations", [](const Result& self) { return self.r.gripper.orientations(); })
      .def_property_readonly("thetas", [](const Result& self) { return self.r.gripper.thetas; },
                             "theta_i of each orientation, radians")
      .def_property_readonly("reference_depth_mm", [](const Result& self) { return self.r.height_map.reference_depth_mm; })
      .def_property_readonly("median_depth_mm", [](const Result& self) { return self.r.height_map.median_depth_mm; })
      .def_property_readonly("valid_pixels", [](const Result& self) { return self.r.height_map.valid_count; })
      .def_property_readonly("regions", [](const Result& self) { return self.r.segmentation.region_count; })
      .def_property_readonly("camera", [](const Result& self) { return from_json(to_json(self.camera)); })
      .def_property_readonly("has_maps", [](const Result& self) { return self.maps; })
      .def_property_readonly(
          "times",
          [](const Result& self) {
            const pipeline::StageTimes& t = self.r.times;
            py::dict d;
            d["height_map_ms"] = t.height_map_ms;
            d["gripper_ms"] = t.gripper_ms;
            d["segmentation_ms"] = t.segmentation_ms;
            d["graspability_ms"] = t.graspability_ms;
            d["total_ms"] = t.total_ms;
            return d;
          },
          "Stage times of this frame in ms (as timing.json).")
      .def_property_readonly(
          "height_map",
          [](py::object self) {
            const Result& r = self.cast<const Result&>();
            r.require_maps("height_map");
            return view(r.r.height_map.height, self);
          },
          "W(x, y): mm above the reference plane, float32 (meaningless where valid is 0).")
      .def_property_readonly(
          "valid",
          [](py::object self) {
            const Result& r = self.cast<const Result&>();
            r.require_maps("valid");
            return view(r.r.height_map.valid, self);
          },
          "1 where the depth had a measurement, uint8.")
      .def_property_readonly(
          "labels",
          [](py::object self) {
            const Result& r = self.cast<const Result&>();
            r.require_maps("labels");
            return view(r.r.segmentation.labels, self);
          },
          "Segment label per pixel, int32 (0 = edge, invalid or outside the workspace); candidates' "
          "\"label\" field names theirs.")
      .def_property_readonly(
          "workspace",
          [](py::object self) {
            const Result& r = self.cast<const Result&>();
            r.require_maps("workspace");
            return view(r.r.segmentation.workspace, self);
          },
          "1 inside the workspace, uint8.")
      .def_property_readonly(
          "candidate_labels",
          [](const Result& self) {
            std::vector<int> labels;
            for (const auto& c : self.r.segmentation.candidates) labels.push_back(c.label);
            return labels;
          },
          "The label (in `labels`) of each candidate, in candidate order.")
      .def_property_readonly(
          "graspable", [](py::object self) { return graspable_maps(self.cast<const Result&>(), self); },
          "Per candidate: {candidate, roi (x, y, w, h), graspable}, graspable = 1 where f > 0 for some "
          "orientation (roi-sized uint8; None when the configuration's keep_maps is off).")
      .def_property_readonly(
          "candidate_maps", [](py::object self) { return recorded_maps(self.cast<const Result&>(), self); },
          R"(Per candidate (None when skipped) its intermediate maps, the paper's Fig. 7; needs candidate_maps=True.

{candidate, roi, window (x, y, w, h), thetas, contact_threshold (t_i), W_t (eq. 8, window-sized
uint8), W_c (eq. 9; None for vacuum), T (eq. 10, int32 (N, roi_h, roi_w)), C (eq. 11; None for
vacuum), graspable (the input of eq. 12, uint8 (N, roi_h, roi_w)), G (eq. 12, float32 (N, roi_h,
roi_w))}. Element [i, y, x] of a roi-sized map is image pixel (roi.x + x, roi.y + y); W_t and W_c
cover the window. The arrays of `fge grasp --dump-maps`, value for value.)")
      .def_property_readonly(
          "gripper_model",
          [](py::object self) {
            const Result& r = self.cast<const Result&>();
            r.require_maps("gripper_model");
            return gripper_model_dict(r.r.gripper, self);
          },
          "The gripper at this frame's pitch: thetas, contact and collision masks per orientation "
          "(H_t^i, H_c^i), contact_area, contact_threshold.")
      .def(
          "outline",
          [](const Result& self, int rank) {
            self.require_maps("outline");
            if (rank < 1 || rank > static_cast<int>(self.r.grasps.size()))
              throw Error("rank", "must be between 1 and " + std::to_string(self.r.grasps.size()));
            return outline(self.r.gripper, self.r.grasps[rank - 1].theta);
          },
          py::arg("rank") = 1,
          "The gripper's contact and collision polygons for grasp `rank` (pixel offsets from its pixel).")
      .def(
          "write_overlay",
          [](const Result& self, const std::string& path) {
            self.require_maps("write_overlay");
            py::gil_scoped_release nogil;
            pipeline::write_overlay(self.r, path);
          },
          py::arg("path"), "Writes overlay.png as `fge grasp` draws it.");

  py::class_<Planner>(m, "Planner", R"(The pipeline for many frames of one gripper and configuration.

The gripper model, prepared kernels and buffers are kept between frames; results equal fge.plan's
on the same frame. Thread-safe: concurrent plan() calls on one planner run one at a time, and
planners in different threads run in parallel (the GIL is released during the C++ work).

gripper: a shipped gripper's name ("two_finger", "vacuum", ...), a gripper JSON path, or a dict
shaped like one. config: None, a dict shaped like a --config file (sections depth, height_map,
segmentation, graspability, working_distance_mm; any subset), or its path. calibration: None
(identity), a dict {R_sh, t_sh, theta_offset} or its path. background: a depth array of the empty
bin (as plan's depth), or None.)")
      .def(py::init<py::handle, py::handle, py::handle, py::handle>(), py::arg("gripper") = "two_finger",
           py::arg("config") = py::none(), py::arg("calibration") = py::none(), py::arg("background") = py::none())
      .def("plan", &Planner::plan, py::arg("depth"), py::arg("camera"), py::arg("workspace_mask") = py::none(),
           py::arg("depth_scale") = py::none(), py::arg("maps") = false, py::arg("candidate_maps") = false,
           R"(Plans on one frame and returns a fge.Result.

depth: float32 mm or uint16 (x depth_scale mm; None = the configuration's, else the camera's), 2-D,
C-contiguous, 0 = no measurement; NaN, infinite or negative values are refused. camera: a dict
shaped like camera.json or its path; its width and height must match the depth. workspace_mask:
bool or uint8, non-zero = candidates may come from there. maps=True keeps the images in the
result (the planner then allocates fresh buffers for the next frame). candidate_maps=True records
every candidate's intermediate maps (Result.candidate_maps), with or without maps.)")
      .def_property_readonly("config", &Planner::config, "The full configuration used (every key), as a dict.")
      .def_property_readonly("gripper", &Planner::gripper, "The gripper description, as a dict.")
      .def_property_readonly("calibration", &Planner::calibration, "The hand-eye calibration, as a dict.");

  m.def("plan", &plan_once, py::arg("depth"), py::arg("camera"), py::arg("gripper") = "two_finger",
        py::arg("config") = py::none(), py::arg("calibration") = py::none(), py::arg("workspace_mask") = py::none(),
        py::arg("depth_scale") = py::none(), py::arg("background") = py::none(), py::arg("candidate_maps") = false,
        R"(The pipeline once on one frame (pipeline::run_pipeline); the result keeps every map.

Arguments as fge.Planner(gripper, config, calibration, background) and its plan().)");
  m.def(
      "load_depth",
      [](py::handle path, py::handle camera, py::handle config) {
        std::string p;
        if (!as_path(path, p)) throw Error("path", "must be a str or os.PathLike");
        const CameraIntrinsics cam = camera_arg(camera);
        const pipeline::PipelineConfig c = pipeline_config_arg(config);
        Image<float> depth;
        {
          py::gil_scoped_release nogil;
          depth = pipeline::load_depth(p, cam, c.depth);
        }
        return take(std::move(depth));
      },
      py::arg("path"), py::arg("camera"), py::arg("config") = py::none(),
      "Reads a depth file as `fge grasp --depth` does (16/8-bit PNG, .npy, TIFF, EXR; the "
      "configuration's depth section) into float32 mm, 0 = no measurement.");
  m.def(
      "load_camera", [](py::handle path) { return from_json(to_json(camera_arg(path))); }, py::arg("path"),
      "Reads a camera file (BOP camera.json or a 3x3 matrix) into a camera dict.");
  m.def(
      "load_gripper", [](py::handle gripper) { return from_json(to_json(gripper_arg(gripper))); },
      py::arg("gripper"), "A gripper description (shipped name, path or dict), checked, as a dict.");
  m.def(
      "load_config", [](py::handle config) { return from_json(to_json(pipeline_config_arg(config))); },
      py::arg("config") = py::none(),
      "A pipeline configuration (None = the defaults, a partial dict or a path), checked and completed, as a dict.");
  m.def("gripper_names", []() {
    std::vector<std::string> names;
    for (const char* n : {"two_finger", "vacuum", "three_finger_closing", "three_finger_opening", "mask_pair"})
      names.push_back(n);
    return names;
  }, "The grippers shipped in grippers/ (pass a name where a gripper is asked for).");
  m.def(
      "gripper_model",
      [](py::handle gripper, double pitch_mm, int orientations) {
        const pipeline::GripperDescription g = gripper_arg(gripper);
        pipeline::GripperModel model;
        {
          py::gil_scoped_release nogil;
          model = pipeline::build_gripper_model(g, pitch_mm, orientations);
        }
        return gripper_model_dict(model, py::none());
      },
      py::arg("gripper"), py::arg("pitch_mm"), py::arg("orientations") = 8,
      "The gripper rasterised at pitch_mm per pixel in N orientations: thetas, contact masks H_t^i, "
      "collision masks H_c^i (uint8 0/1, odd sizes, anchored at the centre), contact_area, contact_threshold.");
  m.def(
      "builtin_scene",
      []() {
        const pipeline::SyntheticScene scene = pipeline::builtin_scene();
        py::dict d;
        d["camera"] = from_json(to_json(scene.camera));
        d["depth"] = take(pipeline::render_depth(scene));
        return d;
      },
      "The built-in synthetic frame of `fge grasp` without --depth: {depth (float32 mm), camera}.");
}

}  // namespace fge::python
