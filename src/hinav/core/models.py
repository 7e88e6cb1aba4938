"""Robot motion models (SPEC section 4, paper eq. 8) and footprints.

Both models take the state ``eta = (x, y, yaw)`` [m, m, rad] and the input
``u = (v, omega)`` [m/s, rad/s]:

    x' = v cos(yaw),  y' = v sin(yaw),  yaw' = omega.

The bicycle (Ackermann) model is the paper's robot: ``omega = v tan(delta_f) / L`` with
``|delta_f| <= max_steer``, so ``|omega| <= |v| tan(max_steer) / L``. With ``u = (v, omega)``
its kinematics are the unicycle's; only the admissible inputs differ.

Integration is *exact* for an input held constant over the step (the robot drives an arc):

    x+ = x + v dt sinc(omega dt / 2) cos(yaw + omega dt / 2)
    y+ = y + v dt sinc(omega dt / 2) sin(yaw + omega dt / 2)
    yaw+ = yaw + omega dt

with ``sinc(a) = sin(a) / a`` (1 at a = 0, a Taylor series near 0). The same formula is
used by the numpy batch step and by the CasADi symbolic twin, so the two agree to round-off
and the MPC predicts exactly what the simulator does.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any, Protocol, runtime_checkable

import numpy as np
from pydantic import Field, ValidationInfo, field_validator

from hinav._types import FloatArray
from hinav.config import Config, PosFloat
from hinav.core.geometry import is_convex, segments_self_intersect, signed_area, to_world

_SINC_SWITCH = 1e-4  # below this |a| [rad] sinc uses its Taylor series


def _sinc_np(a: FloatArray) -> FloatArray:
    small = np.abs(a) < _SINC_SWITCH
    safe = np.where(small, 1.0, a)
    a2 = a * a
    return np.where(small, 1.0 - a2 / 6.0 + a2 * a2 / 120.0, np.sin(safe) / safe)


def _step_one(s: FloatArray, u: FloatArray, dt: float) -> FloatArray:
    """:meth:`Unicycle.step` for one state, in scalar maths (the simulator's hot path)."""
    v, w = float(u[0]), float(u[1])
    half = 0.5 * w * dt
    if abs(half) < _SINC_SWITCH:
        a2 = half * half
        sinc = 1.0 - a2 / 6.0 + a2 * a2 / 120.0
    else:
        sinc = math.sin(half) / half
    chord = v * dt * sinc
    mid = float(s[2]) + half
    return np.array([s[0] + chord * math.cos(mid), s[1] + chord * math.sin(mid), s[2] + w * dt])


def _sinc_ca(a: Any) -> Any:
    import casadi as ca

    small = ca.fabs(a) < _SINC_SWITCH
    safe = ca.if_else(small, 1.0, a)
    a2 = a * a
    return ca.if_else(small, 1.0 - a2 / 6.0 + a2 * a2 / 120.0, ca.sin(safe) / safe)


MIN_LIMIT = 1e-3
"""Smallest positive speed, yaw-rate and acceleration limit [m/s, rad/s, m/s^2, rad/s^2]."""


class RobotLimits(Config):
    """Velocity and acceleration limits of a robot (SPEC section 1 and Table 1)."""

    max_speed: PosFloat = Field(0.3, description="Maximum forward speed [m/s].")
    min_speed: float = Field(
        0.0,
        le=0.0,
        allow_inf_nan=False,
        strict=True,
        description="Minimum speed [m/s]; 0 forbids reversing, negative allows it.",
    )
    max_yaw_rate: PosFloat = Field(1.0, description="Maximum |yaw rate| [rad/s].")
    max_accel: PosFloat = Field(0.5, description="Maximum linear acceleration [m/s^2].")
    max_decel: PosFloat | None = Field(
        None, description="Maximum braking deceleration [m/s^2]; defaults to max_accel."
    )
    max_yaw_accel: PosFloat = Field(2.0, description="Maximum |yaw acceleration| [rad/s^2].")

    @field_validator("max_speed", "max_yaw_rate", "max_accel", "max_decel", "max_yaw_accel")
    @classmethod
    def _not_vanishing(cls, value: float | None, info: ValidationInfo) -> float | None:
        # a limit of a denormal size makes stopping times and horizons overflow to inf
        if value is not None and value < MIN_LIMIT:
            raise ValueError(f"must be at least {MIN_LIMIT:g} (SI units), got {value!r}")
        return value

    @property
    def braking(self) -> float:
        """Braking deceleration used for stopping distances [m/s^2]."""
        return float(self.max_decel if self.max_decel is not None else self.max_accel)


@runtime_checkable
class MotionModel(Protocol):
    """A kinematic model with input ``(v, omega)``; see the module docstring."""

    name: str
    limits: RobotLimits

    def step(self, state: FloatArray, control: FloatArray, dt: float) -> FloatArray: ...

    def rollout(self, state: FloatArray, controls: FloatArray, dt: float) -> FloatArray: ...

    def casadi_step(self, state: Any, control: Any, dt: Any) -> Any: ...

    def yaw_rate_limit(self, v: FloatArray) -> FloatArray: ...

    def saturate(self, control: FloatArray) -> FloatArray: ...


@dataclass(frozen=True, kw_only=True)
class Unicycle:
    """Differential-drive robot: ``u = (v, omega)`` within :class:`RobotLimits`.

    Attributes:
        limits: Speed and acceleration limits.
    """

    limits: RobotLimits = field(default_factory=RobotLimits)
    name: str = "unicycle"

    def step(self, state: FloatArray, control: FloatArray, dt: float) -> FloatArray:
        """Advance states by one step of exact-arc integration.

        Args:
            state: ``(..., 3)`` poses (x [m], y [m], yaw [rad]).
            control: ``(..., 2)`` inputs (v [m/s], omega [rad/s]), broadcastable to ``state``.
            dt: Step [s].

        Returns:
            ``(..., 3)`` poses after ``dt``; yaw is not wrapped.
        """
        s = np.asarray(state, dtype=float)
        u = np.asarray(control, dtype=float)
        if s.shape == (3,) and u.shape == (2,):
            return _step_one(s, u, dt)
        v, w = u[..., 0], u[..., 1]
        half = 0.5 * w * dt
        chord = v * dt * _sinc_np(half)
        mid = s[..., 2] + half
        return np.stack(
            [s[..., 0] + chord * np.cos(mid), s[..., 1] + chord * np.sin(mid), s[..., 2] + w * dt],
            axis=-1,
        )

    def rollout(self, state: FloatArray, controls: FloatArray, dt: float) -> FloatArray:
        """Roll out input sequences from a state.

        Args:
            state: ``(3,)`` or ``(K, 3)`` start poses.
            controls: ``(K, T, 2)`` inputs [m/s, rad/s].
            dt: Step [s].

        Returns:
            ``(K, T + 1, 3)`` poses; index 0 is the start.
        """
        u = np.asarray(controls, dtype=float)
        k, t = u.shape[0], u.shape[1]
        start = np.broadcast_to(np.asarray(state, dtype=float), (k, 3))
        half = 0.5 * u[..., 1] * dt  # (K, T)
        yaw = start[:, 2:3] + np.concatenate(
            [np.zeros((k, 1)), np.cumsum(u[..., 1] * dt, axis=1)], axis=1
        )  # (K, T+1)
        chord = u[..., 0] * dt * _sinc_np(half)
        mid = yaw[:, :-1] + half
        dx = np.cumsum(chord * np.cos(mid), axis=1)
        dy = np.cumsum(chord * np.sin(mid), axis=1)
        out = np.empty((k, t + 1, 3))
        out[:, 0, :2] = start[:, :2]
        out[:, 1:, 0] = start[:, 0:1] + dx
        out[:, 1:, 1] = start[:, 1:2] + dy
        out[..., 2] = yaw
        return out

    def rollout_constant(
        self, state: FloatArray, controls: FloatArray, dt: float, steps: int
    ) -> FloatArray:
        """Roll out inputs held constant, in closed form (the DWA's candidates).

        Equals :meth:`rollout` with each input repeated ``steps`` times (to round-off): a
        constant input drives an exact arc, so the pose at ``t`` is computed directly.

        Args:
            state: ``(3,)`` start pose.
            controls: ``(K, 2)`` inputs [m/s, rad/s].
            dt: Step [s].
            steps: Number of steps ``T``.

        Returns:
            ``(K, T + 1, 3)`` poses.
        """
        s0 = np.asarray(state, dtype=float)
        u = np.asarray(controls, dtype=float)
        k = len(u)
        t = dt * np.arange(steps + 1)
        v = u[:, 0:1]
        w = u[:, 1:2]
        yaw = s0[2] + w * t  # (K, T+1)
        # cos/sin of the heading by repeated rotation (one complex product per step instead
        # of two transcendental calls per element; the round-off grows like T * eps)
        rot = np.empty((k, steps + 1), dtype=complex)
        rot[:, 0] = np.exp(1j * s0[2])
        rot[:, 1:] = np.exp(1j * u[:, 1] * dt)[:, None]
        np.cumprod(rot, axis=1, out=rot)
        straight = np.abs(u[:, 1]) < 1e-6
        radius = v / np.where(straight[:, None], 1.0, w)
        out = np.empty((k, steps + 1, 3))
        out[..., 0] = s0[0] + radius * (rot.imag - np.sin(s0[2]))
        out[..., 1] = s0[1] - radius * (rot.real - np.cos(s0[2]))
        out[..., 2] = yaw
        if np.any(straight):
            # (nearly) straight lines: the chord formula, exact to O(v t (w t)^2)
            mid = s0[2] + 0.5 * (w[straight] * t)
            dist = v[straight] * t
            out[straight, :, 0] = s0[0] + dist * np.cos(mid)
            out[straight, :, 1] = s0[1] + dist * np.sin(mid)
        return out

    def casadi_step(self, state: Any, control: Any, dt: Any) -> Any:
        """The symbolic twin of :meth:`step` for CasADi (``state`` 3x1, ``control`` 2x1)."""
        import casadi as ca

        v, w = control[0], control[1]
        half = 0.5 * w * dt
        chord = v * dt * _sinc_ca(half)
        mid = state[2] + half
        return ca.vertcat(
            state[0] + chord * ca.cos(mid), state[1] + chord * ca.sin(mid), state[2] + w * dt
        )

    def yaw_rate_limit(self, v: FloatArray) -> FloatArray:
        """Largest admissible |omega| [rad/s] at speeds ``v`` [m/s] (any shape)."""
        return np.full_like(np.asarray(v, dtype=float), self.limits.max_yaw_rate)

    def saturate(self, control: FloatArray) -> FloatArray:
        """Clip inputs ``(..., 2)`` to the speed and yaw-rate limits (not the accelerations)."""
        u = np.asarray(control, dtype=float)
        if u.shape == (2,):
            v1 = min(max(float(u[0]), self.limits.min_speed), self.limits.max_speed)
            w1 = float(self.yaw_rate_limit(np.asarray(v1)))
            return np.array([v1, min(max(float(u[1]), -w1), w1)])
        v = np.clip(u[..., 0], self.limits.min_speed, self.limits.max_speed)
        w_max = self.yaw_rate_limit(v)
        return np.stack([v, np.clip(u[..., 1], -w_max, w_max)], axis=-1)


@dataclass(frozen=True, kw_only=True)
class Bicycle(Unicycle):
    """Kinematic bicycle (Ackermann) robot, the paper's platform (eq. 8).

    Attributes:
        wheelbase: Distance between the axles, ``L_f + L_r`` [m].
        max_steer: Maximum front steering angle [rad].
    """

    wheelbase: float = 0.3
    max_steer: float = 0.6
    name: str = "bicycle"

    def __post_init__(self) -> None:
        if not self.wheelbase > 0:
            raise ValueError("wheelbase must be > 0 [m]")
        if not 0 < self.max_steer < np.pi / 2:
            raise ValueError("max_steer must be in (0, pi/2) [rad]")

    def yaw_rate_limit(self, v: FloatArray) -> FloatArray:
        """``min(max_yaw_rate, |v| tan(max_steer) / L)`` [rad/s] at speeds ``v`` [m/s]."""
        steer = np.abs(np.asarray(v, dtype=float)) * np.tan(self.max_steer) / self.wheelbase
        return np.asarray(np.minimum(self.limits.max_yaw_rate, steer), dtype=float)

    def steering_angle(self, control: FloatArray) -> FloatArray:
        """Front steering angle [rad] that realises ``(v, omega)``; 0 at standstill."""
        u = np.asarray(control, dtype=float)
        v = u[..., 0]
        safe = np.where(np.abs(v) < 1e-9, 1.0, v)
        return np.where(np.abs(v) < 1e-9, 0.0, np.arctan(u[..., 1] * self.wheelbase / safe))


# --------------------------------------------------------------------------- footprints


def covering_reach(offsets: FloatArray, radius: float) -> float:
    """How far [m] covering circles (``offsets`` ``(n, 2)`` [m] in the body frame, each of
    ``radius`` [m], see :meth:`Footprint.covering_circles`) reach from the body origin:
    the largest offset plus the radius. At least :attr:`Footprint.circumscribed_radius`
    (the circles cover more than the outline)."""
    return float(np.max(np.hypot(*np.asarray(offsets, dtype=float).T))) + radius


@dataclass(frozen=True)
class Footprint:
    """A robot's outline in its body frame (x forward, y left), as a circle or a polygon.

    Attributes:
        radius: Circle radius [m], or ``None`` for a polygon.
        polygon: ``(M, 2)`` counter-clockwise vertices [m], or ``None`` for a circle.
    """

    radius: float | None = None
    polygon: FloatArray | None = None

    def __post_init__(self) -> None:
        if (self.radius is None) == (self.polygon is None):
            raise ValueError("a footprint is either a circle (radius) or a polygon")
        if self.radius is not None and not self.radius > 0:
            raise ValueError("footprint radius must be > 0 [m]")
        if self.polygon is not None:
            poly = np.asarray(self.polygon, dtype=float)
            if poly.ndim != 2 or poly.shape[1] != 2 or len(poly) < 3:
                raise ValueError("footprint polygon needs at least 3 [x, y] points")
            if not np.all(np.isfinite(poly)):
                raise ValueError("footprint polygon has non-finite points")
            if abs(signed_area(poly)) < 1e-9 or segments_self_intersect(poly):
                raise ValueError("footprint polygon must be simple with non-zero area")
            if signed_area(poly) < 0:
                poly = poly[::-1]
            object.__setattr__(self, "polygon", np.ascontiguousarray(poly))

    @classmethod
    def circle(cls, radius: float) -> Footprint:
        return cls(radius=float(radius))

    @classmethod
    def rectangle(cls, length: float, width: float) -> Footprint:
        """A rectangle centred on the body origin, ``length`` along x [m], ``width`` [m]."""
        hx, hy = 0.5 * length, 0.5 * width
        return cls(polygon=np.array([[hx, hy], [-hx, hy], [-hx, -hy], [hx, -hy]])[::-1])

    @property
    def is_circle(self) -> bool:
        return self.radius is not None

    @cached_property
    def circumscribed_radius(self) -> float:
        """Largest distance [m] from the body origin to the outline."""
        if self.radius is not None:
            return self.radius
        assert self.polygon is not None
        return float(np.max(np.linalg.norm(self.polygon, axis=1)))

    @property
    def inscribed_radius(self) -> float:
        """Distance [m] from the body origin to the nearest point of the outline."""
        if self.radius is not None:
            return self.radius
        from hinav.core.geometry import polygon_distance

        assert self.polygon is not None
        return float(abs(polygon_distance(np.zeros(2), self.polygon)))

    def outline(self, pose: FloatArray, samples: int = 32) -> FloatArray:
        """World-frame outline ``(M, 2)`` [m] at ``pose``; a circle is sampled."""
        if self.radius is not None:
            a = np.linspace(0.0, 2 * np.pi, samples, endpoint=False)
            pts = self.radius * np.stack([np.cos(a), np.sin(a)], axis=1)
        else:
            assert self.polygon is not None
            pts = self.polygon
        return to_world(pts, pose)

    def covering_circles(self, max_circles: int = 5) -> tuple[FloatArray, float]:
        """Circles that cover the footprint, for fast clearance checks in planners.

        A circle covers itself. A polygon is covered by circles centred on its long axis:
        ``n`` centres spaced evenly and a radius large enough that every vertex and every
        point of the outline is inside one of them. Planners use these circles; the
        simulator checks collisions against the exact polygon.

        Returns:
            ``(offsets (n, 2) [m], radius [m])`` in the body frame.
        """
        if self.radius is not None:
            return np.zeros((1, 2)), self.radius
        assert self.polygon is not None
        poly = self.polygon
        xmin, ymin = poly.min(axis=0)
        xmax, ymax = poly.max(axis=0)
        length, width = xmax - xmin, ymax - ymin
        along_x = length >= width
        span, cross = (length, width) if along_x else (width, length)
        n = int(min(max_circles, max(1, np.ceil(span / max(cross, 1e-9)))))
        lo, _hi = (xmin, xmax) if along_x else (ymin, ymax)
        seg = span / n
        centres_1d = lo + seg * (np.arange(n) + 0.5)
        mid_other = 0.5 * ((ymin + ymax) if along_x else (xmin + xmax))
        if along_x:
            offsets = np.stack([centres_1d, np.full(n, mid_other)], axis=1)
        else:
            offsets = np.stack([np.full(n, mid_other), centres_1d], axis=1)
        # Radius: cover the polygon's bounding slab of each circle's segment (exact for boxes,
        # conservative for other polygons).
        radius = float(np.hypot(0.5 * seg, 0.5 * cross))
        # make sure every vertex is covered (non-rectangular polygons)
        d = np.linalg.norm(poly[:, None, :] - offsets[None, :, :], axis=2).min(axis=1)
        radius = max(radius, float(d.max()))
        return offsets, radius

    @property
    def convex(self) -> bool:
        return self.polygon is None or is_convex(self.polygon)


@dataclass(frozen=True, kw_only=True)
class Robot:
    """A robot: its motion model (with limits) and its footprint.

    Attributes:
        model: The kinematic model, :class:`Unicycle` or :class:`Bicycle`.
        footprint: Outline used for collisions and clearance.
        safety_margin: Extra distance [m] the planners keep from obstacles on top of the
            footprint (the paper inflates obstacles by 0.1 m).
        actuation_delay: The drive's dead time on each command [s] (simulated plant).
        actuation_time_constant: The drive's first-order lag on each command [s].
    """

    model: Unicycle
    footprint: Footprint
    safety_margin: float = 0.1
    actuation_delay: float = 0.0
    actuation_time_constant: float = 0.0

    @property
    def limits(self) -> RobotLimits:
        return self.model.limits
