"""Bin-clearing episodes from Python: fge's planner and a planner written in Python on the same
piles, deterministic records, judge options, bad planners and arguments as fge.Error."""

import numpy as np
import pytest

import fge

# A small, quick pile of boxes (a two-finger gripper's easy case).
SCENE = {"pile": {"count": 4, "physics": {"max_steps": 800}}}
ARGS = dict(parts="box", gripper="two_finger", scene=SCENE, seed=5)


def run(planner, attempts=3, **kw):
    episode = fge.BinClearing(planner=planner, **dict(ARGS, **kw))
    return [episode.attempt() for _ in range(attempts)], episode


def test_fge_episode_is_deterministic_and_clears_the_bin():
    a, episode = run("fge")
    b, _ = run("fge")
    assert a == b
    assert [r["attempt"] for r in a] == [0, 1, 2]
    assert a[0]["parts_in_bin"] == 4 and episode.attempts_done == 3
    assert all(r["outcome"] in {"single_pick", "multiple_pick", "fail", "collision", "no_grasp"} for r in a)
    picked = sum(r["lifted"] for r in a)
    assert picked > 0, a  # boxes in a small pile: fge picks some
    # Picked parts leave the bin (refills only below refill_below, default 4 here: after the first pick).
    assert set(a[0]) >= {"pixel", "theta_rad", "score", "depth_mm", "analytic", "reason", "target_model"}
    assert all(p["pose"].shape == (4, 4) for p in episode.parts)
    assert episode.config["rows"][0]["family"] == "box" and episode.config["planner"]["name"] == "fge"
    assert set(episode.last_timing) == {"render_ms", "plan_ms", "judge_ms", "settle_ms", "total_ms"}


def test_a_python_planner_is_judged_on_the_same_piles():
    seen = []

    def mine(depth, camera, workspace):
        assert depth.dtype == np.float32 and depth.shape == (camera["height"], camera["width"])
        assert workspace is not None and workspace.dtype == np.uint8 and workspace.shape == depth.shape
        seen.append(depth.copy())
        return fge.plan(depth, camera, "two_finger", workspace_mask=workspace)

    ours, _ = run("fge")
    theirs, episode = run(mine)
    # The Python planner that calls fge.plan plans what fge plans, on the same frames.
    assert theirs == ours
    assert len(seen) == 3 and episode.config["planner"]["name"] == "python"

    # Only the four fields the judge needs, from a list: the same as fge's best grasp.
    def fields_only(depth, camera, workspace):
        r = fge.plan(depth, camera, "two_finger", workspace_mask=workspace)
        return [{k: g[k] for k in ("pixel", "theta_rad", "depth_mm", "depth_below_surface_mm")} for g in r.grasps]

    lean, _ = run(fields_only)
    assert [(r["outcome"], r["lifted"], r["pixel"]) for r in lean] == [(r["outcome"], r["lifted"], r["pixel"]) for r in ours]


def test_no_grasp_and_failing_planners():
    none, _ = run(lambda d, c, w: None, attempts=2)
    assert [r["outcome"] for r in none] == ["no_grasp", "no_grasp"]
    assert "Python planner" in none[0]["reason"]

    def broken(depth, camera, workspace):
        raise RuntimeError("my planner broke")

    episode = fge.BinClearing(planner=broken, **ARGS)
    with pytest.raises(RuntimeError, match="my planner broke"):
        episode.attempt()
    with pytest.raises(fge.Error, match="planner.*returned str"):
        fge.BinClearing(planner=lambda d, c, w: "here", **ARGS).attempt()
    with pytest.raises(fge.Error, match="theta_rad"):
        fge.BinClearing(planner=lambda d, c, w: {"pixel": [1, 1]}, **ARGS).attempt()


def test_bad_arguments():
    with pytest.raises(fge.Error, match="planner"):
        fge.BinClearing(planner="best", **ARGS)
    with pytest.raises(fge.Error, match="planner"):
        fge.BinClearing(planner=42, **ARGS)
    with pytest.raises(fge.Error, match="parts"):
        fge.BinClearing(**dict(ARGS, parts="teapot"))
    with pytest.raises(fge.Error, match="judge.*grip_force"):
        fge.BinClearing(judge={"grip_force": 5}, **ARGS)
    with pytest.raises(fge.Error, match="episode"):
        fge.BinClearing(episode=-1, **ARGS)
    with pytest.raises(fge.Error, match="refill"):
        fge.BinClearing(refill_below=9, **ARGS)


def test_judge_options_reach_the_judge():
    scene = fge.generate_scene({"seed": 5, "pile": {"count": 4, "parts": [{"kind": "box"}], "physics": {"max_steps": 800}}}, 0)
    truth = fge.ground_truth(scene)
    r = scene.bin_region["inner_at_rim"]
    mask = np.zeros(scene.frame["depth"].shape, dtype=bool)
    mask[r["y"]:r["y"] + r["height"], r["x"]:r["x"] + r["width"]] = True
    grasps = fge.plan(scene.frame["depth"], scene.frame["camera"], "two_finger", workspace_mask=mask).grasps
    picks = [g for g in grasps if fge.judge(truth, g)["picked"]]
    assert picks, "fge picks a box from a small pile of boxes"
    g = picks[0]
    default, same = fge.judge(truth, g), fge.judge(truth, g, options={"grip_force_n": 20.0})  # the default force
    assert (same["outcome"], same["reason"], same["steps"]) == (default["outcome"], default["reason"], default["steps"])
    # A grip far too weak to hold a steel box: the part slips out.
    weak = fge.judge(truth, g, options={"grip_force_n": 0.05})
    assert not weak["picked"], weak
    with pytest.raises(fge.Error, match="options.*lift_hieght_mm"):
        fge.judge(truth, g, options={"lift_hieght_mm": 50})
    with pytest.raises(fge.Error, match="options"):
        fge.judge(truth, g, options=[1, 2])
