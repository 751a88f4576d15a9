"""The real-arm study: which of the 2,704 DeepMind serves can a Franka Panda, a UR10, a
UFACTORY xArm7 and a 2-axis gantry carrying the xArm7 return (workspace mode, the stroke
planned in joint space within each arm's joint position, velocity and acceleration limits),
why the rest cannot be, and what the joint-space stroke costs against tracking the paddle's
SE(3) plan with the same arm.

Run from the repository root in the test environment (it has example-robot-data, whose
URDFs are read from the installed package and never copied into the repository):

    cargo build --release -p batting-cli
    cargo xtask test --python-only        # makes target/py-venv with batting built in it
    target/py-venv/bin/python crates/batting-py/examples/arm_study.py \\
        --cli target/release/batting --out target/arm-study [--subset N] [--cost-sample M]

It writes, under --out, each arm's URDF (the example-robot-data file without its visual,
collision and transmission elements, velocity limits set to the maker's datasheet; for the
gantry, two prismatic axes composed in front of the xArm7's chain), the robot objects given
to `batting batch --robot`, each batch's output and a summary table (Markdown, README form).

Limits (rad/s, rad/s²; m/s, m/s² for the gantry axes) and their sources:

- Franka Panda: q̇max = 2.175 (joints 1-4), 2.61 (5-7); q̈max = 15, 7.5, 10, 12.5, 15, 20, 20.
  Franka's "Robot and interface specifications", limits for Panda (the documentation of
  libfranka, `frankaemika.github.io/docs/control_parameters.html`; libfranka's
  `kMaxJointVelocity`/`kMaxJointAcceleration` hold the same numbers).
- UR10 (CB3): q̇max = 120 °/s (base, shoulder), 180 °/s (elbow, wrists): the UR10 technical
  specifications sheet ("Joint speed"). Universal Robots publishes no joint acceleration
  limit (the arm is torque-limited): ASSUMED 10 rad/s² on every joint, a round value below
  the Panda's smallest, for an arm with a 1.3 m reach.
- xArm7: q̇max = 180 °/s every joint (UFACTORY xArm7 specifications, "Joint speed"; the
  URDF's 3.14 rad/s). UFACTORY's datasheet gives no joint acceleration: ASSUMED 20 rad/s²
  (the Panda's wrist joints; the two arms share their payload class and a 7-axis layout).
- Gantry axes (composed, no maker): ASSUMED 3 m/s and 20 m/s² (about 2 g), typical of
  belt-driven linear modules; travel 0.5 m along x and 1.6 m along y.

Base poses (world frame: table top z = 0, x along the table from our end, y across it,
0 ≤ y ≤ 1.525): the fixed arms stand at (−0.3, 0.7625, 0), facing +x: 0.3 m behind the end
line (room for the base and the links swept over the edge), on the table's centre line so
that both sides of the workspace box are equally far, on a pedestal flush with the table top
(the serves are struck 0.1-0.8 m above it, around the shoulder height of these arms). The
gantry's frame is at (−0.7, 0.7625, 0); its carriage travels x ∈ [0, 0.5] and
y ∈ [−0.8, 0.8], so the xArm7's base moves over x ∈ [−0.7, −0.2], y ∈ [−0.04, 1.56].

The paddle: its centre 0.16 m out along the tip link's z axis (the flange's axis; a blade
centre beyond a short handle), its face normal along the tip's x axis (so the last joint
rolls the face). The rest (and start) posture: the configuration nearest the maker's ready
posture that puts the paddle centre at (0.0, 0.7625, 0.35) with the face towards the net
(+x), found by damped least squares on `batting.Robot`'s FK and Jacobian from that ready
posture.
"""

from __future__ import annotations

import argparse
import copy
import importlib.metadata
import json
import math
import os
import re
import subprocess
import sys
import time
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

import batting

WORKSPACE = "-0.4,-0.2,0.1,0.4,1.725,0.8"  # the README's workspace box (m)
FLIGHT_TIME = 0.6
TARGET = [2.055, 0.7625, 0.02]
PADDLE = {"position": [0.0, 0.0, 0.16], "normal": [1.0, 0.0, 0.0]}
REST_POINT = np.array([0.0, 0.7625, 0.35])
REST_NORMAL = np.array([1.0, 0.0, 0.0])
DEG = math.pi / 180.0
# The shortest rotation taking z to PADDLE["normal"] = x: a quarter turn about y.
MOUNT = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])
FIXED_BASE = {
    "position": [-0.3, 0.7625, 0.0],
    "orientation": [[1, 0, 0], [0, 1, 0], [0, 0, 1]],
}

ARMS = {
    "panda": {
        "file": "panda_description/urdf/panda.urdf",
        "base": "panda_link0",
        "tip": "panda_link8",
        "velocity": [2.175] * 4 + [2.61] * 3,
        "acceleration": [15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0],
        # Franka's ready posture (franka_ros, "ready").
        "ready": [0.0, -math.pi / 4, 0.0, -3 * math.pi / 4, 0.0, math.pi / 2, math.pi / 4],
        "base_pose": FIXED_BASE,
    },
    "ur10": {
        "file": "ur_description/urdf/ur10_robot.urdf",
        "base": "base_link",
        "tip": "tool0",
        "velocity": [120 * DEG] * 2 + [180 * DEG] * 4,
        "acceleration": [10.0] * 6,
        # An elbow-up posture, tool forward (Universal Robots' home is the arm upright).
        "ready": [0.0, -math.pi / 2, math.pi / 2, -math.pi / 2, -math.pi / 2, 0.0],
        "base_pose": FIXED_BASE,
    },
    "xarm7": {
        "file": "xarm_description/urdf/xarm7.urdf",
        "base": "link_base",
        "tip": "link_eef",
        "velocity": [180 * DEG] * 7,
        "acceleration": [20.0] * 7,
        # UFACTORY's "ready" posture (joint 4 and 6 bent, tool down) turned forward.
        "ready": [0.0, 0.0, 0.0, math.pi / 2, 0.0, math.pi / 2, 0.0],
        "base_pose": FIXED_BASE,
    },
}
GANTRY = {
    "arm": "xarm7",
    "x": (0.0, 0.5),
    "y": (-0.8, 0.8),
    "velocity": 3.0,
    "acceleration": 20.0,
    "ready": [0.3, 0.0],
    "base_pose": {
        "position": [-0.7, 0.7625, 0.0],
        "orientation": [[1, 0, 0], [0, 1, 0], [0, 0, 1]],
    },
}


def installed(relative: str) -> Path:
    for f in importlib.metadata.files("example-robot-data") or []:
        if str(f).replace("\\", "/").endswith("example-robot-data/robots/" + relative):
            return Path(f.locate())
    sys.exit(f"{relative} is not in the installed example-robot-data")


def kinematic_urdf(src: Path, velocity: dict[str, float]) -> ET.Element:
    """The URDF's links and joints only (no meshes, collisions or transmissions), with the
    velocity limits of the named joints replaced."""
    root = ET.parse(src).getroot()
    out = ET.Element("robot", {"name": root.get("name", "robot")})
    for el in root:
        if el.tag == "link":
            link = ET.SubElement(out, "link", {"name": el.get("name")})
            inertial = el.find("inertial")
            if inertial is not None:
                link.append(copy.deepcopy(inertial))
        elif el.tag == "joint":
            j = copy.deepcopy(el)
            name = j.get("name")
            if name in velocity:
                lim = j.find("limit")
                lim.set("velocity", repr(velocity[name]))
            out.append(j)
    return out


def joint_names(root: ET.Element, base: str, tip: str) -> list[str]:
    parent_of = {}
    for j in root.findall("joint"):
        parent_of[j.find("child").get("link")] = j
    names, link = [], tip
    while link != base:
        j = parent_of[link]
        if j.get("type") != "fixed":
            names.append(j.get("name"))
        link = j.find("parent").get("link")
    return names[::-1]


def rest_posture(robot: batting.Robot, ready: np.ndarray) -> np.ndarray:
    """Damped least squares from `ready` to the paddle at REST_POINT facing REST_NORMAL,
    pulled towards `ready` in the null space, clamped inside the limits."""
    q = ready.copy()
    lo, hi = robot.lower + 1e-3, robot.upper - 1e-3
    for _ in range(3000):
        f = robot.fk(q)
        e_p = REST_POINT - f["paddle_position"]
        e_n = np.cross(f["paddle_normal"], REST_NORMAL)
        if np.linalg.norm(e_p) < 1e-9 and np.linalg.norm(e_n) < 1e-9:
            break
        j = robot.jacobian(q, point="paddle")
        task = np.concatenate([e_p, e_n])
        lam = 1e-3
        jt = j.T @ np.linalg.inv(j @ j.T + lam**2 * np.eye(6))
        null = np.eye(robot.dof) - jt @ j
        q = np.clip(q + jt @ task + 0.1 * null @ (ready - q), lo, hi)
    f = robot.fk(q)
    err = np.linalg.norm(REST_POINT - f["paddle_position"])
    ang = math.acos(min(1.0, float(f["paddle_normal"] @ REST_NORMAL)))
    if err > 1e-6 or ang > 1e-6:
        print(f"  rest posture off by {err:.2e} m, {ang:.2e} rad", file=sys.stderr)
    return q


def write_arm(name: str, out: Path) -> tuple[Path, dict]:
    """The arm's URDF and robot object under `out`."""
    if name == "gantry":
        spec = ARMS[GANTRY["arm"]]
    else:
        spec = ARMS[name]
    src = installed(spec["file"])
    root = ET.parse(src).getroot()
    names = joint_names(root, spec["base"], spec["tip"])
    assert len(names) == len(spec["velocity"]), (name, names)
    urdf = kinematic_urdf(src, dict(zip(names, spec["velocity"])))
    base, accel, ready = spec["base"], list(spec["acceleration"]), list(spec["ready"])
    base_pose = spec["base_pose"]
    if name == "gantry":
        # Two prismatic axes in front of the arm: frame → x carriage → y carriage → arm base.
        g = GANTRY
        new = ET.Element("robot", {"name": "gantry_xy_" + urdf.get("name")})
        for link in ("gantry_frame", "gantry_x_carriage", "gantry_y_carriage"):
            ET.SubElement(new, "link", {"name": link})
        for jn, parent, child, axis, (lo, hi) in (
            ("gantry_x", "gantry_frame", "gantry_x_carriage", "1 0 0", g["x"]),
            ("gantry_y", "gantry_x_carriage", "gantry_y_carriage", "0 1 0", g["y"]),
        ):
            j = ET.SubElement(new, "joint", {"name": jn, "type": "prismatic"})
            ET.SubElement(j, "parent", {"link": parent})
            ET.SubElement(j, "child", {"link": child})
            ET.SubElement(j, "origin", {"xyz": "0 0 0", "rpy": "0 0 0"})
            ET.SubElement(j, "axis", {"xyz": axis})
            ET.SubElement(
                j,
                "limit",
                {"lower": repr(lo), "upper": repr(hi), "velocity": repr(g["velocity"]),
                 "effort": "1000"},
            )
        mount = ET.SubElement(new, "joint", {"name": "gantry_mount", "type": "fixed"})
        ET.SubElement(mount, "parent", {"link": "gantry_y_carriage"})
        ET.SubElement(mount, "child", {"link": base})
        ET.SubElement(mount, "origin", {"xyz": "0 0 0", "rpy": "0 0 0"})
        # The arm's own tree below its base (its fixed joint to a "world" link dropped).
        for el in urdf:
            if el.tag == "joint" and el.find("child").get("link") == base:
                continue
            if el.tag == "link" and el.get("name") == "world":
                continue
            new.append(el)
        urdf = new
        base = "gantry_frame"
        accel = [g["acceleration"]] * 2 + accel
        ready = list(g["ready"]) + ready
        base_pose = g["base_pose"]
    path = out / f"{name}.urdf"
    ET.ElementTree(urdf).write(path, encoding="unicode", xml_declaration=True)
    robot = batting.Robot(
        path, base, spec["tip"], base_pose=base_pose, paddle_mount=PADDLE,
        acceleration_limits=accel,
    )
    rest = rest_posture(robot, np.array(ready))
    obj = {
        "urdf": path.name,
        "base_link": base,
        "tip_link": spec["tip"],
        "base_pose": base_pose,
        "paddle_mount": PADDLE,
        "acceleration_limits": accel,
        "rest": rest.tolist(),
        "start": {"q": rest.tolist(), "qd": [0.0] * robot.dof},
    }
    robot_file = out / f"{name}-robot.json"
    robot_file.write_text(json.dumps(obj, indent=1))
    return robot_file, obj


ROW = re.compile(r"^\s*(\d+)\s+(returned|unreturnable|infeasible|failed)\s+(\S+)")
REASON = re.compile(r"^\s*(\d+)\s+(unreturnable|infeasible|failed)\s+(\S+)\s*$")


def run_batch(cli: str, serves: Path, robot_file: Path | None, log: Path) -> dict:
    args = [cli, "batch", str(serves), "--frame", "deepmind", f"--workspace={WORKSPACE}"]
    if robot_file is not None:
        args += ["--robot", str(robot_file)]
    t0 = time.time()
    r = subprocess.run(args, capture_output=True, text=True, check=False)
    wall = time.time() - t0
    log.write_text(r.stdout + r.stderr)
    if r.returncode not in (0, 1):
        sys.exit(f"{' '.join(args)} exited {r.returncode}: {r.stderr}")
    times, reasons, in_reasons = {}, {}, False
    for line in r.stdout.splitlines():
        if line.startswith("reasons:"):
            in_reasons = True
            continue
        if in_reasons:
            m = REASON.match(line)
            if m:
                reasons[f"{m.group(2)} {m.group(3)}"] = int(m.group(1))
            continue
        m = ROW.match(line)
        if m and m.group(2) == "returned":
            times[int(m.group(1))] = float(m.group(3))
    summary = [ln for ln in r.stdout.splitlines() if " balls: " in ln]
    return {"returned": times, "reasons": reasons, "summary": summary, "wall_s": wall}


def ours(rec: dict) -> dict:
    """A DeepMind serve record in the paper's frame (x = 1.37 + y_dm, y = 0.7625 − x_dm)."""
    return {
        "position": [1.37 + rec["pos_y"], 0.7625 - rec["pos_x"], rec["pos_z"]],
        "velocity": [rec["vel_y"], -rec["vel_x"], rec["vel_z"]],
        "spin": [rec["w_vel_y"], -rec["w_vel_x"], rec["w_vel_z"]],
    }


def tracking_cost(robot: batting.Robot, q0: np.ndarray, samples: list, t_i: float,
                  weights: np.ndarray) -> tuple[float, float, float]:
    """Differential IK of the SE(3) plan's paddle (centre + normal) at its command rate,
    damped least squares with the null space pulled to the start posture, joints clamped
    to their limits: (∫ Σ w q̈² dt over [0, t_i], worst position error m, worst |q̇|/q̇max)."""
    q = q0.copy()
    qs = [q.copy()]
    ts = [s["t"] for s in samples if s["t"] <= t_i + 1e-12]
    worst = 0.0
    for k in range(1, len(ts)):
        dt = ts[k] - ts[k - 1]
        s = samples[k]
        p_ref = np.array(s["position"])
        n_ref = np.array(s["orientation"]) @ np.array([0.0, 0.0, 1.0])
        v_ref = np.array(s["velocity"])
        f = robot.fk(q)
        e_p = p_ref - f["paddle_position"]
        e_n = np.cross(f["paddle_normal"], n_ref)
        j = robot.jacobian(q, point="paddle")
        task = np.concatenate([v_ref + e_p / dt, e_n / dt])
        jt = j.T @ np.linalg.inv(j @ j.T + 1e-4 * np.eye(6))
        null = np.eye(robot.dof) - jt @ j
        qd = jt @ task + null @ (q0 - q)
        q = np.clip(q + qd * dt, robot.lower, robot.upper)
        qs.append(q.copy())
        worst = max(worst, float(np.linalg.norm(e_p)))
    qs = np.array(qs)
    dt = np.diff(ts)
    qd = np.diff(qs, axis=0) / dt[:, None]
    qdd = np.diff(qd, axis=0) / dt[1:, None]
    cost = float(np.sum(weights * qdd**2 * dt[1:, None]))
    speed = float(np.max(np.abs(qd) / robot.velocity_limits))
    return cost, worst, speed


def cost_comparison(cli: str, name: str, robot_file: Path, obj: dict, records: list,
                    returned: dict, m: int, rng: np.random.Generator) -> dict:
    """Joint-space stroke cost against tracking the SE(3) plan, on m returned serves."""
    robot = batting.Robot(
        robot_file.parent / obj["urdf"], obj["base_link"], obj["tip_link"],
        base_pose=obj["base_pose"], paddle_mount=obj["paddle_mount"],
        acceleration_limits=obj["acceleration_limits"],
    )
    weights = np.ones(robot.dof)  # 1 per rad², 1/ℓ² with ℓ = 1 m per m² (the planner's)
    q0 = np.array(obj["start"]["q"])
    f0 = robot.fk(q0)
    ids = sorted(returned)
    pick = sorted(rng.choice(ids, size=min(m, len(ids)), replace=False).tolist())
    rows = []
    for i in pick:
        t_i = returned[i]
        sc = {
            "ball": ours(records[i]),
            "impact": {"time": t_i},
            "target": {"position": TARGET, "flight_time": FLIGHT_TIME,
                       "spin": {"y": 0.0, "z": 0.0}},
        }
        arm = dict(sc, robot=dict(obj, urdf=str(robot_file.parent / obj["urdf"])))
        r = subprocess.run([cli, "plan", "--json", "-"], input=json.dumps(arm),
                           capture_output=True, text=True, check=False)
        if r.returncode != 0:
            rows.append({"id": i, "joint": None, "why": r.stderr.strip()})
            continue
        jcost = json.loads(r.stdout)["joints"]["stroke_cost"]
        free = dict(sc, paddle={
            "position": f0["paddle_position"].tolist(),
            # The planner's paddle frame on the arm: the tip frame turned by the shortest
            # rotation taking z to the mount's normal (x here: a quarter turn about y).
            "orientation": (f0["tip_rotation"] @ MOUNT).tolist(),
            "velocity": [0.0, 0.0, 0.0],
            "angular_velocity": [0.0, 0.0, 0.0],
        })
        r = subprocess.run([cli, "plan", "--json", "-"], input=json.dumps(free),
                           capture_output=True, text=True, check=False)
        if r.returncode != 0:
            rows.append({"id": i, "joint": jcost, "track": None, "why": r.stderr.strip()})
            continue
        samples = json.loads(r.stdout)["command"]["samples"]
        tcost, err, speed = tracking_cost(robot, q0, samples, t_i, weights)
        rows.append({"id": i, "joint": jcost, "track": tcost, "track_err": err,
                     "track_speed": speed})
    return {"rows": rows}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--cli", default="target/release/batting")
    ap.add_argument("--serves", default=None, help="default: ../shared/data/deepmind/serves.json")
    ap.add_argument("--out", default="target/arm-study")
    ap.add_argument("--arms", default="panda,ur10,xarm7,gantry")
    ap.add_argument("--subset", type=int, default=0, help="a seeded subset of N serves")
    ap.add_argument("--cost-sample", type=int, default=30)
    ap.add_argument("--seed", type=int, default=2016)
    a = ap.parse_args()
    repo = Path(__file__).resolve().parents[3]
    serves = Path(a.serves) if a.serves else repo.parent / "shared/data/deepmind/serves.json"
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    records = json.loads(serves.read_text())
    rng = np.random.default_rng(a.seed)
    if a.subset:
        keep = sorted(rng.choice(len(records), size=a.subset, replace=False).tolist())
        records = [records[i] for i in keep]
    # Ids are the record index in the file given to batch.
    for k, r in enumerate(records):
        r["id"] = k
    sfile = out / "serves.json"
    sfile.write_text(json.dumps(records))
    results = {}
    # The free paddle (no arm) on the same serves and workspace: what the arms are held to.
    res = run_batch(a.cli, sfile, None, out / "free-batch.txt")
    print(f"== free paddle: {res['summary']} ({res['wall_s']:.0f} s)", file=sys.stderr)
    results["free paddle"] = res
    for name in a.arms.split(","):
        robot_file, obj = write_arm(name, out)
        print(f"== {name}: rest {np.round(obj['rest'], 3).tolist()}", file=sys.stderr)
        res = run_batch(a.cli, sfile, robot_file, out / f"{name}-batch.txt")
        print(f"   {res['summary']} ({res['wall_s']:.0f} s) {res['reasons']}", file=sys.stderr)
        if a.cost_sample:
            res["cost"] = cost_comparison(a.cli, name, robot_file, obj, records,
                                          res["returned"], a.cost_sample, rng)
        results[name] = res
    (out / "results.json").write_text(json.dumps(results, indent=1))
    print(table(results, len(records)))


def table(results: dict, n: int) -> str:
    names = list(results)
    codes = sorted({c for r in results.values() for c in r["reasons"]})
    lines = ["| | " + " | ".join(names) + " |", "|---" * (len(names) + 1) + "|"]
    lines.append("| returned | " + " | ".join(
        f"{len(results[k]['returned'])} ({100 * len(results[k]['returned']) / n:.1f}%)"
        for k in names) + " |")
    for c in codes:
        lines.append(f"| {c} | " + " | ".join(str(results[k]["reasons"].get(c, 0))
                                               for k in names) + " |")
    costed = [k for k in names if "cost" in results[k]]
    if costed:
        names = costed
        lines.append("| | " + " | ".join(names) + " |")
        def med(k, f):
            v = [f(r) for r in results[k]["cost"]["rows"] if r.get("track") is not None]
            return float(np.median(v)) if v else float("nan")
        lines.append("| serves compared | " + " | ".join(
            str(sum(1 for r in results[k]["cost"]["rows"] if r.get("track") is not None))
            for k in names) + " |")
        lines.append("| median ∫Σw q̈² dt to t_i, joint-space stroke | " + " | ".join(
            f"{med(k, lambda r: r['joint']):.1f}" for k in names) + " |")
        lines.append("| median ∫Σw q̈² dt to t_i, tracking the SE(3) plan | " + " | ".join(
            f"{med(k, lambda r: r['track']):.1f}" for k in names) + " |")
        lines.append("| median ratio tracking / joint-space | " + " | ".join(
            f"{med(k, lambda r: r['track'] / r['joint']):.2f}" for k in names) + " |")
        lines.append("| tracking off the plan by > 1 mm | " + " | ".join(
            str(sum(1 for r in results[k]["cost"]["rows"]
                    if r.get("track") is not None and r["track_err"] > 1e-3))
            for k in names) + " |")
        lines.append("| tracking over a velocity limit | " + " | ".join(
            str(sum(1 for r in results[k]["cost"]["rows"]
                    if r.get("track") is not None and r["track_speed"] > 1.0))
            for k in names) + " |")
    return "\n".join(lines)


if __name__ == "__main__":
    main()
