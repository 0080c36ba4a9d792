// The Python module fge._fge: the libraries' C++ API with numpy in and out. The package fge
// (python/fge/__init__.py) re-exports it with a few pure-Python helpers.

#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "bindings.h"
#include "convert.h"
#include "fge/core/error.h"
#include "fge/pipeline/pipeline.h"

namespace fge::python {
namespace {

// fge.Error: every fge::Error (bad input, bad arrays) arrives as this, a ValueError whose str()
// is fge's message ("<input>: <what is wrong>") and whose .input / .message hold the two parts.
void register_error(py::module_& m) {
  static py::exception<Error> error(m, "Error", PyExc_ValueError);
  error.doc() = "fge's error: str(e) is '<input>: <what is wrong>'; e.input and e.message hold the parts.";
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const Error& e) {
      py::object instance = py::reinterpret_borrow<py::object>(error)(e.what());
      instance.attr("input") = e.input();
      instance.attr("message") = e.message();
      PyErr_SetObject(error.ptr(), instance.ptr());
    }
  });
}

}  // namespace
}  // namespace fge::python

PYBIND11_MODULE(_fge, m) {
  using namespace fge::python;
  m.doc() = "fge: fast graspability evaluation (Domae et al.) -- the C++ library as a Python module.";
  m.attr("__version__") = FGE_VERSION;
  register_error(m);
  m.def("_set_gripper_dir", &set_gripper_dir, "Where the shipped grippers are (set by the package on import).");
  m.def(
      "_grasp_template",
      []() {
        // One grasp with every field set, so the structured dtype follows grasps_to_json's fields.
        fge::pipeline::Grasp g;
        g.depth_source = "contact region";
        g.pose.sensor_mm.setZero();
        g.pose.world_mm.setZero();
        g.pose.world_rotation.setIdentity();
        return from_json(fge::pipeline::grasps_to_json({g}).at(0));
      },
      "A grasp dict with the fields and JSON types of grasps.json (for fge.grasp_array).");
  bind_pipeline(m);
  bind_kernels(m);
  bind_sensor(m);
  bind_datasets(m);
  bind_analysis(m);
  bind_judge(m);
  bind_trials(m);
}
