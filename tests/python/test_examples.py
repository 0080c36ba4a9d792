"""Every script in examples/python runs (non-interactively, Agg backend) and writes its pictures."""

import os
import subprocess
import sys

import pytest

from conftest import SOURCE_DIR

EXAMPLES = os.path.join(SOURCE_DIR, "examples", "python")
DATA = os.path.join(os.path.dirname(os.path.abspath(__file__)), "data")


def run(script, *args, cwd):
    env = dict(os.environ, MPLBACKEND="Agg")
    p = subprocess.run([sys.executable, os.path.join(EXAMPLES, script), *map(str, args)], capture_output=True,
                       text=True, env=env, cwd=cwd)
    assert p.returncode == 0, p.stderr
    return p.stdout


def test_every_example_is_tested():
    tested = {"plan_overlay.py", "plot_kernel_bench.py", "plot_graspability_maps.py", "pile_plan_judge.py",
              "clear_bin.py"}
    assert {f for f in os.listdir(EXAMPLES) if f.endswith(".py")} == tested


def test_plan_overlay(tmp_path):
    out = run("plan_overlay.py", "--out", tmp_path / "o.png", cwd=tmp_path)
    assert "grasps" in out and (tmp_path / "o.png").stat().st_size > 10000


def test_plan_overlay_on_a_file(tmp_path):
    import fge
    scene = fge.builtin_scene()
    import numpy as np
    np.save(tmp_path / "d.npy", scene["depth"] / 1000.0)  # metres, the .npy default
    import json
    (tmp_path / "c.json").write_text(json.dumps(scene["camera"]))
    run("plan_overlay.py", "--depth", tmp_path / "d.npy", "--camera", tmp_path / "c.json", "--gripper", "vacuum",
        "--out", tmp_path / "v.png", cwd=tmp_path)
    assert (tmp_path / "v.png").exists()


def test_plot_kernel_bench(tmp_path):
    a, b = os.path.join(DATA, "kernels_a.json"), os.path.join(DATA, "kernels_b.json")
    out = run("plot_kernel_bench.py", a, b, "--out", tmp_path, cwd=tmp_path)
    for name in ("kernels_count.png", "kernels_contact.png", "compare.png"):
        assert (tmp_path / name).stat().st_size > 10000, name
    assert "median ratio" in out


def test_plot_graspability_maps(tmp_path):
    out = run("plot_graspability_maps.py", "--out", tmp_path / "fig7.png", cwd=tmp_path)
    assert "orientations" in out and (tmp_path / "fig7.png").stat().st_size > 10000
    out = run("plot_graspability_maps.py", "--gripper", "vacuum", "--orientations", "0,3", "--out", tmp_path / "v.png",
              cwd=tmp_path)
    assert "plotted [0, 3]" in out and (tmp_path / "v.png").exists()


def test_pile_plan_judge(tmp_path):
    out = run("pile_plan_judge.py", "--count", "4", "--grasps", "2", "--out", tmp_path / "judged.png", cwd=tmp_path)
    assert "fge rank 1:" in out and "highest_point at" in out
    assert (tmp_path / "judged.png").stat().st_size > 10000


def test_clear_bin(tmp_path):
    out = run("clear_bin.py", "--parts", "box", "--count", "4", "--attempts", "2", "--out", tmp_path / "c.png", cwd=tmp_path)
    lines = [l for l in out.splitlines() if "single picks" in l]
    assert len(lines) == 2 and lines[0].startswith("fge: ") and "/2 single picks" in lines[1], out
    assert (tmp_path / "c.png").stat().st_size > 10000
