"""The drive's velocity response: the one model the simulator and the safety layer share.

Each step of ``dt`` seconds the velocity moves towards the commanded one within the
acceleration limits of :class:`~hinav.core.models.RobotLimits`: the speed ``v`` changes by
at most ``max_accel dt`` while it speeds up (the target is farther from zero on the same
side) and by at most ``braking dt`` otherwise; the yaw rate ``omega`` changes by at most
``max_yaw_accel dt``. The result is saturated to the speed and yaw-rate limits (and a
bicycle's steering limit, :meth:`~hinav.core.models.Unicycle.saturate`).
"""

from __future__ import annotations

from collections import deque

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


class Actuation:
    """A drive's dead time and first-order lag on each command (a robot property).

    Real bases do not take a command at once: it reaches the motor controllers a little
    later (``delay`` [s]: bus, driver and control-loop latency), and the velocity loop
    follows it with a time constant (``time_constant`` [s]). Each physics step of ``dt``
    the command sent ``delay`` earlier enters a filter ``u += (c - u) (1 - exp(-dt / tau))``
    whose output the drive follows within its acceleration limits
    (:func:`drive_response`). Both 0 (the default): the command is followed at once, the
    exact kinematic plant. The delay is rounded to whole physics steps.

    Args:
        delay: Dead time [s] (>= 0).
        time_constant: Time constant of the lag [s] (>= 0).
        dt: The physics step [s].
    """

    def __init__(self, delay: float, time_constant: float, dt: float) -> None:
        self.steps = max(round(delay / dt), 0) if dt > 0 else 0
        self.alpha = 1.0 if time_constant <= 0 else 1.0 - float(np.exp(-dt / time_constant))
        self.active = self.steps > 0 or self.alpha < 1.0
        self._queue: deque[FloatArray] = deque()
        self._state = np.zeros(2)

    def reset(self) -> None:
        """Forget the commands in flight (the robot at rest)."""
        self._queue.clear()
        self._state = np.zeros(2)

    def __call__(self, command: FloatArray) -> FloatArray:
        """The target the drive follows this physics step when ``command`` ``(2,)`` is sent."""
        if not self.active:
            return command
        c = np.asarray(command, dtype=float)
        if self.steps > 0:
            self._queue.append(c.copy())
            c = self._queue.popleft() if len(self._queue) > self.steps else np.zeros(2)
        self._state = self._state + (c - self._state) * self.alpha
        return self._state.copy()


__all__ = ["Actuation", "drive_response"]
