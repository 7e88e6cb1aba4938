"""The paper's PID baseline tracker (Sec. 4.2: P = 1, I = 0.001, D = 20).

The paper gives the gains but not the error the PID acts on. We read it as a steering PID
on the signed **lateral (cross-track) error** ``e`` [m] of the robot from the path it tracks
(positive when the robot is left of the path), in the discrete positional form with
per-sample gains, at the control period T:

    omega_k = -( P e_k + I sum_{j<=k} e_j + D (e_k - e_{k-1}) )

so the integral is a running sum of samples and the derivative the change since the last
cycle (with D = 20 and T = 0.1 s, ``D (e_k - e_{k-1}) = 20 T de/dt = 2 de/dt``, and
``de/dt = v sin(heading error)``, so the D term is what steers the heading). The speed is
the desired speed slowed for curvature and for stopping at the goal. ``error: heading``
selects a PID on the heading error to a look-ahead point instead, and
``derivative: per_second`` divides the difference by T; both are kept for ablations.
"""

from __future__ import annotations

from typing import Any, Literal

import numpy as np
from pydantic import Field

from hinav.config import Config, Float, NonNegFloat, PosFloat, validate
from hinav.control.reference import curvature_speed_limit, stopping_speed
from hinav.core.geometry import wrap_angle
from hinav.core.models import Unicycle
from hinav.core.observation import Observation
from hinav.core.path import ProjectionTracker
from hinav.interfaces.registry import CONTROLLERS
from hinav.interfaces.types import Reference, StackContext, TrackerOutput


class PIDConfig(Config):
    """Parameters of the PID tracker."""

    kp: Float = Field(1.0, description="Proportional gain P [rad/s per m] (paper: 1).")
    ki: Float = Field(0.001, description="Integral gain I per sample (paper: 0.001).")
    kd: Float = Field(20.0, description="Derivative gain D per sample (paper: 20).")
    error: Literal["lateral", "heading"] = Field(
        "lateral", description="Error the PID acts on: lateral offset [m] or heading [rad]."
    )
    derivative: Literal["per_sample", "per_second"] = Field(
        "per_sample", description="D multiplies e_k - e_{k-1} (per_sample) or its rate."
    )
    lookahead: PosFloat = Field(
        0.5, description="Look-ahead distance for the heading error [m] (heading mode)."
    )
    integral_limit: PosFloat = Field(50.0, description="Clamp of the error sum (anti-windup).")
    max_lateral_accel: PosFloat = Field(0.5, description="Speed-profile limit [m/s^2].")
    min_speed: NonNegFloat = Field(0.05, description="Speed floor while driving [m/s].")


class PIDTracker:
    """Steering PID plus a speed profile; see the module docstring."""

    name = "pid"

    def __init__(self, config: PIDConfig, model: Unicycle, period: float) -> None:
        self.config = config
        self.model = model
        self.period = period
        self._proj = ProjectionTracker()
        self.reset()

    def reset(self) -> None:
        self._sum = 0.0
        self._prev: float | None = None
        self._version = -1
        self._proj.reset()

    def track(self, obs: Observation, ref: Reference) -> TrackerOutput:
        cfg = self.config
        if ref.version != self._version:
            # a new reference path: the error history belongs to the old one
            self._sum, self._prev, self._version = 0.0, None, ref.version
        proj = self._proj.project(ref.path, obs.pose, ref.version, ref.s_hint)
        if cfg.error == "lateral":
            e = proj.lateral
        else:
            target = ref.path.point_at(proj.s + cfg.lookahead)
            bearing = np.arctan2(target[1] - obs.pose[1], target[0] - obs.pose[0])
            e = -float(wrap_angle(bearing - obs.pose[2]))  # positive: target is to the right
        self._sum = float(np.clip(self._sum + e, -cfg.integral_limit, cfg.integral_limit))
        diff = 0.0 if self._prev is None else e - self._prev
        if cfg.derivative == "per_second":
            diff /= self.period
        self._prev = e
        omega = -(cfg.kp * e + cfg.ki * self._sum + cfg.kd * diff)

        lim = self.model.limits
        kappa = float(ref.path.curvature_at(proj.s))
        v = float(curvature_speed_limit(kappa, ref.speed, lim.max_yaw_rate, cfg.max_lateral_accel))
        if ref.stop_at_end:
            remaining = ref.path.length - proj.s
            v = min(v, float(stopping_speed(remaining, lim.braking)))
            if remaining > 0.05 and ref.speed > 0:
                v = max(v, cfg.min_speed)
        if ref.speed <= 0.0:
            # told to stop: stop turning too (the drive ramps down within its limits)
            v, omega = 0.0, 0.0
        cmd = self.model.saturate(np.array([v, omega]))
        return TrackerOutput(
            command=cmd,
            info={"error": float(e), "s": proj.s, "lateral": proj.lateral},
        )


@CONTROLLERS.register(
    "pid",
    help="The paper's PID baseline (P=1, I=0.001, D=20) on lateral error",
    config=PIDConfig,
)
def make_pid(params: dict[str, Any], context: StackContext) -> PIDTracker:
    config = validate(PIDConfig, params, prefix="controller")
    return PIDTracker(config, context.robot.model, context.control_period)
