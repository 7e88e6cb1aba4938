"""Velocity critic (eq. 7): ``vel = v``."""

from __future__ import annotations

import numpy as np
from pydantic import Field

from hinav._types import FloatArray
from hinav.config import NonNegFloat, tune_range
from hinav.planning.critics.base import CRITICS, CriticConfig, CriticInput


class VelocityCriticConfig(CriticConfig):
    """Weight of the velocity term (Table 1); it has no constants."""

    weight: NonNegFloat = Field(
        0.1, description="w_v (Table 1) [-].", json_schema_extra=tune_range(0.0, 1.0)
    )


@CRITICS.register(
    "velocity", help="the forward speed v (reversing scores 0)", config=VelocityCriticConfig
)
class VelocityCritic:
    """Faster is better; negative speeds score 0 so the normalisation stays positive."""

    name = "velocity"

    def score(self, data: CriticInput) -> FloatArray:
        return np.asarray(np.maximum(data.controls[:, 0], 0.0))
