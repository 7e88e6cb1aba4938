"""Terminal cost of the horizon-invariant MPC: the LQR value of the tracking error.

Beyond the paper (SPEC section 3.1 has no terminal cost). Eq. 19 sums the state cost over
Np stages and stops: a short horizon sees only a little of what its inputs cause, so the
optimum, and with it the balance between tracking (Q) and effort (R), moves when Np
moves. The remedy is the classic one: charge the last predicted state with an estimate of
the cost the infinite horizon would still add after stage Np, the value function of the
LQR problem of the linearised error dynamics. Then a longer horizon changes the
prediction (it sees further along a bending path and through the input bounds), not the
trade-off; on a problem where the linearisation holds, every Np gives the same optimum.

**Error dynamics.** With the reference pose moving at ``(v_r, omega_r)`` and the error in
the reference's frame, ``e = (e_s, e_l, e_yaw)`` (along-track [m], lateral [m], heading
[rad]), and the input deviation ``du = (v - v_r, omega - omega_r)``, linearised at
``e = 0``::

    d/dt e_s   =  omega_r e_l + dv
    d/dt e_l   = -omega_r e_s + v_r e_yaw
    d/dt e_yaw =  domega

discretised exactly over the period T for inputs held over a step (zero-order hold,
:func:`error_dynamics`). The stage cost is the MPC's own, ``|e|^2_Q + |du|^2_R`` per step,
so the discrete algebraic Riccati equation (DARE) gives ``P`` with ``e' P e`` the
infinite-horizon cost from a stage *including* that stage's state cost. The MPC already
charges ``|e_Np|^2_Q`` at stage Np, so the terminal term is ``e_Np' (P - Q) e_Np`` (``P - Q``
is positive semi-definite). In the world frame the error is ``G e`` with ``G =
blkdiag(Rot(yaw_r), 1)``, so the world-frame weight is ``G (P - Q_path) G'``; the backends
take it as a factor ``M`` with ``|M e|^2 = e' (P - Q) e`` (a least-squares residual, which
keeps the Gauss-Newton Hessian exact).

``v_r`` is floored at ``speed_floor`` (at rest the lateral error is not controllable and
the DARE has no stabilising solution). The Riccati solutions are cached on ``(v_r,
omega_r)`` rounded to 0.01 m/s and 0.01 rad/s, so a cycle costs a dictionary look-up and a
3 x 3 rotation once the speeds it meets have been seen; a new pair costs one
:func:`solve_dare` (structured doubling, a few 3 x 3 solves).
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
import scipy.linalg as sla

from hinav._types import FloatArray

SPEED_FLOOR = 0.05
"""[m/s] Smallest reference speed the error dynamics are linearised at."""
_SPEED_ROUND = 2  # decimals of v_r [m/s] and omega_r [rad/s] in the cache key


def error_dynamics(
    v_ref: float, yaw_rate_ref: float, period: float
) -> tuple[FloatArray, FloatArray]:
    """Discrete error dynamics ``e+ = A e + B du`` in the reference frame (module docstring).

    Args:
        v_ref: Reference speed v_r [m/s].
        yaw_rate_ref: Reference yaw rate omega_r [rad/s].
        period: Step T [s].

    Returns:
        ``A`` ``(3, 3)`` and ``B`` ``(3, 2)``: the exact zero-order-hold discretisation.
    """
    a = np.array(
        [[0.0, yaw_rate_ref, 0.0], [-yaw_rate_ref, 0.0, v_ref], [0.0, 0.0, 0.0]], dtype=float
    )
    b = np.array([[1.0, 0.0], [0.0, 0.0], [0.0, 1.0]])
    block = np.zeros((5, 5))
    block[:3, :3] = a
    block[:3, 3:] = b
    phi = _expm_small(block * float(period))
    return phi[:3, :3], phi[:3, 3:]


def _expm_small(m: FloatArray, terms: int = 16) -> FloatArray:
    """``exp(m)`` by its Taylor series, for ``|m| < 1`` (here ``T max(v, omega, 1)``, a
    tenth): 16 terms are exact to round-off, and much cheaper than a general expm."""
    if not np.max(np.abs(m)) < 1.0:
        return np.asarray(sla.expm(m), dtype=float)
    eye = np.eye(len(m))
    out = eye.copy()
    for k in range(terms, 0, -1):  # Horner: I + m/1 (I + m/2 (I + ...))
        out = eye + (m @ out) / k
    return out


def riccati_value(
    v_ref: float,
    yaw_rate_ref: float,
    period: float,
    state_weights: tuple[float, float, float],
    input_weights: tuple[float, float],
) -> FloatArray:
    """``P`` ``(3, 3)`` of the DARE for the error dynamics, in the reference frame.

    Args:
        v_ref: Reference speed [m/s] (floored at :data:`SPEED_FLOOR`).
        yaw_rate_ref: Reference yaw rate [rad/s].
        period: Step T [s].
        state_weights: Diagonal of Q on (along-track, lateral, heading) [1/m^2, 1/m^2,
            1/rad^2] (the MPC's Q on (x, y, yaw); with equal x and y weights Q is the same
            in every frame).
        input_weights: Diagonal of R on (v, omega) [s^2/m^2, s^2/rad^2].

    Returns:
        ``P`` [same units as Q]: ``e' P e`` is the infinite-horizon cost from a stage.
    """
    key = _key(v_ref, yaw_rate_ref, period, state_weights, input_weights)
    return np.array(_riccati_cached(*key)[0], dtype=float)


def _key(
    v_ref: float,
    yaw_rate_ref: float,
    period: float,
    state_weights: tuple[float, ...],
    input_weights: tuple[float, ...],
) -> tuple[float, float, float, tuple[float, ...], tuple[float, ...]]:
    """The cache key: speeds rounded (module docstring), the weights as float tuples."""
    return (
        round(max(float(v_ref), SPEED_FLOOR), _SPEED_ROUND),
        round(float(yaw_rate_ref), _SPEED_ROUND),
        float(period),
        tuple(float(w) for w in state_weights),
        tuple(float(w) for w in input_weights),
    )


@lru_cache(maxsize=8192)
def _riccati_cached(
    v_ref: float,
    yaw_rate_ref: float,
    period: float,
    state_weights: tuple[float, ...],
    input_weights: tuple[float, ...],
) -> tuple[FloatArray, FloatArray]:
    """``P`` and the factor ``M_path`` of ``P - Q`` (both read-only)."""
    a, b = error_dynamics(v_ref, yaw_rate_ref, period)
    q = np.diag(state_weights)
    p = solve_dare(a, b, q, np.diag(input_weights))
    lam, vec = np.linalg.eigh(p - q)
    factor = np.sqrt(np.maximum(lam, 0.0))[:, None] * vec.T
    p.setflags(write=False)
    factor.setflags(write=False)
    return p, factor


def solve_dare(
    a: FloatArray, b: FloatArray, q: FloatArray, r: FloatArray, tol: float = 1e-12
) -> FloatArray:
    """The stabilising solution ``P`` of ``P = Q + A'PA - A'PB (R + B'PB)^-1 B'PA``.

    The structured doubling algorithm (Chu, Fan, Lin, Wang 2004), which converges
    quadratically: ``G = B R^-1 B'``, ``H = Q``, then ``W = I + G H``, ``A <- A W^-1 A``,
    ``G <- G + A W^-1 G A'``, ``H <- H + A' H W^-1 A`` until ``H`` settles (``H -> P``); a
    few 3 x 3 solves where scipy's generalised-eigenvalue solver takes milliseconds.

    Args:
        a: ``(n, n)`` state matrix.
        b: ``(n, m)`` input matrix.
        q: ``(n, n)`` state weight, positive semi-definite.
        r: ``(m, m)`` input weight, positive definite.
        tol: Relative change of ``H`` at which to stop [-].

    Returns:
        ``(n, n)`` symmetric ``P``.
    """
    a_k = np.array(a, dtype=float)
    g = b @ np.linalg.solve(r, b.T)
    h = np.array(q, dtype=float)
    eye = np.eye(len(a_k))
    for _ in range(64):
        w = eye + g @ h
        wa = np.linalg.solve(w, a_k)  # W^-1 A
        wg = np.linalg.solve(w, g)  # W^-1 G
        h_next = h + a_k.T @ h @ wa
        g = g + a_k @ wg @ a_k.T
        a_k = a_k @ wa
        done = np.max(np.abs(h_next - h)) <= tol * max(np.max(np.abs(h_next)), 1.0)
        h = h_next
        if done:
            break
    return np.asarray(0.5 * (h + h.T), dtype=float)


def terminal_factor(
    yaw_ref: float,
    v_ref: float,
    yaw_rate_ref: float,
    period: float,
    state_weights: tuple[float, float, float],
    input_weights: tuple[float, float],
) -> FloatArray:
    """``M`` ``(3, 3)`` with ``|M e|^2 = e' (P - Q) e`` for the world-frame error ``e``.

    Args:
        yaw_ref: Heading of the last reference state [rad].
        v_ref: Reference speed at the last stage [m/s].
        yaw_rate_ref: Reference yaw rate at the last stage [rad/s].
        period: Step T [s].
        state_weights: Diagonal of Q on (x, y, yaw) [1/m^2, 1/m^2, 1/rad^2]; x and y must be
            equal (Q rotation-invariant), else the along-track and lateral weights would
            depend on the heading.
        input_weights: Diagonal of R [s^2/m^2, s^2/rad^2].

    Returns:
        ``M`` [sqrt of Q's units]: the terminal residual is ``M (eta_Np - eta_r,Np)``.
    """
    if not math.isclose(state_weights[0], state_weights[1]):
        raise ValueError("a Riccati terminal cost needs equal x and y state weights")
    factor = _riccati_cached(*_key(v_ref, yaw_rate_ref, period, state_weights, input_weights))[1]
    c, s = math.cos(yaw_ref), math.sin(yaw_ref)
    # |M_path G' e|^2 = e' G (P - Q) G' e with G = blkdiag(Rot(yaw_ref), 1)
    g_t = np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])
    return np.asarray(factor @ g_t, dtype=float)


__all__ = ["SPEED_FLOOR", "error_dynamics", "riccati_value", "solve_dare", "terminal_factor"]
