"""Plans a stroke for each of the 2,704 DeepMind serves (striking each at the first
crossing of the plane x = -0.2 m after its bounce on our half, returning it to the centre
of the opponent's court in 0.6 s) and prints the outcome counts; with matplotlib
installed (not a dependency), also plots a few of the strokes' paddle paths and ball
impacts, from above, to serves_strokes.png.

    python plan_serves.py ../../../shared/data/deepmind/serves.json
"""

from __future__ import annotations

import collections
import json
import sys
import time

import numpy as np

import batting


def main(path: str, out_png: str = "serves_strokes.png") -> int:
    with open(path) as f:
        serves = json.load(f)
    t0 = time.perf_counter()
    rows = batting.batch(serves, impact={"plane_x": -0.2}, frame="deepmind")
    wall = time.perf_counter() - t0
    counts = collections.Counter(r["outcome"] for r in rows)
    print(f"{len(rows)} serves in {wall:.1f} s: " + ", ".join(f"{n} {k}" for k, n in sorted(counts.items())))
    errors = [r["landing_error_m"] for r in rows if r["landing_error_m"] is not None]
    if errors:
        print(f"simulated landing error: median {np.median(errors):.2e} m, largest {max(errors):.2e} m")
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib is not installed: no plot")
        return 0
    fig, ax = plt.subplots(figsize=(8, 5))
    ax.add_patch(plt.Rectangle((0, 0), 2.74, 1.525, fill=False))
    ax.axvline(1.37, color="grey", lw=0.8)
    shown = 0
    for serve, row in zip(serves, rows):
        if row["outcome"] != "returned" or shown >= 8:
            continue
        p = [1.37 + serve["pos_y"], 0.7625 - serve["pos_x"], serve["pos_z"]]
        v = [serve["vel_y"], -serve["vel_x"], serve["vel_z"]]
        w = [serve["w_vel_y"], -serve["w_vel_x"], serve["w_vel_z"]]
        plan = batting.plan(
            {
                "ball": {"position": p, "velocity": v, "spin": w},
                "impact": {"plane_x": -0.2},
                "target": {"position": [2.055, 0.7625, 0.02], "flight_time": 0.6, "spin": {"y": 0.0, "z": 0.0}},
            }
        )
        s = plan.trajectory.sample(200.0)
        ax.plot(s["position"][:, 0], s["position"][:, 1], lw=1)
        ax.plot(*plan.ball_position[:2], "o", ms=3)
        shown += 1
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_aspect("equal")
    ax.set_title(f"paddle paths of {shown} planned strokes (top view)")
    fig.savefig(out_png, dpi=120)
    print(f"wrote {out_png}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(*sys.argv[1:]))
