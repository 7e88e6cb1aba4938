"""The MPC problem as named CasADi functions, defined once (SPEC section 3.1, eqs. 19-23).

:class:`~hinav.control.mpc.problem.MPCProblem` builds these from its model, period,
weights and bounds (:attr:`~hinav.control.mpc.problem.MPCProblem.functions`); every
backend only transcribes them: the CasADi backend calls them on its symbols (single or
multiple shooting), the OSQP backend evaluates their values, Jacobians and Hessians
numerically. They are ``SX`` functions: called on ``SX`` arguments they inline their
expression, so a transcription builds the same operation graph as writing it out.

With ``eta = (x, y, yaw)`` [m, m, rad], ``u = (v, omega)`` [m/s, rad/s]:

* ``dynamics(eta, u) -> eta_next``: the model's exact-arc step over the period T (eq. 22).
* ``state_cost(eta, eta_r) -> (l, r)``: ``l = |eta - eta_r|^2_Q`` and its least-squares
  residual ``r = sqrt(diag Q) (eta - eta_r)`` (``l = |r|^2``), the state terms of eq. 19,
  charged at stages 1..Np.
* ``input_cost(u, u_r) -> (l, r)``: ``l = |u - u_r|^2_R`` and ``r = sqrt(diag R) (u - u_r)``,
  the input terms of eq. 19, charged at stages 0..Nc-1.
* constraints, each ``lower <= function(...) <= upper`` (:class:`Constraint`):
  ``input_box(u) = u`` (eq. 20; the backends make it a bound on the decision variables),
  ``rate(u, u_prev) = u - u_prev`` (eq. 21, ``u_prev`` the predecessor, for stage 0 the
  input applied in the previous cycle) and, for a bicycle, ``steering(u) = (omega - k v,
  -omega - k v) <= 0`` with ``k = tan(max_steer) / L`` (the steering limit, linear for
  ``v >= 0``).

Eq. 19 has no separate terminal cost: the last predicted pose is weighted by the same Q,
i.e. ``state_cost`` at stage Np.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from hinav._types import FloatArray
from hinav.core.models import Unicycle


@dataclass(frozen=True)
class Constraint:
    """``lower <= function(...) <= upper``, row by row (``-inf`` / ``inf``: unbounded).

    Attributes:
        function: A single-output CasADi function.
        lower: ``(m,)`` lower bounds of its output rows.
        upper: ``(m,)`` upper bounds.
    """

    function: Any  # ca.Function
    lower: FloatArray
    upper: FloatArray


@dataclass(frozen=True)
class MPCFunctions:
    """The named functions of one problem; see the module docstring.

    Attributes:
        dynamics: ``(eta, u) -> eta_next``.
        state_cost: ``(eta, eta_r) -> (l, r)``.
        input_cost: ``(u, u_r) -> (l, r)``.
        input_box: ``u -> u`` within the input bounds.
        rate: ``(u, u_prev) -> u - u_prev`` within the rate bounds.
        steering: ``u -> (omega - k v, -omega - k v) <= 0`` (bicycle), else ``None``.
    """

    dynamics: Any  # ca.Function
    state_cost: Any  # ca.Function
    input_cost: Any  # ca.Function
    input_box: Constraint
    rate: Constraint
    steering: Constraint | None


def _tracking_cost(
    name: str, arg: str, size: int, weights: tuple[float, ...], matrix: FloatArray
) -> Any:
    """``(z, z_r) -> (|z - z_r|^2_W, sqrt(w) (z - z_r))`` as a CasADi function."""
    z = ca.SX.sym(arg, size)
    z_ref = ca.SX.sym(f"{arg}_r", size)
    e = z - z_ref
    cost = ca.bilin(ca.DM(matrix), e, e)
    residual = np.sqrt(weights) * e
    return ca.Function(name, [z, z_ref], [cost, residual], [arg, f"{arg}_r"], ["l", "r"])


def build_functions(
    model: Unicycle,
    period: float,
    state_weights: tuple[float, float, float],
    input_weights: tuple[float, float],
    bounds: dict[str, FloatArray],
    steer_slope: float | None,
) -> MPCFunctions:
    """Build the named functions of a problem (see the module docstring).

    Args:
        model: The robot model (its ``casadi_step`` is the dynamics).
        period: Step T [s].
        state_weights: Diagonal of Q [1/m^2, 1/m^2, 1/rad^2].
        input_weights: Diagonal of R [s^2/m^2, s^2/rad^2].
        bounds: ``u_lower``, ``u_upper``, ``du_lower``, ``du_upper`` ``(2,)`` each.
        steer_slope: ``k`` [1/m] of the steering limit, ``None`` without one.
    """
    eta = ca.SX.sym("eta", 3)
    u = ca.SX.sym("u", 2)
    u_prev = ca.SX.sym("u_prev", 2)
    dynamics = ca.Function(
        "dynamics", [eta, u], [model.casadi_step(eta, u, period)], ["eta", "u"], ["eta_next"]
    )
    q = np.diag(np.asarray(state_weights, dtype=float))
    r = np.diag(np.asarray(input_weights, dtype=float))
    state_cost = _tracking_cost("state_cost", "eta", 3, state_weights, q)
    input_cost = _tracking_cost("input_cost", "u", 2, input_weights, r)
    input_box = Constraint(
        ca.Function("input_box", [u], [u], ["u"], ["u_box"]), bounds["u_lower"], bounds["u_upper"]
    )
    rate = Constraint(
        ca.Function("rate", [u, u_prev], [u - u_prev], ["u", "u_prev"], ["du"]),
        bounds["du_lower"],
        bounds["du_upper"],
    )
    steering = None
    if steer_slope is not None:
        k = steer_slope
        v, w = u[0], u[1]
        rows = ca.vertcat(w - k * v, -w - k * v)
        steering = Constraint(
            ca.Function("steering", [u], [rows], ["u"], ["h"]),
            np.full(2, -np.inf),
            np.zeros(2),
        )
    return MPCFunctions(
        dynamics=dynamics,
        state_cost=state_cost,
        input_cost=input_cost,
        input_box=input_box,
        rate=rate,
        steering=steering,
    )
