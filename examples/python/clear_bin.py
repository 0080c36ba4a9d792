"""Clear a simulated bin with fge and with a planner written in Python, on the same piles.

Each planner runs the same episodes (same seed, so the same first pile): attempt after attempt the
pile is rendered, the planner sees the depth frame only, the judge decides in physics whether the
grasp picks, and what was picked leaves the bin. The Python planner here is a deliberately simple
baseline (grasp the highest point inside the bin, closing along the image's x axis); replace
`highest_point` with your own and compare. Prints one line per planner and draws the success
counts (matplotlib).

    PYTHONPATH=build/python /usr/bin/python3 examples/python/clear_bin.py --parts nut --attempts 10
"""

import argparse
import collections

import matplotlib.pyplot as plt
import numpy as np

import fge

OUTCOMES = ["single_pick", "multiple_pick", "fail", "collision", "no_grasp"]


def highest_point(depth, camera, workspace):
    """The nearest valid pixel inside the bin; the fingers close along x, 8 mm below the surface."""
    near = np.where((depth > 0) & (workspace > 0) if workspace is not None else depth > 0, depth, np.inf)
    y, x = np.unravel_index(np.argmin(near), near.shape)
    if not np.isfinite(near[y, x]):
        return None
    return {"pixel": [int(x), int(y)], "theta_rad": 0.0, "depth_mm": float(near[y, x]), "depth_below_surface_mm": 8.0}


def clear(planner, args):
    counts = collections.Counter()
    for episode in range(args.episodes):
        run = fge.BinClearing(parts=args.parts, gripper=args.gripper, planner=planner, seed=args.seed,
                              episode=episode, count=args.count)
        for _ in range(args.attempts):
            counts[run.attempt()["outcome"]] += 1
    return counts


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--parts", default="nut", help="part kind (fge.part_kinds())")
    p.add_argument("--gripper", default="two_finger")
    p.add_argument("--count", type=int, default=8, help="parts in a fresh pile")
    p.add_argument("--episodes", type=int, default=1)
    p.add_argument("--attempts", type=int, default=5, help="attempts per episode")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--out", default="clear_bin.png")
    args = p.parse_args()

    results = {"fge": clear("fge", args), "highest_point (Python)": clear(highest_point, args)}
    for name, c in results.items():
        n = sum(c.values())
        print(f"{name}: {c['single_pick']}/{n} single picks, {c['multiple_pick']} multiple, "
              + ", ".join(f"{c[o]} {o}" for o in OUTCOMES[2:]))

    fig, ax = plt.subplots(figsize=(7, 3.5))
    bottom = np.zeros(len(results))
    for o in OUTCOMES:
        v = np.array([results[name][o] for name in results], dtype=float)
        ax.barh(list(results), v, left=bottom, label=o)
        bottom += v
    ax.set_xlabel("attempts")
    ax.set_title(f"bin clearing: {args.parts}, {args.gripper}, {args.episodes} x {args.attempts} attempts")
    ax.legend(fontsize=7, loc="lower right")
    fig.tight_layout()
    fig.savefig(args.out, dpi=100)
    print("wrote", args.out)


if __name__ == "__main__":
    main()
