"""The plain-float fast paths agree bit for bit with the numpy formulations they replace."""

from __future__ import annotations

import numpy as np
import pytest

from hinav._types import FloatArray
from hinav.control.mpc.reference import interp_scalar, speed_stations
from hinav.core.drive import drive_response
from hinav.core.geometry import wrap_angle, wrap_angle_scalar
from hinav.core.models import Bicycle, RobotLimits, Unicycle
from hinav.core.world import MovingObstacle


def test_wrap_angle_scalar_is_numpys() -> None:
    rng = np.random.default_rng(0)
    a = np.concatenate(
        [rng.uniform(-50, 50, 5000), np.pi * np.arange(-8, 9), [0.0, -0.0, 1e-300, -1e-300]]
    )
    np.testing.assert_array_equal([wrap_angle_scalar(float(x)) for x in a], wrap_angle(a))


@pytest.mark.parametrize(
    "model", [Unicycle(), Bicycle(limits=RobotLimits(max_decel=1.0, min_speed=-0.2))]
)
def test_drive_response_one_is_the_batch_one(model: Unicycle) -> None:
    rng = np.random.default_rng(1)
    vel = rng.uniform(-0.5, 0.5, (3000, 2))
    tgt = rng.uniform(-0.5, 0.5, (3000, 2))
    vel[::7, 0] = 0.0
    tgt[::5, 0] = vel[::5, 0]  # exactly at the target
    tgt[::11, 0] = -vel[::11, 0]
    batch = drive_response(model, vel, tgt, 0.02)
    one = np.array([drive_response(model, v, t, 0.02) for v, t in zip(vel, tgt, strict=True)])
    np.testing.assert_array_equal(one, batch)


def _reference_stations(
    s_start: float, np_: int, period: float, s_grid: FloatArray, v_grid: FloatArray
) -> FloatArray:
    out = np.empty(np_ + 1)
    out[0] = s_start
    for i in range(np_):
        step = float(np.interp(out[i], s_grid, v_grid)) * period
        out[i + 1] = min(out[i] + step, float(s_grid[-1]))
    return out


def test_interp_scalar_and_stations_are_numpys() -> None:
    rng = np.random.default_rng(2)
    for k in range(300):
        n = int(rng.integers(1, 80))
        xp = np.unique(rng.uniform(-3.0, 5.0, n)) if k % 2 else np.linspace(0.3, 2.0, n)
        fp = rng.uniform(0.0, 0.3, len(xp))
        if k % 5 == 0:
            fp[:] = 0.2
        xs = np.concatenate([rng.uniform(xp[0] - 1.0, xp[-1] + 1.0, 30), xp])
        got = [interp_scalar(float(x), xp.tolist(), fp.tolist()) for x in xs]
        np.testing.assert_array_equal(got, np.interp(xs, xp, fp))
        s0 = float(rng.uniform(xp[0] - 0.1, xp[-1]))
        np.testing.assert_array_equal(
            speed_stations(s0, 20, 0.1, xp, fp), _reference_stations(s0, 20, 0.1, xp, fp)
        )


@pytest.mark.parametrize("mode", ["once", "loop", "pingpong"])
def test_moving_obstacle_state_one_is_position_and_velocity(mode: str) -> None:
    rng = np.random.default_rng(3)
    wp = rng.uniform(-3.0, 3.0, (5, 2))
    for obstacle in (
        MovingObstacle(waypoints=wp, speed=0.7, mode=mode, radius=0.3, start_time=1.5),  # type: ignore[arg-type]
        MovingObstacle(waypoints=wp, speed=0.0, mode=mode, radius=0.3),  # type: ignore[arg-type]
        MovingObstacle(waypoints=wp[:1], speed=0.5, mode=mode, radius=0.3),  # type: ignore[arg-type]
    ):
        for t in np.concatenate([rng.uniform(0.0, 60.0, 300), [0.0, 1.5]]):
            x, y, vx, vy = obstacle._state_one(float(t))
            np.testing.assert_array_equal([x, y], obstacle.position_at(float(t)))
            np.testing.assert_array_equal([vx, vy], obstacle.velocity_at(float(t)))
