"""The package's overhead, measured (a benchmark, not a test): the median wall time of
``batting.plan`` on the moving-paddle example in a loop against the median plan time of
``batting bench`` on the same scenario in the same run, and the time of
``trajectory.sample(1000)``.

    python overhead.py --cli target/release/batting --iterations 5000

The overhead per call is reported two ways: the Python median minus ``batting bench``'s
median (the figure the target is set on), and the median over calls of (wall time of the
call − the plan's own ``timing_us["total"]``), which cancels the plan-to-plan spread.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import time
from pathlib import Path

import batting

HERE = Path(__file__).resolve().parent
SHARED = Path(os.environ.get("BATTING_SHARED_DIR", HERE.parents[2].parent / "shared"))


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--cli", default=str(HERE.parents[2] / "target" / "release" / "batting"))
    ap.add_argument("--iterations", type=int, default=5000)
    ap.add_argument("--no-cli", action="store_true", help="skip `batting bench` (gap measure only)")
    ap.add_argument("--scenario", default=str(SHARED / "reference" / "moving-paddle-example.json"))
    a = ap.parse_args()

    s = batting.Scenario.from_file(a.scenario)
    for _ in range(50):
        batting.plan(s)
    def run_bench():
        if a.no_cli:
            return {"median_us": {"total": float("nan")}}
        return json.loads(
            subprocess.run(
                [a.cli, "bench", a.scenario, "--iterations", str(a.iterations), "--json"],
                check=True, capture_output=True, text=True,
            ).stdout
        )

    bench = run_bench()
    walls, gaps = [], []
    for _ in range(a.iterations):
        t0 = time.perf_counter_ns()
        p = batting.plan(s)
        wall = (time.perf_counter_ns() - t0) * 1e-3
        walls.append(wall)
        gaps.append(wall - p.timing_us["total"])
    bench2 = run_bench()
    rust = 0.5 * (bench["median_us"]["total"] + bench2["median_us"]["total"])
    py = statistics.median(walls)
    # sample(1000) of the Sec. 6.1 stroke (t_i = 0.5 s: 0.62 s of command, 621 samples).
    s61 = batting.plan(batting.Scenario.from_file(SHARED / "reference" / "paper-6-1.json"))
    times = []
    for _ in range(2000):
        t0 = time.perf_counter_ns()
        smp = s61.trajectory.sample(1000.0)
        times.append((time.perf_counter_ns() - t0) * 1e-3)
    mp = p.trajectory.sample(1000.0)
    times_mp = []
    for _ in range(2000):
        t0 = time.perf_counter_ns()
        p.trajectory.sample(1000.0)
        times_mp.append((time.perf_counter_ns() - t0) * 1e-3)
    load = os.getloadavg()
    print(f"load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}; {a.iterations} plans each")
    print(f"batting bench median total: {bench['median_us']['total']:.1f} us before, "
          f"{bench2['median_us']['total']:.1f} us after the Python loop")
    print(f"batting.plan median wall: {py:.1f} us -> overhead over bench {py - rust:.1f} us")
    print(f"median of (wall - the plan's own total): {statistics.median(gaps):.2f} us")
    print(f"sample(1000) of the Sec. 6.1 stroke ({len(smp['t'])} samples): median "
          f"{statistics.median(times):.1f} us; of the moving-paddle stroke ({len(mp['t'])} "
          f"samples): {statistics.median(times_mp):.1f} us")


if __name__ == "__main__":
    main()
