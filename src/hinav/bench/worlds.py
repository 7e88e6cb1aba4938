"""Building blocks of the generated worlds: the paper's robot, sensor and obstacle sizes.

The generators of :mod:`hinav.bench.suites` draw their worlds as scenario specs with
:func:`base_spec`; coordinates are rounded to 0.1 mm (:func:`rnd`) so that a spec is
exactly reproducible from its JSON. The robot is the paper's (§4.1, Table 1): a disc of
radius 0.15 m with a 0.1 m safety margin, 0.3 m/s and 1 rad/s; obstacles are discs of
radius 0.2 m.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from hinav._types import FloatArray
from hinav.core.path import Path, round_corners

OBSTACLE_RADIUS = 0.2  # [m] paper §4.1
ROBOT_RADIUS = 0.15  # [m] paper §4.1
SAFETY_MARGIN = 0.1  # [m] paper §4.1
PERSON_RADIUS = 0.25  # [m] a walking person seen from above (§4.3.2)
V_MAX = 0.3  # [m/s] Table 1
PATH_SPACING = 0.05  # [m] resampling of the global path (the scenario default)
ROUND = 4  # decimals [m] of generated coordinates (0.1 mm)

ROBOT_SPEC: dict[str, Any] = {
    "model": "unicycle",
    "radius": ROBOT_RADIUS,
    "safety_margin": SAFETY_MARGIN,
    "max_speed": V_MAX,
    "max_yaw_rate": 1.0,  # [rad/s] Table 1
    "max_accel": 0.5,  # [m/s^2] (not given by the paper; as the built-in scenarios)
    "max_yaw_accel": 2.0,  # [rad/s^2] (idem)
}
SENSOR_SPEC: dict[str, Any] = {
    "lidar": {"range": 5.0, "beams": 360, "fov": 2.0 * math.pi, "noise_std": 0.0}
}


def rnd(x: float) -> float:
    """``x`` rounded to :data:`ROUND` decimals (0.1 mm)."""
    return round(float(x), ROUND)


def xy(p: FloatArray) -> list[float]:
    """A point ``(2,)`` [m] as a rounded ``[x, y]`` list."""
    return [rnd(p[0]), rnd(p[1])]


def base_spec(
    *,
    name: str,
    description: str,
    path_points: list[list[float]],
    corner_radius: float,
    bounds: tuple[float, float, float, float],
    obstacles: list[dict[str, Any]],
    max_time: float,
    seed: int,
) -> dict[str, Any]:
    """The scenario spec of a generated world: the paper's robot and lidar, the global
    path through ``path_points`` (corners rounded with ``corner_radius`` [m], resampled
    every 5 cm), the start on its first point heading to the second, the goal on its last
    (0.2 m tolerance), 50 Hz simulation with a 10 Hz control period."""
    start = path_points[0]
    second = path_points[1]
    yaw = math.atan2(second[1] - start[1], second[0] - start[0])
    return {
        "name": name,
        "description": description,
        "robot": dict(ROBOT_SPEC),
        "start": [start[0], start[1], rnd(yaw)],
        "goal": list(path_points[-1]),
        "global_path": {
            "points": path_points,
            "corner_radius": rnd(corner_radius),
            "spacing": PATH_SPACING,
        },
        "world": {"bounds": [rnd(b) for b in bounds], "obstacles": obstacles},
        "sensor": SENSOR_SPEC,
        "sim": {"dt": 0.02, "control_period": 0.1, "max_time": max_time, "goal_tolerance": 0.2},
        "seed": int(seed),
    }


def global_path_of(points: FloatArray, corner_radius: float) -> Path:
    """The global path exactly as :func:`~hinav.scenario.spec.build_scenario` builds it."""
    pts = np.asarray(points, dtype=float)
    if corner_radius > 0:
        pts = round_corners(pts, corner_radius)
    return Path(pts).resample(PATH_SPACING)


__all__ = [
    "OBSTACLE_RADIUS",
    "PATH_SPACING",
    "PERSON_RADIUS",
    "ROBOT_RADIUS",
    "ROBOT_SPEC",
    "ROUND",
    "SAFETY_MARGIN",
    "SENSOR_SPEC",
    "V_MAX",
    "base_spec",
    "global_path_of",
    "rnd",
    "xy",
]
