"""fge: fast graspability evaluation (Domae et al.) as a Python module.

The C++ library with numpy in and out: the grasp pipeline (fge.plan, fge.Planner), the count
kernels by name (fge.PreparedKernel, fge.count, fge.compare_kernels), the structured-light sensor
(fge.Sensor, fge.render), piles and datasets (fge.generate_scene, fge.write_dataset, fge.Dataset),
the judge (fge.ground_truth, fge.judge) and bin-clearing episodes (fge.BinClearing, with fge's
planners or one written in Python).
Cameras, grippers and configurations are the dicts the command line's JSON files hold (or those
files' paths); every bad input raises fge.Error with fge's message.
"""

import os as _os

import numpy as _np

from . import _fge
from ._fge import *  # noqa: F401,F403  (the bound API)
from ._fge import Error, Planner, PreparedKernel, Result, __version__, plan  # noqa: F401

_fge._set_gripper_dir(_os.path.join(_os.path.dirname(_os.path.abspath(__file__)), "grippers"))


def count(kernel, image, masks, roi=None, border=0, threads=1):
    """count_i over `roi` of `image` with mask_i, by the kernel named `kernel` (one-shot)."""
    return PreparedKernel(kernel, masks, _np.shape(image), threads).count(image, roi, border)


def decide(kernel, image, masks, thresholds, roi=None, border=0, threads=1):
    """count_i >= thresholds[i] over `roi`, by the kernel named `kernel` (one-shot)."""
    return PreparedKernel(kernel, masks, _np.shape(image), threads).decide(image, thresholds, roi, border)


def _field_dtype(name, value, strings):
    if isinstance(value, bool):
        return (name, _np.bool_)
    if isinstance(value, int):
        return (name, _np.int64)
    if isinstance(value, float):
        return (name, _np.float64)
    if isinstance(value, str):
        return (name, "U%d" % max([16] + [len(s) for s in strings]))
    shape = _np.shape(value)
    kind = _np.int64 if all(type(v) is int for v in _flatten(value)) else _np.float64
    return (name, kind, shape)


def _flatten(value):
    for v in value:
        if isinstance(v, list):
            yield from _flatten(v)
        else:
            yield v


def grasp_dtype(grasps=()):
    """The structured dtype of fge.grasp_array: one field per key of grasps.json's grasps, in its
    order and JSON types (ints int64, numbers float64, lists as sub-arrays, strings unicode)."""
    template = _fge._grasp_template()
    return _np.dtype([_field_dtype(k, v, [g[k] for g in grasps] if isinstance(v, str) else ())
                      for k, v in template.items()])


def grasp_array(grasps):
    """Grasps (a list of dicts as Result.grasps or grasps.json hold) as a numpy structured array."""
    grasps = list(grasps)
    dtype = grasp_dtype(grasps)
    out = _np.zeros(len(grasps), dtype=dtype)
    for i, g in enumerate(grasps):
        if set(g) != set(dtype.names):
            raise Error("grasps[%d]: fields %s differ from grasps.json's %s" % (i, sorted(g), sorted(dtype.names)))
        out[i] = tuple(g[k] for k in dtype.names)
    return out


Result.grasp_array = property(lambda self: grasp_array(self.grasps),
                              doc="The grasps as a numpy structured array (fge.grasp_array).")
