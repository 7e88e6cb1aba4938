"""The planning layer's recoveries: small behaviours for when following a path is not enough.

Each recovery is one class in the shape of nav2's recovery behaviours (Spin, BackUp, ...):

* ``applies(host, situation)``: its preconditions hold this cycle (cheap checks);
* ``start(host, situation)``: makes its path and records its start, or returns ``None``
  when it cannot (no clear straight path, nothing to back off from);
* ``step(host, situation)``: the verdict on a cycle while it runs: ``running``,
  ``succeeded`` or ``failed``, with the replan :class:`~hinav.planning.states.Trigger`
  to follow it, if any.

The layer (the ``host``) owns the state machine (:mod:`hinav.planning.states`): it tries the
nominal recoveries in order when the way is clear (:class:`GoalApproach`, then
:class:`Unstick`), starts a :class:`BackOff` after failed replans, and calls ``step`` of the
recovery its state runs. Adding a recovery is one class plus its place in that order.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from hinav._types import FloatArray
from hinav.core.observation import Observation
from hinav.core.path import Path, Projection
from hinav.interfaces.types import StackContext
from hinav.planning.config import PlannerConfig
from hinav.planning.dwa import DWAPlanner
from hinav.planning.perception import ObstacleView
from hinav.planning.risk import path_clearance
from hinav.planning.states import (
    Attempt,
    EpisodeMemory,
    Outcome,
    PlannerState,
    RecoveryStatus,
    Trigger,
)

APPROACH_DONE = 0.02
"""[m] An approach path is finished with this much of it left."""
BACKOFF_DIRECTIONS = 16
"""Directions a back-off path is tried in (evenly spaced)."""
BACKOFF_AFTER_FAILURES = 3
"""Failed replans in a row, the robot at rest, before a back-off is tried."""
BACKOFF_INTERVAL = 5.0
"""[s] Least time between two back-off paths."""


class Host(Protocol):
    """What a recovery reads from the planning layer (:class:`~hinav.planning.layer.
    HierarchicalPlanner`) and the episode memory it writes its start times to."""

    config: PlannerConfig
    context: StackContext
    dwa: DWAPlanner
    global_path: Path
    margin: float
    offsets: FloatArray
    radius: float
    memory: EpisodeMemory

    def standing(self, obs: Observation) -> float: ...

    def stalled(self, obs: Observation) -> bool: ...

    def at_goal(self, obs: Observation) -> bool: ...

    def local_clearance(self, s_local: float, view: ObstacleView) -> float: ...


@dataclass(frozen=True)
class Situation:
    """What a recovery sees this cycle.

    Attributes:
        obs: The observation.
        view: The known obstacles.
        on_global: The robot's projection on the global path.
        on_local: Its projection on the path followed (avoidance-mode states), or ``None``.
        remaining: Arc length [m] of that path still ahead.
        exit_clear: The global path ahead is clear by the exit margin.
        subgoal: ``(2,)`` the failed replan's best sub-goal [m] (a back-off leans towards
            it), or ``None``.
    """

    obs: Observation
    view: ObstacleView
    on_global: Projection
    on_local: Projection | None = None
    remaining: float = float("inf")
    exit_clear: bool = False
    subgoal: FloatArray | None = None


@dataclass(frozen=True)
class Verdict:
    """A running recovery's verdict: its status and the replan to follow it, if any."""

    status: RecoveryStatus
    trigger: Trigger | None = None


class Recovery(Protocol):
    """A recovery behaviour; see the module docstring."""

    name: str
    state: PlannerState  # the state the layer is in while it runs

    def applies(self, host: Host, situation: Situation) -> bool: ...

    def start(self, host: Host, situation: Situation) -> Attempt | None: ...

    def step(self, host: Host, situation: Situation) -> Verdict: ...


class GoalApproach:
    """Drive straight to the goal when the global path will be used up short of it (the
    tracker stops at the path's end): within ``approach_distance`` of the end and more than
    half the goal tolerance beside the path (an avoidance that rejoined late), or past the
    end, if that straight path keeps the safety margin. A robot on the path just follows it
    to the goal. Runs in :attr:`PlannerState.APPROACH`; succeeds at the goal, fails when its
    path is blocked, left or leads nowhere (the nominal mode then stops at the goal or tries
    again after ``retry_period``)."""

    name = "approach"
    state = PlannerState.APPROACH

    def applies(self, host: Host, situation: Situation) -> bool:
        cfg, obs, gp = host.config, situation.obs, situation.on_global
        if not cfg.goal_approach or obs.time - host.memory.approach_at < cfg.retry_period:
            return False
        remaining = host.global_path.length - gp.s
        if remaining > cfg.approach_distance:
            return False
        if remaining > 1e-3 and not gp.distance > 0.5 * host.context.goal_tolerance:
            return False
        here = np.asarray(obs.pose[:2], dtype=float)
        return bool(np.all(np.isfinite(here))) and not host.at_goal(obs)

    def start(self, host: Host, situation: Situation) -> Attempt | None:
        obs = situation.obs
        here = np.asarray(obs.pose[:2], dtype=float)
        goal = host.context.goal_xy
        try:
            path = Path(np.vstack([here, goal]))
        except ValueError:  # at the goal to the last digit: nothing to approach
            return None
        s = np.append(np.arange(0.0, path.length, 0.05), path.length)
        clear, _ = path_clearance(path, s, situation.view, host.offsets, host.radius)
        if float(np.min(clear)) < host.margin:
            return None
        host.memory.approach_at = obs.time
        return Attempt(Outcome.APPROACH, path=path, subgoal=goal)

    def step(self, host: Host, situation: Situation) -> Verdict:
        cfg, lp = host.config, situation.on_local
        assert lp is not None
        if situation.remaining < APPROACH_DONE:
            return Verdict(RecoveryStatus.SUCCEEDED)
        if (
            lp.distance > cfg.replan_deviation
            or host.standing(situation.obs) >= cfg.stall_time
            or host.local_clearance(lp.s, situation.view) < 0.5 * host.margin
        ):
            return Verdict(RecoveryStatus.FAILED)
        return Verdict(RecoveryStatus.RUNNING)


class BackOff:
    """Back off along a short straight path out of the safety margin when replans keep
    finding no local path (``BACKOFF_AFTER_FAILURES`` in a row, the robot at rest: stuck for
    real, not a phantom return next to the robot for a cycle), at most every
    ``BACKOFF_INTERVAL``. Runs in :attr:`PlannerState.BACKOFF`: the path starts inside the
    margin on purpose, so it is not replanned for its clearance; it succeeds once used up
    (the layer replans from outside the margin unless the way is clear) and fails when the
    robot leaves it or stalls on it."""

    name = "backoff"
    state = PlannerState.BACKOFF
    outcome = Outcome.BACKOFF

    def applies(self, host: Host, situation: Situation) -> bool:
        obs, mem = situation.obs, host.memory
        at_rest = abs(float(obs.velocity[0])) < 0.02 and abs(float(obs.velocity[1])) < 0.05
        return (
            host.config.backoff
            and at_rest
            and mem.failed_in_a_row >= BACKOFF_AFTER_FAILURES
            and obs.time - mem.backoff_at >= BACKOFF_INTERVAL
        )

    def toward(self, host: Host, situation: Situation) -> FloatArray | None:
        """The point the back-off leans towards on a tie: the sub-goal."""
        return situation.subgoal

    def start(self, host: Host, situation: Situation) -> Attempt | None:
        toward = self.toward(host, situation)
        path = backoff_path(host, situation.obs, situation.view, toward)
        if path is None:  # outside the margin: standing for another reason
            return None
        host.memory.backoff_at = situation.obs.time
        host.memory.failures += 1
        return Attempt(self.outcome, path=path, subgoal=situation.subgoal)

    def step(self, host: Host, situation: Situation) -> Verdict:
        cfg, lp = host.config, situation.on_local
        assert lp is not None
        stalled = host.stalled(situation.obs)
        if lp.distance > cfg.replan_deviation:
            return Verdict(RecoveryStatus.FAILED, Trigger.DEVIATION)
        if situation.remaining < cfg.end_slack and not situation.exit_clear:
            return Verdict(RecoveryStatus.SUCCEEDED, Trigger.END_OF_LOCAL_PATH)
        if stalled:
            return Verdict(RecoveryStatus.FAILED, Trigger.STALLED)
        return Verdict(RecoveryStatus.RUNNING)


class Unstick(BackOff):
    """Back off when the robot has stood ``stall_time`` in nominal mode inside its safety
    margin, short of the goal: the global path ahead is clear, but the safety layer refuses
    every forward command (the robot ended an avoidance or an evasion beside an obstacle,
    off the path), so no replan would ever be asked for. Leans towards the global path 1 m
    ahead; runs like :class:`BackOff`."""

    name = "unstick"
    outcome = Outcome.UNSTICK

    def applies(self, host: Host, situation: Situation) -> bool:
        cfg, obs = host.config, situation.obs
        return not (
            not cfg.backoff
            or host.standing(obs) < cfg.stall_time
            or obs.time - host.memory.backoff_at < BACKOFF_INTERVAL
            or host.at_goal(obs)
        )

    def toward(self, host: Host, situation: Situation) -> FloatArray | None:
        path = host.global_path
        return np.asarray(path.point_at(min(situation.on_global.s + 1.0, path.length)), dtype=float)


def backoff_path(
    host: Host, obs: Observation, view: ObstacleView, subgoal: FloatArray | None
) -> Path | None:
    """A short straight path out of the safety margin, or ``None`` when the robot is
    outside it (or no direction gets out).

    The robot's footprint clearance [m] is ``c < margin + extra_margin``; the path is
    ``max(margin + extra_margin - c, end_slack) + 0.15`` m long, in the one of
    :data:`BACKOFF_DIRECTIONS` directions whose clearance never drops below ``c``
    along it and is largest at its end (ties: towards the sub-goal). The tracker
    turns onto it and drives it, then the layer replans from outside the margin.
    """
    keep = host.margin + host.dwa.config.generator.extra_margin
    here = np.asarray(obs.pose[:2], dtype=float)
    # the covering circles' reach from the centre: a bound at any heading
    reach = host.radius + float(np.max(np.linalg.norm(host.offsets, axis=1), initial=0.0))
    now = float(view.distance(here[None])[0]) - reach
    if not np.isfinite(now) or now >= keep:
        return None
    length = max(keep - max(now, 0.0), host.config.end_slack) + 0.15
    angles = np.linspace(-np.pi, np.pi, BACKOFF_DIRECTIONS, endpoint=False)
    dirs = np.column_stack([np.cos(angles), np.sin(angles)])
    steps = np.linspace(0.0, length, 8)[1:]
    pts = here[None, None, :] + steps[None, :, None] * dirs[:, None, :]  # (D, S, 2)
    clear = view.distance(pts) - reach  # (D, S)
    ok = np.all(clear >= now - 1e-3, axis=1)
    if not np.any(ok):
        return None
    end = np.where(ok, clear[:, -1], -np.inf)
    toward = np.zeros(len(angles))
    if subgoal is not None and np.all(np.isfinite(subgoal)):
        goal_dir = np.asarray(subgoal, dtype=float)[:2] - here
        n = float(np.linalg.norm(goal_dir))
        if n > 1e-9:
            toward = dirs @ (goal_dir / n)
    # the most clearance at the end (rounded to a centimetre), then towards the sub-goal
    k = int(np.lexsort((-toward, -np.round(end, 2)))[0])
    return Path(np.vstack([here, here + length * dirs[k]]))
