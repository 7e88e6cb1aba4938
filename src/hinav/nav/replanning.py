"""Global replanning on what the robot sees (beyond the paper, off by default).

The paper's framework plans its global path once, on the prior map. With
``replanning.enabled`` the navigator keeps a :class:`~hinav.planning.rolling_costmap.
RollingCostmap` (the prior map, nav2's obstacle layer fed by every scan, the inflation)
and plans the global path again on it, from the robot to the goal, with the planner and
the safety-margin tiers of the first plan
(:func:`~hinav.planning.global_planner.plan_with_margin`):

* every ``period`` (nav2's default behaviour tree ``NavigateToPoseWithReplanning``
  replans at 1 Hz), and
* at once (the next cycle) when the planning layer reports the global path blocked, then
  at most every ``blocked_interval`` while it stays blocked.

A new path replaces the current one only if the current one is blocked on the costmap
(the rest of it, from the robot's projection on, enters a cell the planner may not) or
the new one is cheaper by more than ``min_gain`` [m] and more than ``min_gain_ratio`` of
the current one's cost (the planner's objective, the traversal cost on this costmap; the
current one's counts the straight way from the robot to its projection at cost 1 per
metre). So the route does not flip between two ways of about the same cost as the
costmap changes a little. An adopted path is handed to the planning layer as the first
one was (:meth:`~hinav.interfaces.types.PlanningLayer.set_global_path`: the sub-goal
logic starts again on it, the tracker resets its horizons). A replan that finds no path
keeps the current one.

Unknown space is traversable for the planner by default (``planner.allow_unknown``, as
nav2's). Without a prior map there is nothing to plan on and replanning is inactive.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace

import numpy as np
from pydantic import Field

from hinav._types import FloatArray
from hinav.config import Bool, Config, NonNegFloat, PosFloat, UnitFloat
from hinav.core.models import Robot
from hinav.core.observation import Observation
from hinav.core.path import Path, ProjectionTracker
from hinav.core.world import OccupancyGrid
from hinav.errors import PlanningError
from hinav.planning.costmap import InflationConfig
from hinav.planning.global_planner import GlobalPlannerConfig, plan_with_margin, traversal_cost
from hinav.planning.rolling_costmap import ObstacleLayerConfig, RollingCostmap


class ReplanningConfig(Config):
    """``replanning:``: the rolling costmap and the global replanning on it (module
    docstring)."""

    enabled: Bool = Field(
        False, description="Keep a costmap from the scan and replan the global path on it [-]."
    )
    period: PosFloat | None = Field(
        1.0,
        description="Replan every this long (nav2's behaviour tree: 1 s); None: only when "
        "the path is reported blocked [s].",
    )
    on_blocked: Bool = Field(
        True, description="Replan at once when the planning layer reports the path blocked [-]."
    )
    blocked_interval: NonNegFloat = Field(
        0.5, description="While the path stays blocked, replan at most this often [s]."
    )
    min_gain: NonNegFloat = Field(
        0.5,
        description="A new path must be cheaper than the rest of the current one by more "
        "than this to replace it (unless the current one is blocked) [m].",
    )
    min_gain_ratio: UnitFloat = Field(
        0.1,
        description="... and by more than this share of the current one's cost [-].",
    )
    planner: GlobalPlannerConfig = Field(
        default_factory=lambda: GlobalPlannerConfig(search="astar"),
        description="The global planner (allow_unknown: unknown cells are traversable; the "
        "compiled A* by default, to keep the cycle short).",
    )
    costmap: InflationConfig = Field(
        default_factory=InflationConfig,
        description="The rolling costmap's static and inflation layers (nav2's defaults).",
    )
    obstacle_layer: ObstacleLayerConfig = Field(
        default_factory=ObstacleLayerConfig,
        description="The rolling costmap's obstacle layer (marking and clearing ranges).",
    )


@dataclass
class ReplanEvent:
    """One global replan.

    Attributes:
        time: When it ran [s].
        reason: ``periodic`` or ``blocked``.
        adopted: Whether its path replaced the current one.
        why: ``current_blocked``, ``cheaper``, ``kept`` or ``no_path``.
        current_cost: Traversal cost of the rest of the current path [m] (``inf`` when
            blocked).
        new_cost: Traversal cost of the new path [m] (``nan`` when none was found).
        path: The new path, or ``None`` when none was found.
    """

    time: float
    reason: str
    adopted: bool
    why: str
    current_cost: float
    new_cost: float
    path: Path | None = None

    def trace(self) -> dict[str, object]:
        return {
            "reason": self.reason,
            "adopted": self.adopted,
            "why": self.why,
            "current_cost": self.current_cost,
            "new_cost": self.new_cost,
        }


@dataclass
class ReplannerStats:
    """Counters of one episode: replans run, adopted, and without a path."""

    plans: int = 0
    adopted: int = 0
    failed: int = 0
    events: list[ReplanEvent] = field(default_factory=list)


class GlobalReplanner:
    """The rolling costmap and the decisions when to replan and what to keep.

    Args:
        config: The ``replanning:`` section.
        grid: The prior map the costmap starts from.
        robot: The robot (footprint for the inflation, safety margin for the planner).
        goal: ``(2,)`` the goal [m].
        spacing: Spacing of the new paths' points [m] (the scenario's global path's).
    """

    def __init__(
        self,
        config: ReplanningConfig,
        grid: OccupancyGrid,
        robot: Robot,
        goal: FloatArray,
        spacing: float,
    ) -> None:
        self.config = config
        self.grid = grid
        self.robot = robot
        self.goal = np.asarray(goal, dtype=float)[:2]
        self.spacing = float(spacing)
        self.reset()

    def reset(self) -> None:
        cfg = self.config
        self.costmap = RollingCostmap(
            self.grid, self.robot.footprint, cfg.costmap, cfg.obstacle_layer
        )
        self.stats = ReplannerStats()
        self._last = -np.inf
        self._proj = ProjectionTracker()

    def update(self, obs: Observation) -> int:
        """Apply this cycle's scan to the costmap; the master cells changed."""
        return self.costmap.update(obs.scan)

    def due(self, t: float, blocked: bool) -> str | None:
        """Why a replan is due at time ``t`` [s] (``blocked``: the layer reported the path
        blocked last cycle), or ``None``."""
        cfg = self.config
        since = t - self._last
        if cfg.on_blocked and blocked and since >= cfg.blocked_interval:
            return "blocked"
        if cfg.period is not None and since >= cfg.period - 1e-9:
            return "periodic"
        return None

    def replan(self, obs: Observation, current: Path, version: int, reason: str) -> ReplanEvent:
        """Plan from the robot to the goal on the costmap and decide whether to keep the
        current path (``version``: its version, for the robot's projection on it)."""
        cfg = self.config
        self._last = obs.time
        self.stats.plans += 1
        costmap = self.costmap.costmap()
        pose = np.asarray(obs.pose, dtype=float)
        proj = self._proj.project(current, pose, version)
        rest = current.points[current.s > proj.s]
        rest = np.vstack([np.asarray(proj.point, dtype=float)[None], rest])
        blocked, cost = traversal_cost(costmap, rest, cfg.planner)
        current_cost = float("inf") if blocked else cost + float(proj.distance)
        try:
            found = plan_with_margin(
                costmap, pose[:2], self.goal, cfg.planner, self.robot.safety_margin
            )
            path = found.resample(self.spacing)
        except (PlanningError, ValueError):
            self.stats.failed += 1
            event = ReplanEvent(obs.time, reason, False, "no_path", current_cost, float("nan"))
            self.stats.events.append(event)
            return event
        _, new_cost = traversal_cost(costmap, path.points, cfg.planner)
        gain = current_cost - new_cost
        if blocked:
            adopted, why = True, "current_blocked"
        elif gain > max(cfg.min_gain, cfg.min_gain_ratio * current_cost):
            adopted, why = True, "cheaper"
        else:
            adopted, why = False, "kept"
        if adopted:
            self.stats.adopted += 1
        event = ReplanEvent(obs.time, reason, adopted, why, current_cost, new_cost, path)
        self.stats.events.append(replace(event, path=None))
        return event

    def step(
        self, obs: Observation, current: Path, version: int, blocked: bool
    ) -> tuple[ReplanEvent | None, dict[str, float]]:
        """Update the costmap and replan if due; the event (if a replan ran) and the
        stages' wall-clock times ``costmap_ms`` and ``global_plan_ms`` [ms]."""
        clock = time.perf_counter
        t0 = clock()
        self.update(obs)
        t1 = clock()
        reason = self.due(obs.time, blocked)
        event = None if reason is None else self.replan(obs, current, version, reason)
        t2 = clock()
        timing = {"costmap_ms": 1e3 * (t1 - t0)}
        if event is not None:
            timing["global_plan_ms"] = 1e3 * (t2 - t1)
        return event, timing


def make_replanner(
    config: ReplanningConfig,
    grid: OccupancyGrid | None,
    robot: Robot,
    goal: FloatArray,
    spacing: float,
) -> GlobalReplanner | None:
    """The replanner of a ``replanning:`` section, or ``None`` when it is off or there is
    no prior map to plan on."""
    if not config.enabled or grid is None:
        return None
    return GlobalReplanner(config, grid, robot, goal, spacing)


__all__ = [
    "GlobalReplanner",
    "ReplanEvent",
    "ReplannerStats",
    "ReplanningConfig",
    "make_replanner",
]
