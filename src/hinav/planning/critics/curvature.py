"""Improved DWA curvature-continuity critic (eq. 10).

``curcon = 1 / (|omega / v - omega_last / v_last| + varsigma)``: a candidate whose path
curvature ``omega / v`` is close to the previous command's scores high. Speeds are floored
at ``speed_floor`` (keeping their sign) so that turning on the spot (``v = 0``)
reads as a very large curvature rather than a division by zero (SPEC's reading).
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np
from pydantic import Field

from hinav._types import FloatArray
from hinav.config import NonNegFloat, PosFloat, tune_range
from hinav.planning.critics.base import CRITICS, CriticConfig, CriticInput


class CurvatureCriticConfig(CriticConfig):
    """Weight (Table 1) and constants of curcon (the paper names them, gives no values)."""

    weight: NonNegFloat = Field(
        0.3, description="w_c (Table 1) [-].", json_schema_extra=tune_range(0.0, 1.0)
    )
    epsilon: PosFloat | None = Field(
        None,
        description="varsigma of curcon (eq. 10) [1/m]; default max_yaw_rate / max_speed, the "
        "curvature of the tightest full-speed turn.",
    )
    speed_floor: PosFloat = Field(
        0.05, description="Speeds below this are floored in omega / v (curcon) [m/s]."
    )
    flat_keys: ClassVar[dict[str, str]] = {
        "curvature_epsilon": "epsilon",
        "curvature_speed_floor": "speed_floor",
    }


def path_curvature(v: FloatArray, omega: FloatArray, floor: float) -> FloatArray:
    """``omega / v`` [1/m] with ``|v|`` floored at ``floor`` [m/s]."""
    v = np.asarray(v, dtype=float)
    safe = np.where(v < 0, np.minimum(v, -floor), np.maximum(v, floor))
    return np.asarray(np.asarray(omega, dtype=float) / safe)


@CRITICS.register(
    "curvature",
    help="1 / (|curvature change from the last command| + eps)",
    config=CurvatureCriticConfig,
)
class CurvatureContinuityCritic:
    """Penalises curvature jumps between consecutive planning cycles."""

    name = "curvature"

    def score(self, data: CriticInput) -> FloatArray:
        floor = data.params.section(self.name, CurvatureCriticConfig).speed_floor
        k = path_curvature(data.controls[:, 0], data.controls[:, 1], floor)
        k_last = float(
            path_curvature(
                np.array([data.last_command[0]]),
                np.array([data.last_command[1]]),
                floor,
            )[0]
        )
        return np.asarray(1.0 / (np.abs(k - k_last) + data.curvature_epsilon))
