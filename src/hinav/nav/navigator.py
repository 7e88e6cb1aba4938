"""Algorithm 1's loop: the planning layer chooses the reference, the tracker follows it.

Each control cycle (SPEC section 0):

1. the planning layer evaluates the collision risk on the global path ahead and, in
   obstacle-avoidance mode, picks a sub-goal and generates a local path with the DWA;
2. the tracker follows the reference it was handed (global or local path), resetting its
   horizons when a new reference arrives (Algorithm 1, line 9);
3. beyond the paper, the safety layer (:mod:`hinav.nav.safety`, when the stack has one)
   checks the tracker's command over its stopping distance and slows or stops it, and
   monitors the inputs for faults. Once it reports a fault (:attr:`CycleResult.fault`)
   every command is a stop; an observation whose pose or velocity is not finite is never
   handed to the planner or the tracker. The navigator shares the planning layer's
   moving obstacles (:meth:`~hinav.interfaces.types.PlanningLayer.moving_obstacles`)
   with the safety layer, which otherwise tracks its own.

Beyond the paper, with a :class:`~hinav.nav.replanning.GlobalReplanner` (``replanning:``,
off by default) each cycle starts by applying the scan to the rolling costmap and, when a
replan is due (periodically, or because the planning layer reported the global path
blocked the cycle before), planning the global path again; an adopted path is handed to
the planning layer before it plans (:attr:`Navigator.global_path` and
:attr:`Navigator.global_version` follow it).

The navigator is pure computation: it never touches the simulator.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from hinav._types import FloatArray
from hinav.core.observation import Observation
from hinav.core.path import Path
from hinav.interfaces.planning import ReferenceKind
from hinav.interfaces.types import (
    Mode,
    PlanningLayer,
    PlanOutput,
    Reference,
    Tracker,
    TrackerOutput,
)
from hinav.nav.deadlines import CycleBudget
from hinav.nav.replanning import GlobalReplanner
from hinav.nav.safety import Fault, SafetyLayer


@dataclass
class CycleResult:
    """One control cycle of the navigator.

    Attributes:
        command: ``(2,)`` the command sent to the robot (v [m/s], omega [rad/s]).
        plan: The planning layer's output (mode, reference, trace).
        tracker: The tracker's output (its command and info).
        info: Scalars for the log from both layers (and the safety layer's).
        fault: The fault the safety layer detected (this cycle or before), or ``None``:
            the command is a stop and the episode should end once the robot is at rest.
        stage_timing: ``<stage>_ms`` wall-clock times [ms] of the stages and their
            overruns of the :class:`~hinav.nav.deadlines.CycleBudget` (0/1).
    """

    command: FloatArray
    plan: PlanOutput
    tracker: TrackerOutput
    info: dict[str, float | int | str] = field(default_factory=dict)
    fault: Fault | None = None

    stage_timing: dict[str, float] = field(default_factory=dict)

    @property
    def timing(self) -> dict[str, float]:
        """The components' and the stages' wall-clock measurements [ms] and deadline
        overruns (0/1) (kept out of the log)."""
        return {**self.tracker.timing, **self.stage_timing}

    @property
    def mode(self) -> Mode:
        return self.plan.mode

    @property
    def reference(self) -> Reference:
        return self.plan.reference


class Navigator:
    """Runs the planning layer and the tracker each cycle.

    Args:
        planner: The local planning layer.
        tracker: The tracking controller.
        global_path: The global path.
        safety: The safety layer run after the tracker, or ``None`` (the bare stack).
        budget: The cycle's and the stages' wall-clock budgets (overruns are counted).
        replanner: The global replanning on the rolling costmap, or ``None`` (the path
            is planned once).
    """

    def __init__(
        self,
        planner: PlanningLayer,
        tracker: Tracker,
        global_path: Path,
        safety: SafetyLayer | None = None,
        budget: CycleBudget | None = None,
        replanner: GlobalReplanner | None = None,
    ) -> None:
        self.budget = budget if budget is not None else CycleBudget()
        self.planner = planner
        self.tracker = tracker
        self.initial_path = global_path
        self.safety = safety
        self.replanner = replanner
        self.reset()

    def reset(self) -> None:
        self.global_path = self.initial_path
        self.global_version = 0
        """Increases with every global path adopted by a replan."""
        self._blocked = False
        if self.replanner is not None:
            self.replanner.reset()
        self.planner.reset(self.global_path)
        self.tracker.reset()
        if self.safety is not None:
            movers = self.planner.moving_obstacles()
            if movers is not None:  # the planner's tracker, updated as it plans
                self.safety.share_movers(movers)
            self.safety.reset()
        self._last_plan: PlanOutput | None = None

    def step(self, obs: Observation, *, trace: bool = False) -> CycleResult:
        """Plan and track for one cycle; ``trace`` asks the planner for its decision trace."""
        safety = self.safety
        clock = time.perf_counter
        t0 = clock()
        self._replan_timing: dict[str, float] = {}
        usable = bool(np.all(np.isfinite(obs.pose)) and np.all(np.isfinite(obs.velocity)))
        if safety is not None and (safety.faulted or not usable):
            plan, out = self._idle(trace)  # nothing to plan on: the safety layer stops
            tr = t1 = t2 = clock()
        else:
            replan = self._replan(obs) if self.replanner is not None else None
            tr = clock()  # the global replan is timed apart (costmap_ms, global_plan_ms)
            plan = self.planner.plan(obs, trace=trace)
            t1 = clock()
            self._blocked = bool(plan.info.get("blocked", 0))
            if replan is not None:
                plan.info.update(replan[0])
                if plan.trace is not None and replan[1] is not None:
                    plan.trace["global_replan"] = replan[1]
            out = self.tracker.track(obs, plan.reference)
            t2 = clock()
            self._last_plan = plan
        command = np.asarray(out.command, dtype=float)
        info: dict[str, float | int | str] = {}
        info.update(plan.info)
        info.update(out.info)
        fault = None
        if safety is not None:
            verdict = safety.guard(obs, command, out.info)
            command = verdict.command
            info.update(verdict.info())
            fault = verdict.fault
        t3 = clock()
        stages = {"plan": 1e3 * (t1 - tr), "track": 1e3 * (t2 - t1), "safety": 1e3 * (t3 - t2)}
        timing = {f"{k}_ms": v for k, v in stages.items()}
        timing.update(self.budget.overruns(stages, 1e3 * (t3 - t0)))
        timing.update(self._replan_timing)
        return CycleResult(
            command=command, plan=plan, tracker=out, info=info, fault=fault, stage_timing=timing
        )

    def _replan(self, obs: Observation) -> tuple[dict[str, float | int | str], Any]:
        """Update the rolling costmap, replan if due and adopt the new path if it wins;
        the log's scalars and the trace of a replan that ran (else ``None``)."""
        replanner = self.replanner
        assert replanner is not None
        event, self._replan_timing = replanner.step(
            obs, self.global_path, self.global_version, self._blocked
        )
        if event is not None and event.adopted:
            assert event.path is not None
            self.global_path = event.path
            self.global_version += 1
            self.planner.set_global_path(event.path, obs)
        stats = replanner.stats
        info: dict[str, float | int | str] = {
            "global_plans": stats.plans,
            "global_replans": stats.adopted,
        }
        return info, None if event is None else event.trace()

    def _idle(self, trace: bool) -> tuple[PlanOutput, TrackerOutput]:
        """The last plan (or a stop on the global path) and a zero tracker output."""
        plan = self._last_plan
        if plan is None:
            ref = Reference(
                path=self.global_path,
                kind=ReferenceKind.GLOBAL,
                version=0,
                speed=0.0,
                goal=np.asarray(self.global_path.end, dtype=float),
            )
            plan = PlanOutput(mode=Mode.NOMINAL, reference=ref)
        plan = PlanOutput(
            mode=plan.mode, reference=plan.reference, trace={} if trace else None, info={}
        )
        return plan, TrackerOutput(command=np.zeros(2))

    def describe(self) -> dict[str, Any]:
        out = {"planner": self.planner.name, "tracker": self.tracker.name}
        if self.safety is not None:
            out["safety"] = self.safety.name
        return out
