"""Obstacle-distance critic (eq. 8): ``obdist = d_max if d_obs >= tau_obs else d_obs``.

What ``d_obs`` is, the paper leaves open (its sentence is garbled). SPEC reads it as the
trajectory's clearance to the nearest obstacle (``mode: clearance``). That reading rewards
creeping: a slow straight rollout is short, so it keeps its clearance while the robot
inches towards an obstacle on its heading, and the DWA can stall in front of it. The
default (``arc``) is the dynamic window's original
``dist(v, w)`` (Fox, Burgard, Thrun 1997): the free distance along the candidate's arc
(its curvature ``w / v``) before the footprint comes within the safety margin, over a
length that does not depend on the speed, so heading into an obstacle scores low however
slowly it is done, and arcs that pass it score high.
"""

from __future__ import annotations

from typing import ClassVar, Literal

import numpy as np
from pydantic import Field

from hinav._types import FloatArray
from hinav.config import NonNegFloat, PosFloat, tune_range
from hinav.planning.critics.base import CRITICS, CriticConfig, CriticInput


class ObstacleCriticConfig(CriticConfig):
    """Weight (Table 1) and constants of obdist (the paper names them, gives no values)."""

    weight: NonNegFloat = Field(
        0.4, description="w_o (Table 1) [-].", json_schema_extra=tune_range(0.0, 1.0)
    )
    mode: Literal["arc", "clearance"] = Field(
        "arc",
        description="d_obs of obdist: free distance along the candidate's arc (arc, Fox et "
        "al.'s dist(v, w)) or smallest clearance along its rollout (clearance, SPEC).",
    )
    range: PosFloat = Field(
        1.5, le=100.0, description="tau_obs: d_obs beyond which obdist saturates [m]."
    )
    max: PosFloat = Field(
        1.5, description="d_max: obdist of a trajectory with d_obs >= tau_obs [m]."
    )
    flat_keys: ClassVar[dict[str, str]] = {
        "obstacle_mode": "mode",
        "obstacle_range": "range",
        "obstacle_max": "max",
    }


@CRITICS.register(
    "obstacle",
    help="clearance of the trajectory, saturating at tau_obs",
    config=ObstacleCriticConfig,
)
class ObstacleCritic:
    """Beyond ``tau_obs`` every trajectory is equally good (``d_max``); see the module."""

    name = "obstacle"

    def score(self, data: CriticInput) -> FloatArray:
        p = data.params.section(self.name, ObstacleCriticConfig)
        d_obs = data.arc_free if p.mode == "arc" else data.clearance
        d = np.maximum(d_obs, 0.0)
        return np.asarray(np.where(d >= p.range, p.max, d))
