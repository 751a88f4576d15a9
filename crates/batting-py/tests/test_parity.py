"""The package against the CLI, to the last bit: plan --json --no-timing, simulate --json,
batch --json, for both reference scenarios and 50 DeepMind serves."""

from __future__ import annotations

import json

import pytest

import batting
from conftest import MOVING_PADDLE, SEC_6_1, bit_equal, cli_json, run_cli

REFS = [SEC_6_1, MOVING_PADDLE]


@pytest.mark.parametrize("path", REFS, ids=lambda p: p.name)
def test_plan_dict_equals_cli_json(path):
    cli = cli_json("plan", str(path), "--json", "--no-timing")
    for scenario in (batting.Scenario.from_file(path), json.loads(path.read_text())):
        bit_equal(batting.plan(scenario).to_dict(timing=False), cli)


@pytest.mark.parametrize("path", REFS, ids=lambda p: p.name)
def test_plan_dict_at_another_rate_equals_cli_json(path):
    cli = cli_json("plan", str(path), "--json", "--no-timing", "--rate", "250")
    bit_equal(batting.plan(batting.Scenario.from_file(path)).to_dict(rate_hz=250, timing=False), cli)


@pytest.mark.parametrize("path", REFS, ids=lambda p: p.name)
def test_simulation_dict_equals_cli_json(path):
    cli = cli_json("simulate", str(path), "--json")
    bit_equal(batting.simulate(batting.Scenario.from_file(path)).to_dict(), cli)
    s = batting.Scenario.from_file(path)
    bit_equal(batting.simulate(s, batting.plan(s)).to_dict(), cli)


def test_timing_is_under_the_cli_key():
    d = batting.plan(batting.Scenario.from_file(SEC_6_1)).to_dict()
    assert set(d["timing_us"]) == {"forward", "backward", "reset_inverse", "trajectory", "total"}
    assert all(v >= 0.0 for v in d["timing_us"].values())


def test_toml_and_json_scenarios_agree():
    toml = (
        "[ball]\nposition = [1.2, 0.7, 0.9]\nvelocity = [-3.0, 0.2, 1.5]\nspin = [0.0, 150.0, 0.0]\n"
        "[impact]\ntime = 0.5\n[target]\nposition = [1.9, 0.8, 0.02]\nflight_time = 0.6\n"
        "spin = { y = -100.0, z = 0.0 }\n"
    )
    d = {
        "ball": {"position": [1.2, 0.7, 0.9], "velocity": [-3.0, 0.2, 1.5], "spin": [0.0, 150.0, 0.0]},
        "impact": {"time": 0.5},
        "target": {"position": [1.9, 0.8, 0.02], "flight_time": 0.6, "spin": {"y": -100.0, "z": 0.0}},
    }
    assert batting.Scenario.from_toml(toml).to_dict() == d
    assert batting.Scenario(d).to_dict() == d
    assert batting.Scenario(**d).to_dict() == d
    assert batting.Scenario.from_json(json.dumps(d)).to_dict() == d
    bit_equal(batting.plan(batting.Scenario.from_toml(toml)).to_dict(timing=False),
              batting.plan(d).to_dict(timing=False))


def serve_scenario(serve):
    # The DeepMind frame to ours (shared/data/deepmind/README.md): exact in IEEE arithmetic.
    p = [1.37 + serve["pos_y"], 0.7625 - serve["pos_x"], serve["pos_z"]]
    v = [serve["vel_y"], -serve["vel_x"], serve["vel_z"]]
    w = [serve["w_vel_y"], -serve["w_vel_x"], serve["w_vel_z"]]
    return {
        "ball": {"position": p, "velocity": v, "spin": w},
        "impact": {"plane_x": -0.2},
        "target": {"position": [2.055, 0.7625, 0.02], "flight_time": 0.6, "spin": {"y": 0.0, "z": 0.0}},
    }


def test_fifty_serves_planned_one_by_one_equal_the_cli(serves, tmp_path):
    compared = 0
    for serve in serves[:50]:
        d = serve_scenario(serve)
        f = tmp_path / f"serve{serve['id']}.json"
        f.write_text(json.dumps(d))
        r = run_cli("plan", str(f), "--json", "--no-timing")
        if r.returncode == 0:
            bit_equal(batting.plan(d).to_dict(timing=False), json.loads(r.stdout))
            compared += 1
        else:
            assert r.returncode == 1, r.stderr
            with pytest.raises(batting.NoPlan) as e:
                batting.plan(d)
            assert str(e.value) in r.stderr
    # 3 of the first 50 serves have a plan with these settings (the rest: the CLI and
    # the package fail alike, with the same message, checked above).
    assert compared >= 3, f"only {compared} of 50 serves have a plan"


def test_fifty_serves_batch_equals_cli_batch(serves, tmp_path):
    f = tmp_path / "serves50.json"
    f.write_text(json.dumps(serves[:50]))
    r = run_cli("batch", str(f), "--frame", "deepmind", "--impact-plane", "-0.2", "--json")
    assert r.returncode == 0, r.stderr
    lines = [json.loads(x) for x in r.stdout.splitlines()]
    cli_rows = lines[:-1]
    for row in cli_rows:
        del row["plan_us"]
    rows = batting.batch(serves[:50], impact={"plane_x": -0.2}, frame="deepmind", timing=False)
    bit_equal(rows, cli_rows)
    assert sum(r["outcome"] == "returned" for r in rows) == lines[-1]["summary"]["returned"]
    # The same balls as an (n, 9) array of rows, and on 1 and 3 threads.
    import numpy as np

    keys = ["pos_x", "pos_y", "pos_z", "vel_x", "vel_y", "vel_z", "w_vel_x", "w_vel_y", "w_vel_z"]
    a = np.array([[s[k] for k in keys] for s in serves[:50]])
    by_array = batting.batch(a, impact={"plane_x": -0.2}, frame="deepmind", timing=False, threads=3)
    for x, y in zip(by_array, rows):
        y = dict(y)
        x = dict(x)
        del x["id"], y["id"]
        bit_equal(x, y)
    bit_equal(batting.batch(serves[:50], impact={"plane_x": -0.2}, frame="deepmind", timing=False, threads=1), rows)
