"""Improved DWA goal-distance critic (eq. 9): ``godist = 1 / (||p_end - p_goal|| + varsigma)``."""

from __future__ import annotations

from typing import ClassVar

import numpy as np
from pydantic import Field

from hinav._types import FloatArray
from hinav.config import NonNegFloat, PosFloat, tune_range
from hinav.planning.critics.base import CRITICS, CriticConfig, CriticInput


class GoalDistanceCriticConfig(CriticConfig):
    """Weight (Table 1) and varsigma of godist."""

    weight: NonNegFloat = Field(
        0.2, description="w_d (Table 1) [-].", json_schema_extra=tune_range(0.0, 1.0)
    )
    epsilon: PosFloat = Field(0.05, description="varsigma of godist (eq. 9) [m].")
    flat_keys: ClassVar[dict[str, str]] = {"goal_epsilon": "epsilon"}


@CRITICS.register(
    "goal_distance",
    help="1 / (distance from the trajectory end to the target + eps)",
    config=GoalDistanceCriticConfig,
)
class GoalDistanceCritic:
    """Replaces the heading critic in the improved DWA (Sec. 3.1.1): weak far from the
    target, dominant near it, so heading and obstacle terms no longer fight."""

    name = "goal_distance"

    def score(self, data: CriticInput) -> FloatArray:
        end = data.trajectories[:, -1, :2]
        d = np.linalg.norm(end - data.target[None, :], axis=1)
        eps = data.params.section(self.name, GoalDistanceCriticConfig).epsilon
        return np.asarray(1.0 / (d + eps))
