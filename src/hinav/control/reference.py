"""Reference helpers shared by the trackers: the speed profile.

The desired speed ``v_r`` is the cruise speed slowed for curvature (yaw-rate and lateral
acceleration limits) and for stopping at the end of the path within the braking limit.
"""

from __future__ import annotations

import numpy as np

from hinav._types import FloatArray


def curvature_speed_limit(
    curvature: FloatArray | float, max_speed: float, max_yaw_rate: float, max_lateral_accel: float
) -> FloatArray:
    """Largest speed [m/s] on curvature ``kappa`` [1/m] within the yaw-rate and lateral limits.

    ``v <= max_yaw_rate / |kappa|`` and ``v <= sqrt(max_lateral_accel / |kappa|)``.
    """
    k = np.abs(np.asarray(curvature, dtype=float))
    safe = np.maximum(k, 1e-9)
    v = np.minimum(max_yaw_rate / safe, np.sqrt(max_lateral_accel / safe))
    return np.asarray(np.minimum(max_speed, v), dtype=float)


def stopping_speed(distance: FloatArray | float, decel: float, floor: float = 0.0) -> FloatArray:
    """Largest speed [m/s] from which the robot stops within ``distance`` [m] at ``decel``."""
    d = np.maximum(np.asarray(distance, dtype=float), 0.0)
    return np.asarray(np.maximum(np.sqrt(2.0 * decel * d), floor), dtype=float)
