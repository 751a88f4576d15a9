"""Type stub of the package `batting` (SI units, the paper's world frame, numpy float64)."""

from os import PathLike
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

Array = npt.NDArray[np.float64]
ArrayLike = Union[npt.ArrayLike, Sequence[float]]
ScenarioLike = Union["Scenario", Mapping[str, Any]]

class BattingError(Exception): ...
class BadInput(BattingError, ValueError): ...

class NoPlan(BattingError):
    reason: str
    kind: str
    quantities: Dict[str, Any]
    def __init__(
        self,
        message: str,
        reason: str = ...,
        kind: str = ...,
        quantities: Optional[Dict[str, Any]] = ...,
    ) -> None: ...

class InternalError(BattingError): ...

class Scenario:
    """A validated planning scenario (the CLI's scenario schema)."""
    def __init__(self, mapping: Optional[Mapping[str, Any]] = ..., **fields: Any) -> None: ...
    @staticmethod
    def from_json(text: str) -> Scenario: ...
    @staticmethod
    def from_toml(text: str) -> Scenario: ...
    @staticmethod
    def from_file(path: Union[str, PathLike[str]]) -> Scenario: ...
    def to_dict(self) -> Dict[str, Any]: ...

class Trajectory:
    """The commanded paddle motion: arc, constant velocity through the impact, decay."""
    @property
    def start_time(self) -> float: ...
    @property
    def arc_end(self) -> float: ...
    @property
    def impact_time(self) -> float: ...
    @property
    def end_time(self) -> float: ...
    def at(self, t: float) -> Dict[str, Any]: ...
    def sample(self, rate_hz: float = 1000.0) -> Dict[str, Array]: ...

class Plan:
    """A planned stroke."""
    @property
    def impact_time(self) -> float: ...
    @property
    def ball_position(self) -> Array: ...
    @property
    def ball_velocity_before(self) -> Array: ...
    @property
    def ball_spin_before(self) -> Array: ...
    @property
    def ball_velocity_after(self) -> Array: ...
    @property
    def ball_spin_after(self) -> Array: ...
    @property
    def paddle_position(self) -> Array: ...
    @property
    def paddle_orientation(self) -> Array: ...
    @property
    def paddle_quaternion(self) -> Array: ...
    @property
    def paddle_velocity(self) -> Array: ...
    @property
    def paddle_angular_velocity(self) -> Array: ...
    @property
    def cost(self) -> Dict[str, float]: ...
    @property
    def solver(self) -> str: ...
    @property
    def timing_us(self) -> Dict[str, float]: ...
    @property
    def checks(self) -> Dict[str, Any]: ...
    @property
    def trajectory(self) -> Trajectory: ...
    def to_dict(self, rate_hz: float = 1000.0, timing: bool = True) -> Dict[str, Any]: ...

class SimulationReport:
    """The closed-loop simulation's measures (the CLI's simulate --json)."""
    @property
    def outcome(self) -> str: ...
    @property
    def impact_time_error(self) -> Optional[float]: ...
    @property
    def impact_position_error(self) -> Optional[float]: ...
    @property
    def landing_time_error(self) -> Optional[float]: ...
    @property
    def landing_position_error(self) -> Optional[float]: ...
    @property
    def cleared_net(self) -> bool: ...
    @property
    def landed_on_opponent_court(self) -> bool: ...
    @property
    def contact_time(self) -> Optional[float]: ...
    @property
    def landing_time(self) -> Optional[float]: ...
    @property
    def landing_position(self) -> Optional[Array]: ...
    def to_dict(self) -> Dict[str, Any]: ...

BallEstimate = Union[
    Tuple[float, ArrayLike, ArrayLike, ArrayLike], Mapping[str, Any], None
]

class Replanner:
    """A replanning control loop with the command continuous at every replan."""
    def __init__(self, scenario: ScenarioLike) -> None: ...
    @property
    def scenario(self) -> Scenario: ...
    @property
    def previous(self) -> Optional[Plan]: ...
    def plan(self) -> Plan: ...
    def replan(self, t_now: float, ball_estimate: BallEstimate = ...) -> Plan: ...

class Robot:
    """An arm's kinematic chain from its URDF (world frame; SI units)."""
    def __init__(
        self,
        urdf: Union[str, PathLike[str]],
        base_link: str,
        tip_link: str,
        base_pose: Optional[Union[Mapping[str, Any], ArrayLike]] = ...,
        paddle_mount: Optional[Mapping[str, Any]] = ...,
        acceleration_limits: Optional[ArrayLike] = ...,
        rest: Optional[ArrayLike] = ...,
        start: Optional[Mapping[str, Any]] = ...,
    ) -> None: ...
    @property
    def dof(self) -> int: ...
    @property
    def joint_names(self) -> List[str]: ...
    @property
    def joint_kinds(self) -> List[str]: ...
    @property
    def lower(self) -> npt.NDArray[np.float64]: ...
    @property
    def upper(self) -> npt.NDArray[np.float64]: ...
    @property
    def velocity_limits(self) -> npt.NDArray[np.float64]: ...
    @property
    def acceleration_limits(self) -> Optional[npt.NDArray[np.float64]]: ...
    @property
    def base_link(self) -> str: ...
    @property
    def tip_link(self) -> str: ...
    @property
    def base_pose(self) -> npt.NDArray[np.float64]: ...
    def fk(self, q: ArrayLike) -> Dict[str, npt.NDArray[np.float64]]: ...
    def jacobian(self, q: ArrayLike, point: str = ...) -> npt.NDArray[np.float64]: ...
    def paddle_twist(
        self, q: ArrayLike, qd: ArrayLike
    ) -> Tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]: ...
    def manipulability(self, q: ArrayLike) -> float: ...
    def to_dict(self) -> Dict[str, Any]: ...

def plan(scenario: ScenarioLike) -> Plan: ...
def simulate(scenario: ScenarioLike, plan: Optional[Plan] = ...) -> SimulationReport: ...
def continuity_tolerance() -> float: ...
def fit_track(
    t: ArrayLike,
    positions: ArrayLike,
    spin: ArrayLike,
    velocities: Optional[ArrayLike] = ...,
    position_sigma: float = ...,
    velocity_sigma: float = ...,
    impact_time: Optional[float] = ...,
    parameters: Optional[Mapping[str, float]] = ...,
) -> Dict[str, Any]: ...
def batch(
    balls: Union[Sequence[Mapping[str, Any]], ArrayLike],
    *,
    impact: Mapping[str, Any],
    frame: Optional[str] = ...,
    target: Optional[ArrayLike] = ...,
    flight_time: Optional[float] = ...,
    spin: Optional[Tuple[float, float]] = ...,
    paddle: Optional[Mapping[str, Any]] = ...,
    contact: Optional[str] = ...,
    method: Optional[str] = ...,
    parameters: Optional[Mapping[str, float]] = ...,
    paddle_limits: Optional[Mapping[str, float]] = ...,
    threads: Optional[int] = ...,
    timing: bool = ...,
) -> List[Dict[str, Any]]: ...
def robustness(
    scenario: ScenarioLike,
    *,
    trials: int = ...,
    seed: int = ...,
    sigma_position: float = ...,
    sigma_velocity: float = ...,
    sigma_spin_relative: float = ...,
    sigma_spin: Optional[float] = ...,
    sigma_model: Optional[float] = ...,
    sigma_drag: Optional[float] = ...,
    sigma_lift: Optional[float] = ...,
    sigma_restitution: Optional[float] = ...,
    threads: Optional[int] = ...,
) -> Dict[str, Any]: ...
def robustness_trials(
    scenario: ScenarioLike,
    start: int,
    stop: int,
    *,
    seed: int = ...,
    sigma_position: float = ...,
    sigma_velocity: float = ...,
    sigma_spin_relative: float = ...,
    sigma_spin: Optional[float] = ...,
    sigma_model: Optional[float] = ...,
    sigma_drag: Optional[float] = ...,
    sigma_lift: Optional[float] = ...,
    sigma_restitution: Optional[float] = ...,
    threads: Optional[int] = ...,
) -> List[Dict[str, Any]]: ...
def robustness_report(
    scenario: ScenarioLike,
    records: Sequence[Mapping[str, Any]],
    *,
    trials: int,
    seed: int = ...,
    sigma_position: float = ...,
    sigma_velocity: float = ...,
    sigma_spin_relative: float = ...,
    sigma_spin: Optional[float] = ...,
    sigma_model: Optional[float] = ...,
    sigma_drag: Optional[float] = ...,
    sigma_lift: Optional[float] = ...,
    sigma_restitution: Optional[float] = ...,
) -> Dict[str, Any]: ...
