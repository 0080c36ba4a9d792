#include "convert.h"

#include <cmath>
#include <filesystem>
#include <limits>

#include "fge/core/depth_codec.h"
#include "fge/core/error.h"
#include "fge/core/json.h"

namespace fge::python {
namespace {

std::string& gripper_dir() {
  static std::string dir;
  return dir;
}

std::string type_name(py::handle object) { return py::str(py::type::handle_of(object).attr("__name__")); }

}  // namespace

void set_gripper_dir(const std::string& dir) { gripper_dir() = dir; }
const std::string& shipped_gripper_dir() { return gripper_dir(); }

nlohmann::json to_json(py::handle o, const std::string& what) {
  if (o.is_none()) return nullptr;
  if (py::isinstance<py::bool_>(o)) return o.cast<bool>();
  if (py::isinstance<py::int_>(o)) {
    // As nlohmann's parser stores them (non-negative: unsigned), so a dict reads like the same
    // file would. Python ints are unbounded: keep what fits, refuse the rest.
    try {
      if (o.cast<py::int_>() >= py::int_(0)) return o.cast<std::uint64_t>();
      return o.cast<std::int64_t>();
    } catch (const py::cast_error&) {
      throw Error(what, "integer " + std::string(py::str(o)) + " does not fit in 64 bits");
    }
  }
  if (py::isinstance<py::float_>(o)) {
    const double v = o.cast<double>();
    if (!std::isfinite(v)) throw Error(what, "must be finite, not " + std::string(py::str(o)));
    return v;
  }
  if (py::isinstance<py::str>(o)) return o.cast<std::string>();
  if (py::isinstance<py::dict>(o)) {
    nlohmann::json j = nlohmann::json::object();
    for (auto [key, value] : o.cast<py::dict>()) {
      if (!py::isinstance<py::str>(key))
        throw Error(what, "dictionary keys must be strings, not " + type_name(key) + " " + std::string(py::repr(key)));
      const std::string k = key.cast<std::string>();
      j[k] = to_json(value, json::join_path(what, k));
    }
    return j;
  }
  if (py::isinstance<py::list>(o) || py::isinstance<py::tuple>(o)) {
    nlohmann::json j = nlohmann::json::array();
    std::size_t i = 0;
    for (py::handle item : o) j.push_back(to_json(item, what + "[" + std::to_string(i++) + "]"));
    return j;
  }
  // numpy scalars and arrays (and anything else with a JSON-shaped .tolist()).
  if (py::hasattr(o, "tolist")) return to_json(o.attr("tolist")(), what);
  std::string path;
  if (as_path(o, path)) return path;
  throw Error(what, "a " + type_name(o) + " cannot be written as JSON (use dict, list, str, int, float, bool or None)");
}

namespace {

// JSON -> a new Python reference, straight through the C API (a grasps list is a few hundred
// objects per frame: pybind11's accessors cost several times the objects themselves).
PyObject* new_from_json(const nlohmann::json& j) {
  using T = nlohmann::json::value_t;
  switch (j.type()) {
    case T::boolean: return PyBool_FromLong(j.get<bool>() ? 1 : 0);
    case T::number_integer: return PyLong_FromLongLong(j.get<std::int64_t>());
    case T::number_unsigned: return PyLong_FromUnsignedLongLong(j.get<std::uint64_t>());
    case T::number_float: return PyFloat_FromDouble(j.get<double>());
    case T::string: {
      const std::string& v = j.get_ref<const std::string&>();
      return PyUnicode_FromStringAndSize(v.data(), static_cast<Py_ssize_t>(v.size()));
    }
    case T::array: {
      PyObject* list = PyList_New(static_cast<Py_ssize_t>(j.size()));
      if (!list) return nullptr;
      Py_ssize_t i = 0;
      for (const nlohmann::json& item : j) {
        PyObject* v = new_from_json(item);
        if (!v) {
          Py_DECREF(list);
          return nullptr;
        }
        PyList_SET_ITEM(list, i++, v);  // steals v
      }
      return list;
    }
    case T::object: {
      PyObject* dict = PyDict_New();
      if (!dict) return nullptr;
      for (auto it = j.begin(); it != j.end(); ++it) {
        const std::string& k = it.key();
        PyObject* key = PyUnicode_FromStringAndSize(k.data(), static_cast<Py_ssize_t>(k.size()));
        PyObject* v = key ? new_from_json(it.value()) : nullptr;
        const bool ok = v && PyDict_SetItem(dict, key, v) == 0;
        Py_XDECREF(key);
        Py_XDECREF(v);
        if (!ok) {
          Py_DECREF(dict);
          return nullptr;
        }
      }
      return dict;
    }
    default: Py_RETURN_NONE;  // null; binary and discarded values never come out of the library's writers
  }
}

}  // namespace

py::object from_json(const nlohmann::json& j) {
  PyObject* o = new_from_json(j);
  if (!o) throw py::error_already_set();
  return py::reinterpret_steal<py::object>(o);
}

bool as_path(py::handle o, std::string& path) {
  if (py::isinstance<py::str>(o)) {
    path = o.cast<std::string>();
    return true;
  }
  // Dicts, arrays and None are never paths: answered without the os.PathLike check (an ABC
  // isinstance costs tens of microseconds, on every frame a planner plans).
  if (o.is_none() || py::isinstance<py::dict>(o) || py::isinstance<py::array>(o)) return false;
  const py::object os = py::module_::import("os");
  if (py::isinstance(o, os.attr("PathLike"))) {
    path = py::str(os.attr("fspath")(o)).cast<std::string>();
    return true;
  }
  return false;
}

CameraIntrinsics camera_arg(py::handle camera) {
  std::string path;
  if (as_path(camera, path)) return load_camera(path);
  if (py::isinstance<py::dict>(camera)) return camera_from_json(to_json(camera, "camera"), "camera");
  throw Error("camera", "must be a dict shaped like camera.json or the path of a camera file, not a " + type_name(camera));
}

std::string resolve_gripper(const std::string& name) {
  if (name.find('/') != std::string::npos || name.ends_with(".json")) return name;
  return gripper_dir() + "/" + name + ".json";
}

pipeline::GripperDescription gripper_arg(py::handle gripper) {
  std::string path;
  if (as_path(gripper, path)) return pipeline::load_gripper(resolve_gripper(path));
  if (py::isinstance<py::dict>(gripper)) return pipeline::gripper_from_json(to_json(gripper, "gripper"), "gripper");
  throw Error("gripper", "must be a dict shaped like a gripper file, its path, or a shipped gripper's name, not a " +
                             type_name(gripper));
}

pipeline::PipelineConfig pipeline_config_arg(py::handle config) {
  if (config.is_none()) return {};
  std::string path;
  if (as_path(config, path)) return pipeline::load_pipeline_config(path);
  if (!py::isinstance<py::dict>(config))
    throw Error("config", "must be None, a dict shaped like a --config file, or its path, not a " + type_name(config));
  pipeline::PipelineConfig c;
  pipeline::from_json(to_json(config, "config"), c, "config");
  return c;
}

pipeline::HandEyeCalibration calibration_arg(py::handle calibration) {
  if (calibration.is_none()) return {};
  std::string path;
  if (as_path(calibration, path)) return pipeline::load_calibration(path);
  if (!py::isinstance<py::dict>(calibration))
    throw Error("calibration", "must be None, a dict {R_sh, t_sh, theta_offset} or its path, not a " +
                                   type_name(calibration));
  return pipeline::calibration_from_json(to_json(calibration, "calibration"), "calibration");
}

// ---- arrays --------------------------------------------------------------------------------

namespace {

std::string shape_text(const py::array& a) {
  std::string s = "(";
  for (py::ssize_t d = 0; d < a.ndim(); ++d) s += (d ? ", " : "") + std::to_string(a.shape(d));
  return s + (a.ndim() == 1 ? ",)" : ")");
}

py::array as_array(py::handle a, const std::string& what) {
  if (!py::isinstance<py::array>(a))
    throw Error(what, "must be a numpy array, not a " + type_name(a) + " (use numpy.asarray)");
  return py::reinterpret_borrow<py::array>(a);
}

void check_2d_contiguous(const py::array& a, const std::string& what) {
  if (a.ndim() != 2) throw Error(what, "must be a 2-D array (height, width), not of shape " + shape_text(a));
  if (a.shape(0) <= 0 || a.shape(1) <= 0) throw Error(what, "has no pixels (shape " + shape_text(a) + ")");
  if (a.shape(0) > 100000 || a.shape(1) > 100000) throw Error(what, "is too large (shape " + shape_text(a) + ")");
  if (!(a.flags() & py::array::c_style))
    throw Error(what, "must be C-contiguous (row-major, no gaps), this one has strides (" + std::to_string(a.strides(0)) +
                          ", " + std::to_string(a.strides(1)) + "): pass numpy.ascontiguousarray(" + what + ")");
}

std::string dtype_text(const py::array& a) { return py::str(a.dtype()); }

}  // namespace

template <class T>
py::array_t<T> checked_image(py::handle h, const std::string& what, const char* dtype_name) {
  py::array a = as_array(h, what);
  if (!a.dtype().equal(py::dtype::of<T>()))
    throw Error(what, std::string("must have dtype ") + dtype_name + ", not " + dtype_text(a));
  check_2d_contiguous(a, what);
  return py::reinterpret_borrow<py::array_t<T>>(a);
}
template py::array_t<float> checked_image<float>(py::handle, const std::string&, const char*);
template py::array_t<std::uint8_t> checked_image<std::uint8_t>(py::handle, const std::string&, const char*);
template py::array_t<std::uint16_t> checked_image<std::uint16_t>(py::handle, const std::string&, const char*);
template py::array_t<std::int32_t> checked_image<std::int32_t>(py::handle, const std::string&, const char*);

namespace {

// The first pixel that is not a depth in mm (NaN, infinite or negative), as "(x, y) = value".
std::string first_bad_pixel(const float* d, int width, std::size_t n) {
  for (std::size_t k = 0; k < n; ++k)
    if (!(d[k] >= 0.0f) || std::isinf(d[k]))
      return "(x " + std::to_string(k % width) + ", y " + std::to_string(k / width) + ") = " + std::to_string(d[k]);
  return "";
}

}  // namespace

DepthArray check_depth(py::handle depth, const CameraIntrinsics& camera, const std::string& what) {
  DepthArray d;
  d.what = what;
  d.array = as_array(depth, what);
  const py::array& a = d.array;
  d.is_float = a.dtype().equal(py::dtype::of<float>());
  if (!d.is_float && !a.dtype().equal(py::dtype::of<std::uint16_t>()))
    throw Error(what, "must have dtype float32 (mm, 0 = no measurement) or uint16 (x depth_scale mm), not " +
                          dtype_text(a) +
                          (a.dtype().equal(py::dtype::of<double>()) ? " (use depth.astype(numpy.float32))" : ""));
  check_2d_contiguous(a, what);
  d.size = {static_cast<int>(a.shape(1)), static_cast<int>(a.shape(0))};
  if ((camera.width > 0 || camera.height > 0) && (camera.width != d.size.width || camera.height != d.size.height))
    throw Error(what, "array is " + std::to_string(d.size.width) + "x" + std::to_string(d.size.height) + " (shape " +
                          shape_text(a) + ") but the camera is " + std::to_string(camera.width) + "x" +
                          std::to_string(camera.height));
  return d;
}

void DepthDecoder::decode(const DepthArray& d, const CameraIntrinsics& camera, double depth_scale, Image<float>& out) {
  const std::size_t n = static_cast<std::size_t>(d.size.width) * static_cast<std::size_t>(d.size.height);
  out.resize(d.size.width, d.size.height);
  float* dst = out.data();
  if (d.is_float) {
    const float* src = static_cast<const float*>(d.array.data());
    // Copy and check in one pass (vectorised): NaN and negatives fail `v >= 0`, +inf `v <= max`.
    std::uint32_t bad = 0;
    for (std::size_t k = 0; k < n; ++k) {
      const float v = src[k];
      bad |= static_cast<std::uint32_t>(!(v >= 0.0f)) | static_cast<std::uint32_t>(v > std::numeric_limits<float>::max());
      dst[k] = v;
    }
    if (bad)
      throw Error(d.what, "holds a value that is not a depth in mm at " + first_bad_pixel(src, d.size.width, n) +
                              " (NaN, infinite or negative); mark pixels without a measurement with 0");
    return;
  }
  const double scale = depth_scale > 0 ? depth_scale : camera.depth_scale;
  if (!(scale > 0) || !std::isfinite(scale)) throw Error("depth_scale", "must be a positive number of mm per unit");
  if (table_.empty() || table_scale_ != scale) {
    // The one 16-bit codec, so an array holds what a PNG of the same values gives.
    table_.resize(65536);
    for (std::size_t v = 0; v < table_.size(); ++v)
      table_[v] = static_cast<float>(decode_depth16(static_cast<std::uint16_t>(v), scale));
    table_scale_ = scale;
  }
  const auto* src = static_cast<const std::uint16_t*>(d.array.data());
  const float* table = table_.data();
  for (std::size_t k = 0; k < n; ++k) dst[k] = table[src[k]];
}

void depth_into(py::handle depth, const CameraIntrinsics& camera, double depth_scale, Image<float>& out,
                const std::string& what) {
  const DepthArray d = check_depth(depth, camera, what);
  py::gil_scoped_release nogil;
  DepthDecoder().decode(d, camera, depth_scale, out);
}

double depth_scale_arg(py::handle depth_scale, const DepthArray& depth, double config_scale) {
  if (depth_scale.is_none()) return config_scale;
  const double s = depth_scale.cast<double>();
  if (!(s > 0) || !std::isfinite(s)) throw Error("depth_scale", "must be a positive number of mm per unit");
  if (depth.is_float) throw Error("depth_scale", "applies to uint16 depth only; float32 depth is in mm");
  return s;
}

MaskArray check_mask(py::handle mask, Size size, const std::string& what, bool any_size) {
  MaskArray m;
  if (mask.is_none()) return m;
  m.array = as_array(mask, what);
  const py::array& a = m.array;
  if (!a.dtype().equal(py::dtype::of<bool>()) && !a.dtype().equal(py::dtype::of<std::uint8_t>()))
    throw Error(what, "must have dtype bool or uint8 (non-zero = set), not " + dtype_text(a));
  check_2d_contiguous(a, what);
  if (any_size) size = {static_cast<int>(a.shape(1)), static_cast<int>(a.shape(0))};
  if (a.shape(1) != size.width || a.shape(0) != size.height)
    throw Error(what, "is " + std::to_string(a.shape(1)) + "x" + std::to_string(a.shape(0)) + " but must be " +
                          std::to_string(size.width) + "x" + std::to_string(size.height));
  m.size = size;
  return m;
}

void copy_mask(const MaskArray& m, Image<std::uint8_t>& out, bool keep_values) {
  if (!m.array) {
    out = {};
    return;
  }
  out.resize(m.size.width, m.size.height);
  const auto* src = static_cast<const std::uint8_t*>(m.array.data());
  if (keep_values)
    std::copy(src, src + out.pixels().size(), out.data());
  else
    for (std::size_t k = 0; k < out.pixels().size(); ++k) out.data()[k] = src[k] ? 1 : 0;
}

py::array matrix4(const Eigen::Isometry3d& pose) {
  py::array_t<double> a({4, 4});
  auto m = a.mutable_unchecked<2>();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) m(r, c) = pose.matrix()(r, c);
  return a;
}

py::array matrix4(const Eigen::Isometry3f& pose) { return matrix4(Eigen::Isometry3d(pose.cast<double>())); }

Eigen::Isometry3d isometry_arg(py::handle matrix, const std::string& what) {
  py::array a = py::array::ensure(matrix, py::array::c_style | py::array::forcecast);
  if (!a || a.ndim() != 2 || a.shape(0) != 4 || a.shape(1) != 4)
    throw Error(what, "must be a 4x4 homogeneous matrix (rotation and translation in mm)");
  py::array_t<double, py::array::c_style | py::array::forcecast> m(a);
  auto v = m.unchecked<2>();
  Eigen::Matrix4d M;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) {
      if (!std::isfinite(v(r, c))) throw Error(what, "holds a non-finite value");
      M(r, c) = v(r, c);
    }
  const Eigen::Matrix3d R = M.block<3, 3>(0, 0);
  if ((R.transpose() * R - Eigen::Matrix3d::Identity()).norm() > 1e-4 || R.determinant() < 0 ||
      (M.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).norm() > 1e-9)
    throw Error(what, "is not a rigid transform (its 3x3 block must be a rotation, its last row 0 0 0 1)");
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = R;
  pose.translation() = M.block<3, 1>(0, 3);
  return pose;
}

}  // namespace fge::python
