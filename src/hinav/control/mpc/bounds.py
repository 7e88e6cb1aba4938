"""The MPC's input-bound check in plain floats (SPEC section 3.1, eqs. 20-21).

:meth:`MPCProblem.violation <hinav.control.mpc.problem.MPCProblem.violation>` for a short
input sequence, without numpy's per-call overhead: the same value, since each term is one
subtraction or product and the maximum does not depend on the order.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence


def bound_violation(
    rows: Sequence[Sequence[float]],
    prev: tuple[float, float],
    scalars: Mapping[str, float],
    steer_slope: float | None,
) -> float:
    """Largest violation of the input box, rate box and steering limit by finite ``rows``.

    Args:
        rows: ``(N, 2)`` inputs (v [m/s], omega [rad/s]).
        prev: The (feasible) input before the first row [m/s, rad/s].
        scalars: The problem's bounds: ``v_lo``, ``v_hi`` [m/s], ``w_max`` [rad/s], ``dv_lo``,
            ``dv_hi`` [m/s per step], ``dw`` [rad/s per step].
        steer_slope: ``k`` [1/m] of the steering limit ``|omega| <= k v``, or ``None``.

    Returns:
        The largest violation [m/s or rad/s], 0 when feasible.
    """
    v_lo, v_hi, w_max = scalars["v_lo"], scalars["v_hi"], scalars["w_max"]
    dv_lo, dv_hi, dw = scalars["dv_lo"], scalars["dv_hi"], scalars["dw"]
    worst = 0.0
    pv, pw = prev
    for v, w in rows:
        dv, dwi = v - pv, w - pw
        worst = max(
            worst, v_lo - v, v - v_hi, -w_max - w, w - w_max, dv_lo - dv, dv - dv_hi, -dw - dwi
        )
        worst = max(worst, dwi - dw)
        if steer_slope is not None:
            worst = max(worst, abs(w) - steer_slope * v)
        pv, pw = v, w
    return float(worst)
