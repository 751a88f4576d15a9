"""The trajectory arrays against the plan evaluated in Rust (the CLI's command samples),
continuity at 1 kHz through the impact, quaternion = rotation matrix."""

from __future__ import annotations

import numpy as np
import pytest

import batting
from conftest import MOVING_PADDLE, SEC_6_1, cli_json

FIELDS = ["position", "velocity", "acceleration", "orientation", "angular_velocity", "angular_acceleration"]


@pytest.fixture(scope="module", params=[SEC_6_1, MOVING_PADDLE], ids=lambda p: p.name)
def planned(request):
    return request.param, batting.plan(batting.Scenario.from_file(request.param))


def test_sample_equals_the_cli_command_samples(planned):
    path, p = planned
    cli = cli_json("plan", str(path), "--json", "--no-timing")["command"]["samples"]
    s = p.trajectory.sample(1000.0)
    assert s["t"].shape == (len(cli),)
    assert s["position"].shape == (len(cli), 3)
    assert s["orientation"].shape == (len(cli), 3, 3)
    assert s["quaternion"].shape == (len(cli), 4)
    for k, row in enumerate(cli):
        assert s["t"][k] == row["t"]
        for f in FIELDS:
            np.testing.assert_array_equal(s[f][k], np.array(row[f]), err_msg=f"{f} at {k}")
    assert all(a.dtype == np.float64 for a in s.values())


def test_at_equals_sample_and_plan(planned):
    _, p = planned
    s = p.trajectory.sample(1000.0)
    for k in [0, 7, len(s["t"]) // 2, len(s["t"]) - 1]:
        a = p.trajectory.at(float(s["t"][k]))
        for f in FIELDS + ["quaternion"]:
            np.testing.assert_array_equal(a[f], s[f][k])
    at_impact = p.trajectory.at(p.impact_time)
    np.testing.assert_allclose(at_impact["position"], p.paddle_position, rtol=0, atol=1e-12)
    np.testing.assert_allclose(at_impact["velocity"], p.paddle_velocity, rtol=0, atol=1e-12)
    np.testing.assert_allclose(at_impact["orientation"], p.paddle_orientation, rtol=0, atol=1e-9)
    np.testing.assert_array_equal(at_impact["angular_velocity"], p.paddle_angular_velocity)


def test_one_kilohertz_is_continuous_across_the_impact(planned):
    _, p = planned
    s = p.trajectory.sample(1000.0)
    dt = 1e-3
    t, x, v, a = s["t"], s["position"], s["velocity"], s["acceleration"]
    assert t[0] == 0.0 and t[-1] <= p.trajectory.end_time
    assert t[0] < p.impact_time < t[-1]
    np.testing.assert_allclose(np.diff(t), dt, rtol=0, atol=1e-12)
    # Position steps match the trapezoid of the velocities to the rule's own error,
    # |Δp − (v_k + v_k+1) dt / 2| ≤ dt² max|Δa| / 4 (+ rounding), and the velocity steps
    # stay below max|a| dt: no jump anywhere, the arc's end and the impact included.
    da = np.abs(np.diff(a, axis=0)).max() + np.abs(a).max()
    step = np.abs(np.diff(x, axis=0) - 0.5 * (v[1:] + v[:-1]) * dt).max()
    assert step <= dt * dt * da / 2 + 1e-12, step
    # |Δv| ≤ dt sup|a|, the supremum over the interval taken from a 20 kHz sampling.
    sup_a = np.abs(p.trajectory.sample(20000.0)["acceleration"]).max()
    assert np.abs(np.diff(v, axis=0)).max() <= sup_a * dt * (1 + 1e-9) + 1e-12
    # Orientation: consecutive samples turn by at most max|ω| dt.
    R = s["orientation"]
    rel = np.einsum("kji,kjl->kil", R[:-1], R[1:])
    angle = np.arccos(np.clip((np.trace(rel, axis1=1, axis2=2) - 1) / 2, -1, 1))
    assert angle.max() <= np.abs(s["angular_velocity"]).max() * np.sqrt(3) * dt + 1e-7
    # Around the arc's end t_i − ε: position, velocity and orientation continuous.
    te = p.trajectory.arc_end
    before, after = p.trajectory.at(te), p.trajectory.at(te + 1e-9)
    np.testing.assert_allclose(after["position"], before["position"], rtol=0, atol=1e-8)
    np.testing.assert_allclose(after["velocity"], before["velocity"], rtol=0, atol=1e-6)
    np.testing.assert_allclose(after["orientation"], before["orientation"], rtol=0, atol=1e-8)


def quat_to_matrix(q):
    w, x, y, z = q
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def test_quaternion_is_the_rotation_matrix(planned):
    _, p = planned
    s = p.trajectory.sample(500.0)
    for q, R in zip(s["quaternion"], s["orientation"]):
        assert abs(np.linalg.norm(q) - 1) <= 1e-12 and q[0] >= 0
        np.testing.assert_allclose(quat_to_matrix(q), R, rtol=0, atol=1e-12)
    np.testing.assert_allclose(quat_to_matrix(p.paddle_quaternion), p.paddle_orientation, rtol=0, atol=1e-12)
    R = p.paddle_orientation
    np.testing.assert_allclose(R.T @ R, np.eye(3), rtol=0, atol=1e-12)


def test_plan_fields_equal_the_dict(planned):
    _, p = planned
    d = p.to_dict(timing=False)
    assert p.impact_time == d["impact"]["time"]
    np.testing.assert_array_equal(p.ball_position, d["impact"]["ball_position"])
    np.testing.assert_array_equal(p.ball_velocity_before, d["impact"]["ball_velocity_before"])
    np.testing.assert_array_equal(p.ball_spin_after, d["impact"]["ball_spin_after"])
    np.testing.assert_array_equal(p.paddle_orientation, np.array(d["paddle"]["orientation"]))
    np.testing.assert_array_equal(p.paddle_velocity, d["paddle"]["velocity"])
    assert p.cost == d["trajectory"]["cost"]
    assert p.solver == d["trajectory"]["solver"]
    c = p.checks
    np.testing.assert_array_equal(c["landing_position"], d["checks"]["landing_position"])
    assert c["net_clearance"] == d["checks"]["net_clearance"]
    assert p.trajectory.start_time == 0.0


def test_sample_bad_rates_and_times(planned):
    _, p = planned
    # (None is the default rate.)
    for bad in [0, -5, float("nan"), float("inf"), 2e6, "fast", True, [1000.0]]:
        with pytest.raises(batting.BadInput):
            p.trajectory.sample(bad)
    for bad in [-1.0, float("nan"), "x", None]:
        with pytest.raises(batting.BadInput):
            p.trajectory.at(bad)
    with pytest.raises(batting.BadInput, match="rate"):
        p.to_dict(rate_hz=0)
    with pytest.raises(batting.BadInput, match="rate"):
        p.to_dict(rate_hz=1e6)
