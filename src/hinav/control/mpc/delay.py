"""Delay compensation: the state the next command will meet (beyond the paper).

A drive with a dead time ``d`` (``robot.actuation.delay``, :class:`hinav.core.drive.Actuation`)
applies the command computed now only ``d`` seconds later; until then it keeps following
the commands already sent. An MPC that solves from the measured state plans its first
input for a moment that has passed by the time the input acts. The classic remedy (a
Smith-predictor-like state prediction) is to solve from the state at ``now + d``,
predicted with the model of the drive under the commands in flight
(:func:`predict_through_delay`): the same dead time, first-order lag and acceleration
limits the simulator applies, from the measured pose and velocity, the lag's state taken
as the measured velocity (exact while the acceleration limits do not bind).

The commands are the tracker's own (what it sent; a safety layer after it may have scaled
them, which this prediction does not see). Without a declared delay nothing changes.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Iterable

import numpy as np

from hinav._types import FloatArray
from hinav.core.drive import drive_response
from hinav.core.models import Unicycle

PREDICTION_STEP = 0.02
"""[s] Longest integration step of the prediction (the simulator's physics step)."""


def predict_through_delay(
    model: Unicycle,
    pose: FloatArray,
    velocity: FloatArray,
    sent: Iterable[tuple[float, FloatArray]],
    now: float,
    delay: float,
    time_constant: float,
) -> tuple[FloatArray, FloatArray]:
    """The pose and velocity at ``now + delay`` under the commands already sent.

    At time ``t`` in ``[now, now + delay)`` the drive's lag follows the command sent last
    at or before ``t - delay`` (none: zero, as a drive that has received nothing); the
    velocity follows the lag's output within the acceleration limits
    (:func:`~hinav.core.drive.drive_response`) and the pose the model's exact arc.

    Args:
        model: The robot model.
        pose: ``(3,)`` measured pose (x [m], y [m], yaw [rad]).
        velocity: ``(2,)`` measured (v [m/s], omega [rad/s]), also the lag's state.
        sent: ``(time [s], command (2,) [m/s, rad/s])`` of the commands sent, oldest first.
        now: Time of the measurement [s].
        delay: Dead time [s]; <= 0 returns the measurement.
        time_constant: Time constant of the lag [s]; 0: none.

    Returns:
        ``(3,)`` pose and ``(2,)`` velocity at ``now + delay``.
    """
    x = np.asarray(pose, dtype=float).reshape(3).copy()
    vel = np.asarray(velocity, dtype=float).reshape(2).copy()
    if not delay > 0:
        return x, vel
    n = max(math.ceil(delay / PREDICTION_STEP - 1e-9), 1)
    h = delay / n
    alpha = 1.0 if time_constant <= 0 else 1.0 - math.exp(-h / time_constant)
    history = list(sent)
    lag = vel.copy()
    for j in range(n):
        t_sent = now + j * h - delay + 1e-9
        command = np.zeros(2)
        for t, c in history:  # the last one sent by t_sent
            if t <= t_sent:
                command = np.asarray(c, dtype=float)
            else:
                break
        lag = lag + (command - lag) * alpha
        vel = drive_response(model, vel, lag, h)
        x = np.asarray(model.step(x, vel, h), dtype=float)
    return x, vel


class CommandHistory:
    """The commands a tracker sent over the last ``span`` seconds (for the prediction).

    Args:
        span: How long to keep a command [s] (at least the delay plus one period).
    """

    def __init__(self, span: float) -> None:
        self.span = float(span)
        self._items: deque[tuple[float, FloatArray]] = deque()

    def reset(self) -> None:
        """Forget every command."""
        self._items.clear()

    def add(self, time: float, command: FloatArray) -> None:
        """Record ``command`` ``(2,)`` sent at ``time`` [s]; drop the ones older than span."""
        self._items.append((float(time), np.asarray(command, dtype=float).copy()))
        while self._items and self._items[0][0] < time - self.span - 1e-9:
            self._items.popleft()

    def items(self) -> list[tuple[float, FloatArray]]:
        """``(time, command)`` pairs, oldest first."""
        return list(self._items)


__all__ = ["PREDICTION_STEP", "CommandHistory", "predict_through_delay"]
