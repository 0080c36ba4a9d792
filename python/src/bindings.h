#pragma once
// One function per library the module exposes; module.cpp calls them in dependency order.

#include <pybind11/pybind11.h>

namespace fge::python {

void bind_pipeline(pybind11::module_& m);   // bind_pipeline.cpp: Planner, Result, files, gripper models
void bind_kernels(pybind11::module_& m);    // bind_kernels.cpp: count kernels by name
void bind_sensor(pybind11::module_& m);     // bind_sensor.cpp: meshes, Sensor, render
void bind_datasets(pybind11::module_& m);   // bind_datasets.cpp: piles, generate_scene, datasets
void bind_analysis(pybind11::module_& m);   // bind_analysis.cpp: compare_kernels
void bind_judge(pybind11::module_& m);      // bind_judge.cpp: ground truth, the judge
void bind_trials(pybind11::module_& m);     // bind_trials.cpp: bin-clearing episodes

}  // namespace fge::python
