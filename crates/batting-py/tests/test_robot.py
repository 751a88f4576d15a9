"""`batting.Robot` against Pinocchio: forward kinematics and the world-aligned geometric
Jacobian of real arms (the URDFs of the Franka Panda, UR5, UR10 and xArm7 shipped by the
``example-robot-data`` package, read from the installed package, never copied into the
repository), and the class's input checks.

Tolerance: 1e-10 (m, and dimensionless for rotations and the angular rows). Both libraries
compose the same ≤ 12 rigid transforms in double precision, each composition adding a
rounding error of a few 1e-16 relative to the ≈ 1 m lever arms, so honest implementations
agree to ≈ 1e-14; a wrong axis, origin, sign or frame convention is off by ≥ 1e-3.
"""

from __future__ import annotations

import importlib.metadata
import math
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import batting

TOL = 1e-10
N_CONFIGURATIONS = 1000


def robot_urdf(relative: str) -> Path:
    """The installed example-robot-data file ``share/example-robot-data/robots/RELATIVE``."""
    files = importlib.metadata.files("example-robot-data") or []
    suffix = "example-robot-data/robots/" + relative
    for f in files:
        if str(f).replace("\\", "/").endswith(suffix):
            p = Path(f.locate())
            assert p.is_file(), p
            return p
    raise AssertionError(f"{relative} is not in the installed example-robot-data")


# (URDF in example-robot-data, base link, tip link, number of moving joints between them)
ARMS = {
    "panda": ("panda_description/urdf/panda.urdf", "panda_link0", "panda_link8", 7),
    "ur5": ("ur_description/urdf/ur5_robot.urdf", "base_link", "tool0", 6),
    "ur10": ("ur_description/urdf/ur10_robot.urdf", "base_link", "tool0", 6),
    "xarm7": ("xarm_description/urdf/xarm7.urdf", "link_base", "link_eef", 7),
}

# A base pose off the origin and tilted (rotation about a skew axis), so that the world
# transform of the chain is exercised too.
_AXIS = np.array([1.0, -2.0, 0.5]) / math.sqrt(5.25)
BASE_R = pin.AngleAxis(0.7, _AXIS).toRotationMatrix()
BASE_P = np.array([-0.45, 0.3, 0.2])
BASE = pin.SE3(BASE_R, BASE_P)
PADDLE_CENTRE = np.array([0.02, -0.01, 0.16])
PADDLE_NORMAL = np.array([0.0, 1.0, 0.0])


def load(name: str):
    rel, base, tip, dof = ARMS[name]
    path = robot_urdf(rel)
    h = np.eye(4)
    h[:3, :3] = BASE_R
    h[:3, 3] = BASE_P
    robot = batting.Robot(
        str(path),
        base,
        tip,
        base_pose=h,
        paddle_mount={"position": PADDLE_CENTRE.tolist(), "normal": PADDLE_NORMAL.tolist()},
    )
    model = pin.buildModelFromUrdf(str(path))
    assert robot.dof == dof
    return robot, model


@pytest.mark.parametrize("name", sorted(ARMS))
def test_fk_and_jacobian_match_pinocchio(name):
    robot, model = load(name)
    data = model.createData()
    _, base, tip, _ = ARMS[name]
    base_id = model.getFrameId(base)
    tip_id = model.getFrameId(tip)
    assert base_id < len(model.frames) and tip_id < len(model.frames)
    # Our chain's joints are Pinocchio joints (1 dof each) by name; the limits agree.
    idx_q, idx_v = [], []
    for k, jn in enumerate(robot.joint_names):
        assert model.existJointName(jn), jn
        j = model.joints[model.getJointId(jn)]
        assert j.nq == 1 and j.nv == 1, jn
        idx_q.append(j.idx_q)
        idx_v.append(j.idx_v)
        assert robot.lower[k] == model.lowerPositionLimit[j.idx_q], jn
        assert robot.upper[k] == model.upperPositionLimit[j.idx_q], jn
        assert robot.velocity_limits[k] == model.velocityLimit[j.idx_v], jn
    assert all(k == "revolute" for k in robot.joint_kinds)

    rng = np.random.default_rng(20160516)
    lo, hi = robot.lower, robot.upper
    worst_fk = worst_jac = 0.0
    for _ in range(N_CONFIGURATIONS):
        q = rng.uniform(lo, hi)
        qp = pin.neutral(model)  # joints outside the chain (the Panda's fingers) at neutral
        qp[idx_q] = q
        pin.forwardKinematics(model, data, qp)
        pin.updateFramePlacements(model, data)
        # The chain's base link is where we put it: world = BASE · (base link → tip).
        rel = data.oMf[base_id].inverse() * data.oMf[tip_id]
        ref = BASE * rel
        f = robot.fk(q)
        assert f["tip"].shape == (4, 4)
        np.testing.assert_array_equal(f["tip"][3], [0.0, 0.0, 0.0, 1.0])
        np.testing.assert_array_equal(f["tip"][:3, :3], f["tip_rotation"])
        np.testing.assert_array_equal(f["tip"][:3, 3], f["tip_position"])
        err = max(
            np.abs(f["tip_position"] - ref.translation).max(),
            np.abs(f["tip_rotation"] - ref.rotation).max(),
            np.abs(f["paddle_position"] - ref.act(PADDLE_CENTRE)).max(),
            np.abs(f["paddle_normal"] - ref.rotation @ PADDLE_NORMAL).max(),
        )
        worst_fk = max(worst_fk, err)

        # LOCAL_WORLD_ALIGNED: the tip origin's velocity and the angular velocity along
        # Pinocchio's world axes, linear rows first; ours are along our world's, which is
        # Pinocchio's rotated by BASE · oMf[base]⁻¹.
        jp = pin.computeFrameJacobian(
            model, data, qp, tip_id, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        )[:, idx_v]
        rot = (BASE * data.oMf[base_id].inverse()).rotation
        ref_j = np.vstack([rot @ jp[:3], rot @ jp[3:]])
        j = robot.jacobian(q)
        assert j.shape == (6, robot.dof)
        # At the paddle centre: v_P = v_tip + ω × (p − p_tip).
        lever = f["paddle_position"] - f["tip_position"]
        ref_jp = ref_j.copy()
        ref_jp[:3] = ref_j[:3] - np.cross(lever, ref_j[3:].T).T
        jpad = robot.jacobian(q, point="paddle")
        worst_jac = max(
            worst_jac, np.abs(j - ref_j).max(), np.abs(jpad - ref_jp).max()
        )
    print(f"{name}: worst FK {worst_fk:.2e}, Jacobian {worst_jac:.2e}")
    assert worst_fk <= TOL, f"{name}: FK differs from Pinocchio by {worst_fk:.3e}"
    assert worst_jac <= TOL, f"{name}: Jacobian differs from Pinocchio by {worst_jac:.3e}"


def test_paddle_twist_and_manipulability_follow_the_jacobian():
    robot, _ = load("panda")
    rng = np.random.default_rng(7)
    q = rng.uniform(robot.lower, robot.upper)
    qd = rng.uniform(-robot.velocity_limits, robot.velocity_limits)
    jp = robot.jacobian(q, point="paddle")
    v, w = robot.paddle_twist(q, qd)
    np.testing.assert_allclose(v, jp[:3] @ qd, rtol=0, atol=1e-12)
    np.testing.assert_allclose(w, jp[3:] @ qd, rtol=0, atol=1e-12)
    jv = jp[:3]
    m = math.sqrt(max(np.linalg.det(jv @ jv.T), 0.0))
    assert math.isclose(robot.manipulability(q), m, rel_tol=1e-9, abs_tol=1e-15)


def test_robot_attributes_and_scenario_object():
    path = robot_urdf(ARMS["ur10"][0])
    r = batting.Robot(path, "base_link", "tool0")  # os.PathLike accepted
    assert r.joint_names == [
        "shoulder_pan_joint",
        "shoulder_lift_joint",
        "elbow_joint",
        "wrist_1_joint",
        "wrist_2_joint",
        "wrist_3_joint",
    ]
    assert r.base_link == "base_link" and r.tip_link == "tool0"
    assert r.acceleration_limits is None
    np.testing.assert_array_equal(r.base_pose, np.eye(4))
    assert "6 moving joints" in repr(r)
    with pytest.raises(batting.BadInput, match="acceleration_limits"):
        r.to_dict()
    a = [10.0] * 6
    r2 = batting.Robot(path, "base_link", "tool0", acceleration_limits=a)
    d = r2.to_dict()
    assert d["urdf"] == str(path) and d["acceleration_limits"] == a
    np.testing.assert_array_equal(r2.acceleration_limits, a)
    # The object is the scenario's robot: the CLI's batch --robot reads it as is.
    assert set(d) == {"urdf", "base_link", "tip_link", "acceleration_limits"}


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"base_link": "no_such_link"}, "no_such_link"),
        ({"tip_link": "nowhere"}, "nowhere"),
        ({"base_pose": np.eye(3)}, "base_pose"),
        ({"base_pose": np.full((4, 4), np.nan)}, "base_pose"),
        ({"base_pose": {"position": [0, 0, 0]}}, "orientation"),
        ({"base_pose": 2.0 * np.eye(4)}, "base_pose"),
        ({"paddle_mount": {"position": [0, 0, 0], "normal": [0, 0, 1], "roll": 0}}, "roll"),
        ({"paddle_mount": {"position": [0, 0, 0], "normal": [0, 0, 0]}}, "normal"),
        ({"acceleration_limits": [10.0] * 5}, "acceleration_limits"),
        ({"acceleration_limits": [10.0] * 5 + [-1.0]}, "acceleration_limits"),
        ({"acceleration_limits": [10.0] * 6, "rest": [0.0] * 6 + [1.0]}, "rest"),
        ({"rest": [0.0, 0.0, 7.0, 0.0, 0.0, 0.0]}, "elbow_joint"),
        ({"start": {"q": [0.0] * 6, "qd": [9.0] * 6}}, "start.qd"),
        ({"urdf": "does/not/exist.urdf"}, "cannot read"),
        ({"urdf": 3.0}, "urdf"),
    ],
)
def test_bad_construction_is_bad_input(kwargs, match):
    args = {
        "urdf": str(robot_urdf(ARMS["ur10"][0])),
        "base_link": "base_link",
        "tip_link": "tool0",
    }
    args.update(kwargs)
    with pytest.raises(batting.BadInput, match=match):
        batting.Robot(**args)


@pytest.mark.parametrize(
    "q, match",
    [
        ([0.0] * 5, "6 moving joints"),
        ([0.0] * 7, "6 moving joints"),
        ([0.0] * 5 + [float("nan")], "not a finite number"),
        ([0.0] * 5 + [float("inf")], "not a finite number"),
        ("abcdef", "q"),
        ([[0.0] * 6], "q"),
    ],
)
def test_bad_configuration_is_bad_input(q, match):
    r = batting.Robot(robot_urdf(ARMS["ur10"][0]), "base_link", "tool0")
    with pytest.raises(batting.BadInput, match=match):
        r.fk(q)
    with pytest.raises(batting.BadInput, match=match):
        r.jacobian(q)
    with pytest.raises(batting.BadInput):
        r.jacobian([0.0] * 6, point="elbow")
    with pytest.raises(batting.BadInput, match="qd"):
        r.paddle_twist([0.0] * 6, [0.0] * 5)
