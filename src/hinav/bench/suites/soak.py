"""Suite ``soak``: many short seeded random episodes with random faults, full default stack.

``hinav bench soak --episodes N`` runs ``N`` episodes of :class:`SoakWorld`. Episode ``k``
under seed ``S`` draws, from ``world_rng(S, k, "soak")``:

1. **a world** from one of the suites' generators, chosen uniformly: a random warehouse
   route (:class:`~hinav.bench.suites.paper_planning.RandomRouteWorld` cropped to a 12 m
   route of two or three legs, the paper's obstacle rules), scene I
   (:class:`~hinav.bench.suites.scene_1.GapScene`, ended at 10.5 m instead of 12, past
   its third obstacle), scene II (:class:`~hinav.bench.suites.scene_2.PersonScene`, a
   walking person, ended at 12.5 m instead of 16, past the person's last waypoint) or the
   smoke world (6 m). The generator draws the world from its own stream for ``(S, k)``,
   exactly as in its own suite; the short worlds keep an episode at 20-45 s simulated;
2. **faults** (:mod:`hinav.sim.faults`): none with probability ``clean_share``, otherwise
   one to three fault groups out of lidar, pose, actuation, MPC and an appearing obstacle,
   each with random parameters (:func:`random_faults`). The ranges mix faults the stack
   must ride through (noise, dropped beams and scans, small pose jumps, slip, short delays,
   MPC failures) with faults it must detect and stop on (outages, large jumps, nan poses,
   heavy slip, saturation, a tracker that keeps failing).

Every episode runs the full default stack (``improved-dwa`` + ``adaptive-mpc`` and the
safety layer). The target: no collision, and every episode that does not succeed ends in a
typed, safe stop (``sensor_fault``, ``localization_fault``, ``actuation_fault``,
``controller_fault``) or the progress checker's ``stuck`` / the time limit.

An appearing obstacle is placed at least 0.35 m in front of the footprint: at 0.3 m/s the
stack needs at most 0.1 s to see it (the next scan), 0.2 s of reaction time and 0.09 m of
braking, about 0.18 m; nearer, no stack could stop.

Like every benchmark, the soak refuses a method that turns the safety layer off
(:func:`~hinav.bench.suite.require_safety`); every trial also records ``safety_enabled``
in its metrics.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from hinav.bench.suite import SUITES, Suite, WorldGenerator, stack, world_rng
from hinav.bench.suites.paper_planning import RandomRouteWorld
from hinav.bench.suites.scene_1 import GapScene
from hinav.bench.suites.scene_2 import PersonScene
from hinav.bench.suites.smoke import SmokeWorld
from hinav.scenario.stack import DEFAULT_CONTROLLER, DEFAULT_PLANNER

if TYPE_CHECKING:
    from hinav.scenario.spec import Scenario
    from hinav.sim.episode import EpisodeResult

_ROUND = 4  # decimals of the drawn fault parameters (exactly reproducible through JSON)

SOAK_ROUTE = RandomRouteWorld(
    name="soak-route",
    route_length=12.0,
    legs=(2, 3),
    min_leg=4.0,
    leg_separation=4.0,
    corner_radius=(1.0, 1.5),
    clear_ends=2.0,
    clear_radius=1.5,
    bounds_margin=3.0,
)
"""The paper's random routes cropped to 12 m (two or three legs) for the soak."""

CROP = {"gap-scene": 10.5, "person-scene": 12.5}
"""[m] Straight scenes end here in the soak, past their last obstacle or waypoint."""

FAULT_GROUPS = ("lidar", "pose", "actuation", "mpc", "obstacles")


def _r(x: float) -> float:
    return round(float(x), _ROUND)


def random_faults(rng: np.random.Generator, horizon: float = 30.0) -> dict[str, Any]:
    """A random ``faults:`` section: one to three of :data:`FAULT_GROUPS`.

    Every group draws the same number of values whatever it keeps, so the choice of one
    parameter never shifts the others. Event times are drawn in ``[1, horizon]`` seconds.

    Args:
        rng: The episode's generator.
        horizon: Latest event time [s].

    Returns:
        The section as a dict (validated by :class:`~hinav.sim.faults.FaultsConfig`).
    """
    n = int(rng.integers(1, 4))
    groups = sorted(rng.choice(len(FAULT_GROUPS), size=n, replace=False).tolist())
    out: dict[str, Any] = {}
    u = rng.uniform(size=(len(FAULT_GROUPS), 12))  # a fixed number of draws per group
    for g in groups:
        d = u[g]
        t = [_r(1.0 + (horizon - 1.0) * x) for x in d[6:9]]
        if FAULT_GROUPS[g] == "lidar":
            lidar: dict[str, Any] = {
                "noise_std": _r(0.02 * d[0]),
                "beam_dropout": _r(0.1 * d[1]),
                "scan_dropout": _r(0.2 * d[2]),
                "spurious": _r(0.01 * d[3]),
            }
            if d[4] < 0.3:  # an outage of 0.2 .. 2 s
                lidar["outages"] = [[t[0], _r(t[0] + 0.2 + 1.8 * d[5])]]
            out["lidar"] = lidar
        elif FAULT_GROUPS[g] == "pose":
            pose: dict[str, Any] = {
                "noise_std": _r(0.02 * d[0]),
                "yaw_noise_std": _r(0.02 * d[1]),
            }
            if d[2] < 0.4:  # a jump of 0.05 .. 1 m: small ones are ridden through
                pose["jump_at"] = [t[0]]
                pose["jump_size"] = _r(0.05 + 0.95 * d[3])
            if d[4] < 0.25:
                pose["nan_at"] = [t[1]]
                pose["nan_duration"] = _r(0.5 * d[5])
            out["pose"] = pose
        elif FAULT_GROUPS[g] == "actuation":
            act: dict[str, Any] = {"delay": _r(0.1 * d[0]), "slip": _r(0.6 * d[1])}
            if d[2] < 0.35:
                act["speed_scale"] = _r(0.3 + 0.7 * d[3])
                act["yaw_rate_scale"] = _r(0.3 + 0.7 * d[4])
                act["saturation_from"] = t[0]
            out["actuation"] = act
        elif FAULT_GROUPS[g] == "mpc":
            everything = d[2] < 0.1  # a solver that never works again
            out["mpc"] = {
                "failure_rate": 1.0 if everything else _r(0.5 * d[0]),
                "deadline_miss_rate": _r(0.3 * d[1]),
            }
        else:
            ob: dict[str, Any] = {
                "distance": _r(0.35 + 0.65 * d[0]),
                "radius": _r(0.1 + 0.2 * d[1]),
                "lateral": _r(0.4 * d[2] - 0.2),
            }
            if d[3] < 0.5:
                ob["time"] = t[0]
            else:
                ob["probability"] = _r(0.005 + 0.045 * d[4])
            if d[5] < 0.7:
                ob["duration"] = _r(1.0 + 9.0 * d[9])
            out["obstacles"] = [ob]
    return out


@dataclass(frozen=True, kw_only=True)
class SoakWorld:
    """The soak's generator; see the module docstring.

    Attributes:
        worlds: The generators an episode's world is drawn from (uniformly).
        clean_share: Share of episodes without faults.
        fault_horizon: Latest time of a fault event [s].
    """

    name: str = "soak"
    version: int = 1
    worlds: tuple[WorldGenerator, ...] = field(
        default_factory=lambda: (SOAK_ROUTE, GapScene(), PersonScene(), SmokeWorld())
    )
    clean_share: float = 0.2
    fault_horizon: float = 30.0

    def params(self) -> dict[str, Any]:
        return {
            "worlds": [
                {"name": w.name, "version": w.version, "params": w.params()} for w in self.worlds
            ],
            "clean_share": self.clean_share,
            "fault_horizon": self.fault_horizon,
        }

    def choose(self, trial: int, seed: int) -> tuple[WorldGenerator, dict[str, Any]]:
        """The world generator and the ``faults:`` section of episode ``trial``."""
        rng = world_rng(seed, trial, self.name)
        world = self.worlds[int(rng.integers(len(self.worlds)))]
        clean = bool(rng.uniform() < self.clean_share)
        faults = {} if clean else random_faults(rng, self.fault_horizon)
        return world, faults

    def spec(self, trial: int, seed: int) -> dict[str, Any]:
        world, faults = self.choose(trial, seed)
        spec = world.spec(trial, seed)
        if world.name in CROP:
            spec = _crop(spec, CROP[world.name])
        spec["name"] = f"soak-{trial}-{world.name}"
        kinds = ", ".join(sorted(faults)) or "none"
        spec["description"] = f"Soak episode {trial}: {world.name}; faults: {kinds}."
        if faults:
            spec["faults"] = faults
        return spec


def _crop(spec: dict[str, Any], length: float) -> dict[str, Any]:
    """A straight scene along +x from the origin, ended at ``x = length`` [m]."""
    points = spec["global_path"]["points"]
    full = float(points[-1][0])
    if len(points) != 2 or length >= full:
        return spec
    out = dict(spec)
    out["global_path"] = dict(spec["global_path"], points=[points[0], [length, 0.0]])
    out["goal"] = [length, 0.0]
    bounds = list(spec["world"]["bounds"])
    bounds[2] = _r(length + 1.0)
    out["world"] = dict(spec["world"], bounds=bounds)
    out["sim"] = dict(spec["sim"], max_time=_r(spec["sim"]["max_time"] * length / full))
    return out


def soak_metrics(scenario: Scenario, result: EpisodeResult) -> dict[str, Any]:
    """Soak metrics: the world (``soak_world``), the fault groups (``soak_faults``) and
    ``safe_stop``: 1.0 when the episode ended at rest or succeeded, 0.0 otherwise;
    ``struck_at_rest``: 1.0 for a collision in which the robot stood still (a person walked
    into it), 0.0 otherwise."""
    name = scenario.name
    world = name.split("-", 2)[2] if name.startswith("soak-") and name.count("-") >= 2 else ""
    faults = scenario.spec.faults
    v = result.log["v"] if len(result.log) else np.zeros(1)
    at_rest = result.status in (
        "sensor_fault",
        "localization_fault",
        "actuation_fault",
        "controller_fault",
    )
    from hinav.sim.simulator import STRUCK_AT_REST

    struck = (
        result.status == "collided" and result.metrics.get("collision_reason") == STRUCK_AT_REST
    )
    return {
        "struck_at_rest": 1.0 if struck else 0.0,
        "soak_world": world,
        "soak_faults": ",".join(faults.kinds()) or "none",
        "safe_stop": 1.0 if (result.success or at_rest) else 0.0,
        "final_speed": float(abs(v[-1])) if math.isfinite(float(v[-1])) else None,
    }


SOAK = Suite(
    name="soak",
    description="Robustness: N short random episodes (routes, scenes, smoke) with random "
    "faults, full default stack; counts by status (--episodes N)",
    default_trials=100,
    methods=(stack(DEFAULT_PLANNER, DEFAULT_CONTROLLER),),
    generator=SoakWorld(),
    metrics=(
        "success",
        "time_s",
        "path_length_m",
        "min_clearance_m",
        "safety_slowdowns",
        "safety_stops",
        "safety_evasions",
        "safe_stop",
        "struck_at_rest",
    ),
    extra_metrics=soak_metrics,
    estimated_s=1.5,
)
SUITES.register("soak")(SOAK)


__all__ = [
    "CROP",
    "FAULT_GROUPS",
    "SOAK",
    "SOAK_ROUTE",
    "SoakWorld",
    "random_faults",
    "soak_metrics",
]
