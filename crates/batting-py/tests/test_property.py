"""A property over arbitrary input: a typed exception or a valid result, never a crash of
the interpreter, never NaN in a result."""

from __future__ import annotations

import copy
import json
import math

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import batting
from conftest import SEC_6_1

BASE = json.loads(SEC_6_1.read_text())

leaf = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(min_value=-(2**70), max_value=2**70),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=8),
)
values = st.recursive(
    leaf,
    lambda children: st.one_of(
        st.lists(children, max_size=4),
        st.dictionaries(st.text(max_size=8), children, max_size=4),
        st.builds(lambda xs: np.array(xs, dtype=np.float64), st.lists(st.floats(), max_size=4)),
    ),
    max_leaves=12,
)

PATHS = [
    ("ball", "position"), ("ball", "velocity"), ("ball", "spin"), ("ball",), ("impact", "time"),
    ("impact",), ("target", "position"), ("target", "flight_time"), ("target", "spin", "y"),
    ("target",), ("method",), ("contact",), ("paddle",), ("parameters",), ("paddle_limits",),
    ("parameters", "e_r"), ("ball", "track"),
]


def finite_everywhere(x) -> bool:
    if isinstance(x, float):
        return math.isfinite(x)
    if isinstance(x, dict):
        return all(finite_everywhere(v) for v in x.values())
    if isinstance(x, (list, tuple)):
        return all(finite_everywhere(v) for v in x)
    if isinstance(x, np.ndarray):
        return bool(np.all(np.isfinite(x)))
    return True


def set_path(d, path, v):
    for k in path[:-1]:
        if not isinstance(d.get(k), dict):
            d[k] = {}
        d = d[k]
    d[path[-1]] = v


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(edits=st.lists(st.tuples(st.sampled_from(PATHS), values), min_size=1, max_size=3))
def test_arbitrary_fields_give_a_typed_error_or_a_finite_plan(edits):
    d = copy.deepcopy(BASE)
    for path, v in edits:
        set_path(d, path, v)
    try:
        p = batting.plan(d)
    except (batting.BadInput, batting.NoPlan):
        return
    out = p.to_dict(rate_hz=100.0)
    assert finite_everywhere(out)
    assert finite_everywhere(p.trajectory.sample(200.0))


@settings(max_examples=100, deadline=None)
@given(obj=values)
def test_arbitrary_objects_as_a_scenario_or_a_batch(obj):
    for call in (
        lambda: batting.plan(obj),
        lambda: batting.Scenario(obj) if isinstance(obj, dict) else batting.Scenario(obj),
        lambda: batting.batch(obj, impact={"plane_x": -0.2}),
        lambda: batting.fit_track(obj, obj, obj),
    ):
        try:
            result = call()
        except (batting.BadInput, batting.NoPlan):
            continue
        assert finite_everywhere(result if not hasattr(result, "to_dict") else result.to_dict())
