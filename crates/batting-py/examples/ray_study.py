"""Large studies on a Ray cluster: a robustness study split into chunks of seeded trials,
or a batch split into chunks of balls, run as Ray tasks and merged.

The merged result is identical to the single-process call with the same arguments
(``batting.robustness`` / ``batting.batch``): trial k's random draws depend only on the
seed and k, never on how the trials are split, and a batch's rows depend only on each
ball.

Run it on one machine (Ray starts a local instance):

    python ray_study.py robustness ../../shared/reference/paper-6-1.json --trials 1000 --chunk 100
    python ray_study.py batch ../../shared/data/deepmind/serves.json --frame deepmind --impact-plane -0.2

On a real multi-node cluster: on the head node ``ray start --head --port=6379``; on every
worker node ``ray start --address=HEAD_IP:6379``; each node needs this package installed
(``pip install ./crates/batting-py``) in the same Python version. Then, from any machine
that reaches the head, ``RAY_ADDRESS=HEAD_IP:6379 python ray_study.py ...`` (or pass
``--address``): the tasks are spread over the cluster's CPUs, one chunk per task.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from typing import Any, Dict, List, Sequence

import ray

import batting


@ray.remote
def _trials(scenario: batting.Scenario, start: int, stop: int, kwargs: Dict[str, Any]) -> List[dict]:
    return batting.robustness_trials(scenario, start, stop, threads=1, **kwargs)


@ray.remote
def _batch(balls: Sequence[Any], kwargs: Dict[str, Any]) -> List[dict]:
    return batting.batch(balls, threads=1, **kwargs)


def robustness_on_ray(scenario, trials: int, chunk: int = 100, **kwargs) -> Dict[str, Any]:
    """``batting.robustness(scenario, trials=trials, **kwargs)`` computed as Ray tasks of
    ``chunk`` trials each (``kwargs``: ``seed`` and the ``sigma_*`` arguments)."""
    if not isinstance(scenario, batting.Scenario):
        scenario = batting.Scenario(scenario)
    ref = ray.put(scenario)
    futures = [
        _trials.remote(ref, a, min(a + chunk, trials), kwargs) for a in range(0, trials, chunk)
    ]
    records = [r for part in ray.get(futures) for r in part]
    return batting.robustness_report(scenario, records, trials=trials, **kwargs)


def batch_on_ray(balls: Sequence[Any], chunk: int = 250, **kwargs) -> List[dict]:
    """``batting.batch(balls, **kwargs)`` computed as Ray tasks of ``chunk`` balls each;
    the rows in input order. Records without an ``id`` are given their index in the whole
    input first, so that every row's id is the one the single call gives."""
    balls = list(balls)
    named = [
        dict(b, id=i) if isinstance(b, dict) and "id" not in b else b for i, b in enumerate(balls)
    ]
    futures = [_batch.remote(named[a : a + chunk], kwargs) for a in range(0, len(named), chunk)]
    return [row for part in ray.get(futures) for row in part]


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--address", default=os.environ.get("RAY_ADDRESS"), help="Ray cluster (default: RAY_ADDRESS, else a local instance)")
    ap.add_argument("--num-cpus", type=int, default=None, help="CPUs of a local instance")
    sub = ap.add_subparsers(dest="task", required=True)
    r = sub.add_parser("robustness")
    r.add_argument("scenario")
    r.add_argument("--trials", type=int, default=1000)
    r.add_argument("--seed", type=int, default=1)
    r.add_argument("--chunk", type=int, default=100)
    b = sub.add_parser("batch")
    b.add_argument("balls")
    b.add_argument("--frame", default="ours", choices=["ours", "deepmind"])
    b.add_argument("--impact-plane", type=float, required=True)
    b.add_argument("--chunk", type=int, default=250)
    a = ap.parse_args(argv)
    ray.init(address=a.address, num_cpus=None if a.address else a.num_cpus)
    try:
        if a.task == "robustness":
            out = robustness_on_ray(batting.Scenario.from_file(a.scenario), a.trials, a.chunk, seed=a.seed)
            json.dump(out, sys.stdout, indent=2)
        else:
            with open(a.balls) as f:
                balls = json.load(f)
            for row in batch_on_ray(balls, a.chunk, impact={"plane_x": a.impact_plane}, frame=a.frame):
                print(json.dumps(row))
    finally:
        ray.shutdown()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
