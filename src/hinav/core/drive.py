"""The drive's velocity response: the one model the simulator and the safety layer share.

Each step of ``dt`` seconds the velocity moves towards the commanded one within the
acceleration limits of :class:`~hinav.core.models.RobotLimits`: the speed ``v`` changes by
at most ``max_accel dt`` while it speeds up (the target is farther from zero on the same
side) and by at most ``braking dt`` otherwise; the yaw rate ``omega`` changes by at most
``max_yaw_accel dt``. The result is saturated to the speed and yaw-rate limits (and a
bicycle's steering limit, :meth:`~hinav.core.models.Unicycle.saturate`).
"""

from __future__ import annotations

import numpy as np

from hinav._types import FloatArray
from hinav.core.models import Unicycle


def drive_response(
    model: Unicycle, velocity: FloatArray, target: FloatArray, dt: float
) -> FloatArray:
    """The velocity after ``dt`` [s] of the drive following ``target``.

    Args:
        model: The robot model (limits, saturation).
        velocity: ``(..., 2)`` current (v [m/s], omega [rad/s]).
        target: ``(..., 2)`` commanded velocity, broadcastable to ``velocity``.
        dt: Step [s].

    Returns:
        ``(..., 2)`` the velocity after ``dt``.
    """
    lim = model.limits
    vel = np.asarray(velocity, dtype=float)
    tgt = np.asarray(target, dtype=float)
    if vel.shape == (2,) and tgt.shape == (2,):
        return _drive_response_one(model, vel, tgt, dt)
    tgt = np.broadcast_to(tgt, vel.shape)
    v, w = vel[..., 0], vel[..., 1]
    tv = tgt[..., 0]
    speeding_up = (np.abs(tv) > np.abs(v)) & (np.sign(tv) * np.sign(v) >= 0)
    a = np.where(speeding_up, lim.max_accel, lim.braking) * dt
    v_new = v + np.clip(tv - v, -a, a)
    dw = lim.max_yaw_accel * dt
    w_new = w + np.clip(tgt[..., 1] - w, -dw, dw)
    return np.asarray(model.saturate(np.stack([v_new, w_new], axis=-1)), dtype=float)


def _drive_response_one(
    model: Unicycle, velocity: FloatArray, target: FloatArray, dt: float
) -> FloatArray:
    """:func:`drive_response` for one velocity, in plain floats (the simulator's physics
    step); the same operations in the same order, so the same result bit for bit."""
    lim = model.limits
    v, w = float(velocity[0]), float(velocity[1])
    tv, tw = float(target[0]), float(target[1])
    speeding_up = abs(tv) > abs(v) and _sign(tv) * _sign(v) >= 0
    a = (lim.max_accel if speeding_up else lim.braking) * dt
    v_new = v + min(max(tv - v, -a), a)
    dw = lim.max_yaw_accel * dt
    w_new = w + min(max(tw - w, -dw), dw)
    return np.asarray(model.saturate(np.array([v_new, w_new])), dtype=float)


def _sign(x: float) -> float:
    """``np.sign`` of a finite float (0 at 0)."""
    return float((x > 0) - (x < 0))


__all__ = ["drive_response"]
