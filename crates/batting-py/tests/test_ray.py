"""The Ray example on a local Ray instance with 2 workers: the merged rows equal the
single-process call's."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

import batting
from conftest import MOVING_PADDLE, bit_equal

import ray  # noqa: E402  (a pinned test package: no skip)

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "ray_study.py"


@pytest.fixture(scope="module")
def study():
    spec = importlib.util.spec_from_file_location("ray_study", EXAMPLE)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    yield mod
    ray.shutdown()


def test_ray_robustness_equals_the_single_process_study(study):
    s = batting.Scenario.from_file(MOVING_PADDLE)
    merged = study.robustness_on_ray(s, trials=10, chunk=3, seed=5)
    bit_equal(merged, batting.robustness(s, trials=10, seed=5))


def test_ray_batch_equals_the_single_process_batch(study, serves):
    kw = dict(impact={"plane_x": -0.2}, frame="deepmind", timing=False)
    merged = study.batch_on_ray(serves[:40], chunk=7, **kw)
    bit_equal(merged, batting.batch(serves[:40], **kw))
