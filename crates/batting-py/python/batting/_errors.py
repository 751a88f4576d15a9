"""The exceptions of the package: a small hierarchy under :class:`BattingError`."""

from __future__ import annotations

from typing import Any, Dict, Optional


class BattingError(Exception):
    """Base class of every error the package raises."""


class BadInput(BattingError, ValueError):
    """Malformed input: a wrong type, a string for a number, a wrong shape, a missing or
    unknown field, NaN or infinity, a value out of range. The message names the field and
    the value. Also a :class:`ValueError`."""


class NoPlan(BattingError):
    """A valid request that has no plan (or whose solver failed).

    Attributes:
        reason: ``"unreturnable"``, ``"infeasible"``, ``"no_descent"`` (the return cannot
            arrive descending at the target with this flight time, never comes down, or the
            ball is below the floor at the impact), ``"spin_not_reachable"``,
            ``"early_contact"``, ``"not_converged"``, ``"capacity"`` or ``"failed"``.
        kind: the planner error's variant path, e.g. ``"Aero::NotConverged"``.
        quantities: the failure's numbers (SI units), e.g. ``{"peak": 7.1, "limit": 5.0,
            "time": 0.31}`` for an infeasible plan, ``{"time", "lead", "penetration"}`` for
            an early contact; ``"code"`` gives an unreturnable ball's reason code or an
            exceeded limit's key.
    """

    def __init__(
        self,
        message: str,
        reason: str = "failed",
        kind: str = "",
        quantities: Optional[Dict[str, Any]] = None,
    ) -> None:
        super().__init__(message)
        self.reason = reason
        self.kind = kind
        self.quantities = dict(quantities or {})

    def __reduce__(self):  # type: ignore[override]
        return (type(self), (str(self), self.reason, self.kind, self.quantities))


class InternalError(BattingError):
    """A broken invariant inside the package (a bug): please report it with the input."""
