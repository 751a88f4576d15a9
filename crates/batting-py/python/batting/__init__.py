"""The optimal stroke planner for table-tennis batting robots of Serra, Satici, Ruggiero,
Lippiello and Siciliano (2016), from Python.

Every quantity is SI (m, s, m/s, rad/s), in the paper's world frame: the table top at
z = 0, x along the table from our end, y across it, the net at x = 1.37 m; the paddle's
angular velocity in its body frame. Arrays are numpy float64.

    >>> import batting
    >>> s = batting.Scenario.from_file("moving-paddle-example.json")
    >>> p = batting.plan(s)                # the stroke (GIL released)
    >>> p.impact_time, p.paddle_velocity   # s, m/s
    >>> cmd = p.trajectory.sample(1000.0)  # arrays t, position, orientation, ...
    >>> batting.simulate(s, p).to_dict()   # the paper's error measures

Functions: :func:`plan`, :func:`simulate`, :func:`fit_track`, :func:`batch`,
:func:`robustness` (with :func:`robustness_trials` and :func:`robustness_report` to split
a study); classes :class:`Scenario`, :class:`Plan`, :class:`Trajectory`,
:class:`SimulationReport`, :class:`Replanner`, :class:`Robot` (an arm's chain from
its URDF: forward kinematics and the Jacobian); exceptions :class:`BattingError`,
:class:`BadInput` (a ``ValueError``), :class:`NoPlan`, :class:`InternalError`.
"""

from __future__ import annotations

from ._errors import BadInput, BattingError, InternalError, NoPlan
from ._batting import (
    Plan,
    Replanner,
    Robot,
    Scenario,
    SimulationReport,
    Trajectory,
    batch,
    continuity_tolerance,
    fit_track,
    plan,
    robustness,
    robustness_report,
    robustness_trials,
    simulate,
)
from . import _batting

__all__ = [
    "BadInput",
    "BattingError",
    "InternalError",
    "NoPlan",
    "Plan",
    "Replanner",
    "Robot",
    "Scenario",
    "SimulationReport",
    "Trajectory",
    "batch",
    "continuity_tolerance",
    "fit_track",
    "plan",
    "robustness",
    "robustness_report",
    "robustness_trials",
    "simulate",
]


def _restore_plan(state):  # pickling: Plan.__reduce__
    return _batting._plan_from_state(state)


def _restore_trajectory(state):  # pickling: Trajectory.__reduce__
    return _batting._plan_from_state(state).trajectory


def _restore_report(d):  # pickling: SimulationReport.__reduce__
    return _batting._report_from_dict(d)
