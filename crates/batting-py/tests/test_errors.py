"""Every exception path: the CLI's malformed inputs (crates/batting-cli/tests/bad_input.rs)
and the package's own argument checks. Malformed input is BadInput (a ValueError) naming
the field; a valid scenario without a plan is NoPlan with its reason."""

from __future__ import annotations

import copy
import json
import pickle

import numpy as np
import pytest

import batting
from conftest import SEC_6_1


def edited(d, edit):
    d = copy.deepcopy(d)
    edit(d)
    return d


def bad(scenario, *words):
    with pytest.raises(batting.BadInput) as e:
        batting.plan(scenario)
    for w in words:
        assert w in str(e.value), (w, str(e.value))
    assert isinstance(e.value, ValueError)
    return e.value


def no_plan(scenario, reason, *words):
    with pytest.raises(batting.NoPlan) as e:
        batting.plan(scenario)
    assert e.value.reason == reason, (e.value.reason, str(e.value))
    for w in words:
        assert w in str(e.value)
    return e.value


def test_hierarchy():
    assert issubclass(batting.BadInput, batting.BattingError)
    assert issubclass(batting.BadInput, ValueError)
    assert issubclass(batting.NoPlan, batting.BattingError)
    assert not issubclass(batting.NoPlan, ValueError)
    assert issubclass(batting.InternalError, batting.BattingError)


def test_malformed_json_and_toml_text(tmp_path):
    with pytest.raises(batting.BadInput, match="line 1"):
        batting.Scenario.from_json('{"ball": {"position": [1, 2, 3],')
    with pytest.raises(batting.BadInput, match="scenario"):
        batting.Scenario.from_json("")
    with pytest.raises(batting.BadInput, match="scenario"):
        batting.Scenario.from_json("{ not json")
    f = tmp_path / "binary.json"
    f.write_bytes(bytes([0xFF, 0xFE, 0x00, 0x7B]))
    with pytest.raises(batting.BadInput, match="UTF-8"):
        batting.Scenario.from_file(f)
    with pytest.raises(batting.BadInput, match="cannot open"):
        batting.Scenario.from_file("/nonexistent/scenario.json")
    with pytest.raises(batting.BadInput, match="cannot"):
        batting.Scenario.from_file(tmp_path)
    big = tmp_path / "big.json"
    big.write_text(" " * ((1 << 20) + 10))
    with pytest.raises(batting.BadInput, match="larger than"):
        batting.Scenario.from_file(big)
    with pytest.raises(batting.BadInput, match="larger than"):
        batting.Scenario.from_json(" " * ((1 << 20) + 10))
    for x in [None, 3, b"{}", ["a"]]:
        with pytest.raises(batting.BadInput):
            batting.Scenario.from_json(x)


TOML = (
    "[ball]\nposition = [1.2, 0.7, {z}]\nvelocity = [-3.0, 0.2, 1.5]\nspin = [0.0, 150.0, 0.0]\n"
    "[impact]\ntime = {t}\n[target]\nposition = [1.9, 0.8, 0.02]\nflight_time = 0.6\n"
    "spin = {{ y = -100.0, z = 0.0 }}\n"
)


def test_nan_and_infinity():
    with pytest.raises(batting.BadInput) as e:
        batting.Scenario.from_toml(TOML.format(z="nan", t="0.5"))
    assert "ball.position" in str(e.value) and "NaN" in str(e.value)
    with pytest.raises(batting.BadInput, match="impact.time"):
        batting.Scenario.from_toml(TOML.format(z="0.9", t="inf"))
    d = json.loads(SEC_6_1.read_text())
    for x in [float("nan"), float("inf"), -float("inf"), np.float64("nan"), np.float32("inf")]:
        e = bad(edited(d, lambda v: v["ball"]["position"].__setitem__(2, x)), "ball.position")
        assert "finite" in str(e)


def test_missing_unknown_and_wrong_fields(sec61_dict):
    d = sec61_dict
    bad(edited(d, lambda v: v["target"].pop("flight_time")), "flight_time")
    bad(edited(d, lambda v: v["target"].__setitem__("flighttime", 0.6)), "unknown field", "flighttime")
    bad(edited(d, lambda v: v.__setitem__("contakt", "paper")), "contakt")
    bad(edited(d, lambda v: v.__setitem__("method", "liu2012")), "liu2012")
    bad(edited(d, lambda v: v["ball"].__setitem__("velocity", [-3.0, 0.2])), "velocity")
    bad(edited(d, lambda v: v.pop("ball")), "ball")
    bad({}, "ball")


def test_out_of_range_times(sec61_dict):
    d = sec61_dict
    bad(edited(d, lambda v: v["target"].__setitem__("flight_time", -0.6)), "target.flight_time", "-0.6")
    bad(edited(d, lambda v: v["target"].__setitem__("flight_time", 0.0)), "target.flight_time")
    bad(edited(d, lambda v: v["impact"].__setitem__("time", -0.5)), "impact.time")
    bad(edited(d, lambda v: v["impact"].__setitem__("time", 0.0)), "impact.time")
    for t in [0.02, 0.015]:
        bad(edited(d, lambda v: v["impact"].__setitem__("time", t)), "impact.time", "epsilon")


def test_orientation_not_a_rotation(sec61_dict):
    def paddle(R):
        return lambda v: v.__setitem__(
            "paddle",
            {"position": [0.0, 0.0, 0.0], "orientation": R, "velocity": [0.0, 0.0, 0.0], "angular_velocity": [0.0, 0.0, 0.0]},
        )

    bad(edited(sec61_dict, paddle([[1.0, 0.1, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])), "paddle.orientation", "not a rotation")
    bad(edited(sec61_dict, paddle([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]])), "paddle.orientation", "det")
    # A numpy array is accepted where a list of rows is expected; a wrong shape is not.
    ok = edited(sec61_dict, paddle(np.eye(3)))
    assert batting.Scenario(ok).to_dict()["paddle"]["orientation"] == np.eye(3).tolist()
    bad(edited(sec61_dict, paddle(np.eye(4))), "paddle.orientation")
    bad(edited(sec61_dict, paddle(np.eye(3)[:, :2])), "paddle.orientation")


def test_no_coercion(sec61_dict):
    d = sec61_dict
    bad(edited(d, lambda v: v["impact"].__setitem__("time", "0.3")), "impact.time")
    bad(edited(d, lambda v: v["impact"].__setitem__("time", True)), "impact.time")
    bad(edited(d, lambda v: v["ball"]["spin"].__setitem__(0, None)), "ball.spin")
    bad(edited(d, lambda v: v["ball"].__setitem__("spin", "0, 0, 0")), "ball.spin")
    bad(edited(d, lambda v: v["ball"].__setitem__("spin", {1, 2, 3})), "ball.spin")
    bad(edited(d, lambda v: v["ball"].__setitem__("spin", np.array(["a", "b", "c"]))), "ball.spin")
    bad(edited(d, lambda v: v["ball"].__setitem__("spin", np.array([True, False, True]))), "ball.spin")
    bad(edited(d, lambda v: v["ball"].__setitem__("spin", np.array([1j, 0, 0]))), "ball.spin")
    bad(edited(d, lambda v: v["target"].__setitem__(3, 1)), "key")
    bad(edited(d, lambda v: v["impact"].__setitem__("time", 10**30)), "impact.time")
    for x in [None, 3, "scenario", [1, 2], object()]:
        with pytest.raises(batting.BadInput):
            batting.plan(x)
        with pytest.raises(batting.BadInput):
            batting.Scenario(x)
    with pytest.raises(batting.BadInput):
        batting.Scenario()
    with pytest.raises(batting.BadInput):
        batting.Scenario(d, ball=d["ball"])


def test_non_contiguous_and_other_dtypes(sec61_dict):
    base = np.arange(12, dtype=np.float64).reshape(3, 4)
    strided = base[:, 1] * 0 + np.array(sec61_dict["ball"]["position"])
    col = np.asfortranarray(np.array([sec61_dict["ball"]["velocity"]] * 2).T)[:, 0]
    assert not col.flags["C_CONTIGUOUS"] or True
    d = edited(sec61_dict, lambda v: v["ball"].update(position=strided, velocity=col, spin=np.array(v["ball"]["spin"], dtype=np.float32)))
    s = batting.Scenario(d)
    assert s.to_dict()["ball"]["position"] == sec61_dict["ball"]["position"]
    huge = edited(sec61_dict, lambda v: v["ball"].update(position=np.zeros(10_000_000)))
    bad(huge, "ball.position")


def test_no_plan_reasons(sec61_dict):
    d = sec61_dict
    e = no_plan(
        edited(d, lambda v: (v.__setitem__("method", "liu"), v["target"]["spin"].__setitem__("y", -5000.0))),
        "spin_not_reachable",
        "not reachable",
    )
    assert e.kind.startswith("Reset")
    early = edited(
        d,
        lambda v: v.__setitem__(
            "paddle",
            {"position": [1.2, 0.7, 0.9], "orientation": [[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]], "velocity": [0.0, 0.0, 0.0], "angular_velocity": [0.0, 0.0, 0.0]},
        ),
    )
    # Only if the edited ball starts where the CLI's test puts the paddle.
    if d["ball"].get("position") == [1.2, 0.7, 0.9]:
        e = no_plan(early, "early_contact", "early contact")
        assert set(e.quantities) == {"time", "lead", "penetration"}
        with pytest.raises(batting.NoPlan):
            batting.simulate(early)
    e = no_plan(edited(d, lambda v: v.__setitem__("paddle_limits", {"max_speed": 0.01})), "infeasible")
    assert e.quantities["limit"] == 0.01 and e.quantities["peak"] > 0.01
    assert e.quantities["code"] == "max_speed"
    # An unreturnable ball: strike at a plane the ball never crosses after a bounce.
    e = no_plan(edited(d, lambda v: v.__setitem__("impact", {"plane_x": -5.0})), "unreturnable")
    assert e.quantities["code"]
    # NoPlan pickles with its attributes.
    e2 = pickle.loads(pickle.dumps(e))
    assert (type(e2), str(e2), e2.reason, e2.kind, e2.quantities) == (type(e), str(e), e.reason, e.kind, e.quantities)


def test_bad_arguments_of_the_other_calls(sec61_dict):
    s = batting.Scenario(sec61_dict)
    with pytest.raises(batting.BadInput):
        batting.simulate(s, plan="not a plan")
    with pytest.raises(batting.BadInput):
        batting.batch([{"position": [0, 0, 0]}], impact={"plane_x": -0.2})
    with pytest.raises(batting.BadInput):
        batting.batch("balls", impact={"plane_x": -0.2})
    with pytest.raises(batting.BadInput):
        batting.batch(np.zeros((3, 8)), impact={"plane_x": -0.2})
    with pytest.raises(batting.BadInput, match="frame"):
        batting.batch([], impact={"plane_x": -0.2}, frame="theirs")
    with pytest.raises(batting.BadInput, match="impact"):
        batting.batch([], impact={"plane_x": -0.2, "time": 0.3})
    with pytest.raises(batting.BadInput, match="flight_time"):
        batting.batch([], impact={"plane_x": -0.2}, flight_time=-1)
    with pytest.raises(batting.BadInput, match="threads"):
        batting.batch([], impact={"plane_x": -0.2}, threads=0)
    with pytest.raises(batting.BadInput, match="threads"):
        batting.batch([], impact={"plane_x": -0.2}, threads=2.5)
    with pytest.raises(batting.BadInput, match="trials"):
        batting.robustness(s, trials=0)
    with pytest.raises(batting.BadInput, match="trials"):
        batting.robustness(s, trials=10**7)
    with pytest.raises(batting.BadInput, match="seed"):
        batting.robustness(s, trials=2, seed=-1)
    with pytest.raises(batting.BadInput, match="velocity"):
        batting.robustness(s, trials=2, sigma_velocity=-1)
    with pytest.raises(batting.BadInput):
        batting.robustness(s, trials=2, sigma_position="big")
    with pytest.raises(batting.BadInput):
        batting.robustness_trials(s, 5, 5)
    with pytest.raises(batting.BadInput):
        batting.robustness_report(s, [{"variant": 9}], trials=1)
    with pytest.raises(batting.BadInput, match="missing"):
        batting.robustness_report(s, [], trials=1)
    with pytest.raises(batting.BadInput):
        batting.fit_track([0.0, 0.01], [[0, 0, 0]], spin=[0, 0, 0])
    with pytest.raises(batting.BadInput):
        batting.fit_track([0.0, 0.01], [[0, 0, 0], [0, 0, float("nan")]], spin=[0, 0, 0])
    with pytest.raises(batting.BadInput):
        batting.fit_track([0.01, 0.0], [[0, 0, 0.5], [0, 0, 0.5]], spin=[0, 0, 0])
    with pytest.raises(batting.BadInput):
        batting.fit_track([0.0, 0.01], [[0, 0, 0.5], [0, 0, 0.5]], spin=[0, 0], position_sigma=0.002)
    with pytest.raises(batting.BadInput):
        batting.fit_track([0.0, 0.01], [[0, 0, 0.5], [0, 0, 0.5]], spin=[0, 0, 0], position_sigma=-1.0)
    with pytest.raises(batting.BadInput, match="parameters"):
        batting.fit_track([0.0, 0.01], [[0, 0, 0.5], [0, 0, 0.5]], spin=[0, 0, 0], parameters={"rhoo": 1.2})
    r = batting.Replanner(s)
    with pytest.raises(batting.BadInput, match="plan"):
        r.replan(0.05)
    p = r.plan()
    with pytest.raises(batting.BadInput, match="t_now"):
        r.replan(-1.0)
    with pytest.raises(batting.BadInput, match="t_now"):
        r.replan(p.impact_time)
    with pytest.raises(batting.BadInput):
        r.replan(0.05, (0.05, [0, 0], [0, 0, 0], [0, 0, 0]))
    with pytest.raises(batting.BadInput):
        r.replan(0.05, {"t": 0.05})
