"""Standard DWA heading critic (eq. 6): ``heading = 180 deg - dtheta``."""

from __future__ import annotations

from typing import ClassVar

import numpy as np
from pydantic import Field

from hinav._types import FloatArray
from hinav.config import NonNegFloat, tune_range
from hinav.core.geometry import wrap_angle
from hinav.planning.critics.base import CRITICS, CriticConfig, CriticInput


class HeadingCriticConfig(CriticConfig):
    """Weight and unit of the heading term (the paper gives no w_h: it takes w_d's 0.2)."""

    weight: NonNegFloat = Field(
        0.2, description="w_h (w_d of Table 1) [-].", json_schema_extra=tune_range(0.0, 1.0)
    )
    in_degrees: bool = Field(True, description="heading = 180 deg - dtheta in degrees.")
    flat_keys: ClassVar[dict[str, str]] = {"heading_in_degrees": "in_degrees"}


@CRITICS.register(
    "heading",
    help="180 deg minus the angle from the end heading to the target",
    config=HeadingCriticConfig,
)
class HeadingCritic:
    """``dtheta`` is the angle between the trajectory end's heading and the direction from
    the end point to the target; the score is ``180 deg - |dtheta|`` (``pi - |dtheta|`` when
    ``in_degrees`` is false)."""

    name = "heading"

    def score(self, data: CriticInput) -> FloatArray:
        end = data.trajectories[:, -1, :]
        to_target = np.arctan2(data.target[1] - end[:, 1], data.target[0] - end[:, 0])
        dtheta = np.abs(wrap_angle(to_target - end[:, 2]))
        score = np.pi - dtheta
        if data.params.section(self.name, HeadingCriticConfig).in_degrees:
            score = np.degrees(score)
        return np.asarray(score)
