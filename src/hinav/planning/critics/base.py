"""The critic protocol, its input record and the critic registry."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal, Protocol

from pydantic import Field

from hinav._types import FloatArray
from hinav.config import Config, NonNegFloat, PosFloat
from hinav.registry import Registry


class CriticParams(Config):
    """Constants of the critics (the paper names them but gives no values; SPEC section 5)."""

    obstacle_mode: Literal["arc", "clearance"] = Field(
        "arc",
        description="d_obs of obdist: free distance along the candidate's arc (arc, Fox et "
        "al.'s dist(v, w)) or smallest clearance along its rollout (clearance, SPEC).",
    )
    obstacle_range: PosFloat = Field(
        1.5, le=100.0, description="tau_obs: d_obs beyond which obdist saturates [m]."
    )
    obstacle_max: PosFloat = Field(
        1.5, description="d_max: obdist of a trajectory with d_obs >= tau_obs [m]."
    )
    goal_epsilon: PosFloat = Field(0.05, description="varsigma of godist (eq. 9) [m].")
    curvature_epsilon: PosFloat | None = Field(
        None,
        description="varsigma of curcon (eq. 10) [1/m]; default max_yaw_rate / max_speed, the "
        "curvature of the tightest full-speed turn.",
    )
    curvature_speed_floor: PosFloat = Field(
        0.05, description="Speeds below this are floored in omega / v (curcon) [m/s]."
    )
    heading_in_degrees: bool = Field(True, description="heading = 180 deg - dtheta in degrees.")
    min_score: NonNegFloat = Field(0.0, description="Scores below this are clipped to it [-].")


@dataclass(frozen=True)
class CriticInput:
    """What every critic may look at, for ``K`` candidates.

    Attributes:
        trajectories: ``(K, T + 1, 3)`` rolled-out poses [m, m, rad].
        controls: ``(K, 2)`` the sampled (v [m/s], omega [rad/s]).
        target: ``(2,)`` the local target (sub-goal) [m].
        clearance: ``(K,)`` smallest footprint-to-obstacle distance along each trajectory [m].
        arc_free: ``(K,)`` free distance along each candidate's arc before the footprint comes
            closer than the margin to an obstacle [m] (the arc's length when none).
        curvature_epsilon: Resolved varsigma of curcon [1/m].
        last_command: ``(2,)`` the command chosen in the previous cycle.
        params: The critic constants.
    """

    trajectories: FloatArray
    controls: FloatArray
    target: FloatArray
    clearance: FloatArray
    arc_free: FloatArray
    last_command: FloatArray
    params: CriticParams
    curvature_epsilon: float


class Critic(Protocol):
    """Scores candidate trajectories; higher is better, non-negative, shape ``(K,)``."""

    name: str

    def score(self, data: CriticInput) -> FloatArray: ...


CRITICS: Registry[type[Critic]] = Registry("critic")
