"""Suite ``tune-toy``: episodes that are an analytic function of two parameters, to check
``hinav tune`` end to end (sampler, workers, store, resume, report) in seconds.

The method is the full stack (``improved-dwa+adaptive-mpc``), but its episodes are not
simulated (:attr:`~hinav.bench.suite.Suite.analytic`): trial ``k``'s world moves the
optimum of the obstacle critic's weight ``w`` and the MPC's horizon ratio ``mu`` a little,
to ``(W_OPT + dw_k, MU_OPT + dmu_k)`` with ``dw_k, dmu_k ~ U(-SHIFT, SHIFT)``, and with
``r^2 = ((w - w*) / SCALE)^2 + ((mu - mu*) / SCALE)^2``:

* ``time_s = T_MIN + T_GAIN r^2`` when ``r < R_SUCCESS`` (``succeeded``);
* ``timeout`` at the time limit ``MAX_TIME`` when ``r >= R_SUCCESS``;
* ``collided`` at ``T_MIN / 2`` when ``w < W_COLLIDE`` (no weight on clearance);

so the success-weighted time is smallest at ``(W_OPT, MU_OPT)`` (within ``SHIFT``), and a
study also meets failed episodes on the way. The world itself is the smoke straight
(it is never driven).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Final

from hinav.bench.suite import SUITES, Method, Suite, stack, world_rng
from hinav.bench.worlds import OBSTACLE_RADIUS
from hinav.bench.worlds import base_spec as _base_spec

NAME = "tune-toy"
W_OPT: Final = 0.3
"""[-] Optimum of ``planner.dwa.params.obstacle.weight`` (before a world's shift)."""
MU_OPT: Final = 0.7
"""[-] Optimum of ``controller.horizon_ratio`` (before a world's shift)."""
SHIFT: Final = 0.02
"""[-] Largest shift of a world's optimum in either parameter."""
SCALE: Final = 0.5
"""[-] Distance from the optimum that costs ``T_GAIN``."""
T_MIN: Final = 10.0
"""[s] Time of an episode at its optimum."""
T_GAIN: Final = 20.0
"""[s] Extra time at distance ``SCALE`` from the optimum."""
R_SUCCESS: Final = 0.8
"""[-] Scaled distance from the optimum beyond which the episode times out."""
W_COLLIDE: Final = 0.05
"""[-] Obstacle weight below which the episode collides."""
MAX_TIME: Final = 60.0
"""[s] The episode's time limit."""


@dataclass(frozen=True, kw_only=True)
class ToyWorld:
    """The toy's worlds: the smoke straight, and a shift of the optimum per trial."""

    name: str = NAME
    version: int = 1

    def params(self) -> dict[str, Any]:
        return {"name": self.name, "version": self.version, "shift": SHIFT}

    def optimum(self, trial: int, seed: int) -> tuple[float, float]:
        """The optimum ``(w*, mu*)`` of ``trial``'s world under ``seed``."""
        rng = world_rng(seed, trial, self.name)
        dw, dmu = rng.uniform(-SHIFT, SHIFT, size=2)
        return W_OPT + float(dw), MU_OPT + float(dmu)

    def spec(self, trial: int, seed: int) -> dict[str, Any]:
        w_opt, mu_opt = self.optimum(trial, seed)
        return _base_spec(
            name=f"{NAME}-{trial}",
            description=f"tune-toy: analytic episodes, optimum at w = {w_opt:.4f}, "
            f"mu = {mu_opt:.4f} (the smoke straight, never driven).",
            path_points=[[0.0, 0.0], [6.0, 0.0]],
            corner_radius=0.0,
            bounds=(-1.0, -2.0, 7.0, 2.0),
            obstacles=[{"circle": {"center": [3.0, 0.7], "radius": OBSTACLE_RADIUS}}],
            max_time=MAX_TIME,
            seed=int(seed),
        )


def toy_episode(method: Method, trial: int, seed: int) -> tuple[str, dict[str, Any]]:
    """The analytic episode (module docstring): ``(status, metrics)``."""
    from hinav.config import validate
    from hinav.control.mpc.tracker import AdaptiveMPCConfig
    from hinav.planning.planners import ImprovedDWAConfig

    planner = validate(ImprovedDWAConfig, dict(method.planner_params), prefix="planner")
    controller = validate(AdaptiveMPCConfig, dict(method.controller_params), prefix="controller")
    w = float(planner.dwa.params.sections["obstacle"].weight)
    mu = float(controller.horizon_ratio)
    w_opt, mu_opt = ToyWorld().optimum(trial, seed)
    r = math.hypot((w - w_opt) / SCALE, (mu - mu_opt) / SCALE)
    if w < W_COLLIDE:
        status, t = "collided", T_MIN / 2
    elif r >= R_SUCCESS:
        status, t = "timeout", MAX_TIME
    else:
        status, t = "succeeded", T_MIN + T_GAIN * r * r
    return status, {
        "status": status,
        "success": status == "succeeded",
        "time_s": t,
        "path_length_m": 6.0,
        "iae_x": 0.1 * r,
        "iae_y": 0.2 * r,
        "min_clearance_m": 0.1 + 0.5 * w,
    }


SUITES.register(NAME)(
    Suite(
        name=NAME,
        description="Analytic episodes of two parameters (obstacle weight, horizon ratio) "
        "with a known optimum: checks hinav tune in seconds",
        default_trials=4,
        methods=(stack("improved-dwa", "adaptive-mpc"),),
        generator=ToyWorld(),
        metrics=("success", "time_s", "min_clearance_m"),
        estimated_s=0.01,
        analytic=toy_episode,
    )
)


__all__ = ["MU_OPT", "NAME", "W_OPT", "ToyWorld", "toy_episode"]
