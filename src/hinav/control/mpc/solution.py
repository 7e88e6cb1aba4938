"""The result of one MPC solve, and the held-input conventions of the control horizon.

Beyond Nc the inputs are not decision variables. The paper holds the last one
(:func:`hold_inputs`, ``hold: input``): on a bending path the held input cannot follow
the curvature, so the longer the horizon beyond Nc, the more the tail's error pulls the
first inputs away from the path. ``hold: deviation`` (:func:`held_inputs`) holds the last
input's *deviation* from the reference input instead, ``u_i = u_r,i + (u_{Nc-1} -
u_r,Nc-1)``: the tail follows the reference's own curvature, and the input cost of every
held stage charges the same deviation, so the blocked inputs are weighted consistently.

(Re-exported by :mod:`hinav.control.mpc.problem`, where they were first defined.)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hinav._types import FloatArray
from hinav.interfaces.control import SolveStatus


@dataclass(frozen=True)
class Solution:
    """The result of one MPC solve.

    Attributes:
        status: What happened; only :attr:`SolveStatus.SUCCESS` solutions are applied.
        u: ``(Nc, 2)`` optimal inputs (v [m/s], omega [rad/s]); the solver's last iterate
            (or the initial guess) when the solve failed.
        states: ``(Np + 1, 3)`` predicted poses under ``u`` held beyond Nc; row 0 is the
            initial state. Yaw is continuous (unwrapped), not wrapped.
        cost: The objective (eq. 19) of ``u`` [-]; ``nan`` when not finite.
        iterations: Solver iterations (SQP / interior-point / ADMM).
        solve_ms: Wall-clock time of the whole solve call [ms].
        message: The solver's own return status, for the log.
        held: ``(Np, 2)`` the inputs over the prediction horizon as the problem extends
            them beyond Nc, or ``None`` (then ``u`` held).
    """

    status: SolveStatus
    u: FloatArray
    states: FloatArray
    cost: float
    iterations: int
    solve_ms: float
    message: str = ""
    held: FloatArray | None = None

    @property
    def ok(self) -> bool:
        return self.status.ok

    @property
    def np(self) -> int:
        """Prediction horizon Np."""
        return int(self.states.shape[0] - 1)

    @property
    def nc(self) -> int:
        """Control horizon Nc."""
        return int(self.u.shape[0])

    def inputs(self) -> FloatArray:
        """``(Np, 2)`` the input sequence over the prediction horizon (extended beyond Nc)."""
        if self.held is not None and len(self.held) == self.np:
            return np.asarray(self.held)
        return hold_inputs(self.u, self.np)


def hold_inputs(u: FloatArray, horizon: int) -> FloatArray:
    """Extend ``(Nc, 2)`` inputs to ``(horizon, 2)`` by holding the last one.

    Args:
        u: ``(Nc, 2)`` inputs, ``Nc >= 1``.
        horizon: Number of rows wanted (may be less than Nc: the first rows are kept).

    Returns:
        ``(horizon, 2)`` inputs.
    """
    u = np.asarray(u, dtype=float).reshape(-1, 2)
    index = np.minimum(np.arange(horizon), len(u) - 1)
    return np.asarray(u[index])


@dataclass(frozen=True)
class RawResult:
    """What a backend's numerical core returns to :class:`~hinav.control.mpc.problem.BackendBase`.

    Attributes:
        u: ``(Nc, 2)`` inputs.
        status: The mapped status (the base may still downgrade it).
        iterations: Solver iterations.
        message: The solver's own status text.
    """

    u: FloatArray
    status: SolveStatus
    iterations: int
    message: str


def held_inputs(
    u: FloatArray, horizon: int, ref_inputs: FloatArray | None = None, hold: str = "input"
) -> FloatArray:
    """Extend ``(Nc, 2)`` inputs to ``(horizon, 2)`` by the problem's hold (module docstring).

    Args:
        u: ``(Nc, 2)`` inputs [m/s, rad/s].
        horizon: Number of rows wanted.
        ref_inputs: ``(>= horizon, 2)`` reference inputs, needed for ``hold: deviation``.
        hold: ``input`` (hold the last input) or ``deviation`` (hold its deviation from the
            reference input).

    Returns:
        ``(horizon, 2)`` inputs.
    """
    out = hold_inputs(u, horizon)
    nc = len(np.asarray(u).reshape(-1, 2))
    if hold == "deviation" and ref_inputs is not None and horizon > nc:
        ref = np.asarray(ref_inputs, dtype=float).reshape(-1, 2)
        out = out.copy()
        out[nc:] += ref[nc:horizon] - ref[nc - 1]
    return out


__all__ = ["RawResult", "Solution", "held_inputs", "hold_inputs"]
