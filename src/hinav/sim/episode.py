"""Run one episode: a scenario, a navigation stack, a seed -> log, metrics, trace.

The log's pose, velocity, tracking errors and clearance are the robot's true ones (the
simulator's); with faults configured the pose the stack was given is logged too
(``est_x``, ``est_y``, ``est_yaw``) with the faults of each cycle (``fault_*``); with people
in the world their positions and velocities are logged too (``person<i>_x``, ...). When the
stack's safety layer reports a fault, its stop commands are applied until the robot is at
rest and the episode ends with the fault's status (``sensor_fault``, ...).
"""

from __future__ import annotations

import time as _time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import numpy as np

from hinav._types import FloatArray
from hinav.config import MAX_SEED
from hinav.core.path import Path, ProjectionTracker
from hinav.errors import InputError
from hinav.interfaces.types import Mode
from hinav.nav.navigator import CycleResult, Navigator
from hinav.scenario.spec import Scenario
from hinav.scenario.stack import build_navigator, chosen_names, resolve_global_path
from hinav.sim.log import EpisodeLog, LogRecorder
from hinav.sim.metrics import episode_metrics
from hinav.sim.observe import CycleFrame, CycleObserver
from hinav.sim.simulator import Simulator, Status

FAULT_STOP_TIMEOUT = 15.0
"""[s] after a detected fault the episode ends at the latest (normally once at rest)."""


@dataclass
class EpisodeResult:
    """Everything one episode produced.

    Attributes:
        status: How the episode ended (a :class:`~hinav.sim.simulator.Status`, a ``str``).
        metrics: The metrics dict (``metrics.json``).
        log: The per-cycle log.
        global_path: The global path that was followed.
        trace: Per-cycle decision traces (only when requested).
        final_pose: ``(3,)`` pose at the end.
        planner, controller: Names of the components.
    """

    status: Status
    metrics: dict[str, Any]
    log: EpisodeLog
    global_path: Path
    final_pose: FloatArray
    planner: str
    controller: str
    seed: int
    trace: list[dict[str, Any]] | None = None
    local_paths: list[tuple[float, FloatArray]] = field(default_factory=list)

    @property
    def success(self) -> bool:
        return self.status is Status.SUCCEEDED


def run_episode(
    scenario: Scenario,
    *,
    planner: str | None = None,
    controller: str | None = None,
    planner_params: dict[str, Any] | None = None,
    controller_params: dict[str, Any] | None = None,
    seed: int | None = None,
    trace: bool = False,
    on_cycle: Callable[[float], None] | None = None,
    observers: Sequence[CycleObserver] = (),
) -> EpisodeResult:
    """Simulate ``scenario`` with the named stack until it ends.

    Args:
        scenario: The scenario.
        planner: Planning layer name (default: the scenario's, else the stack default).
        controller: Tracker name (same rule).
        planner_params: Overrides of the planner's parameters.
        controller_params: Overrides of the tracker's parameters.
        seed: Random seed (default: the scenario's ``seed``).
        trace: Record the per-cycle decision trace.
        on_cycle: Called with the simulation time after every cycle (progress bars).
        observers: Shown every cycle once it is logged, in order (a live viewer, a
            pacer: :mod:`hinav.sim.observe`); they do not change the episode.
    """
    seed = scenario.spec.seed if seed is None else int(seed)
    if not 0 <= seed <= MAX_SEED:  # numpy's SeedSequence takes non-negative integers only
        raise InputError(f"must be an integer from 0 to 2**63 - 1, got {seed}", field="seed")
    p_name, c_name = chosen_names(scenario, planner, controller)
    global_path = resolve_global_path(scenario)
    nav = build_navigator(
        scenario,
        planner=p_name,
        controller=c_name,
        planner_params=planner_params,
        controller_params=controller_params,
        global_path=global_path,
        seed=seed,
    )
    sim = Simulator(scenario)
    obs, _ = sim.reset(seed=seed)
    # the planner traces when asked to or when an observer shows what only the trace has
    plan_trace = trace or any(o.wants_trace for o in observers)
    for observer in observers:
        observer.on_start(scenario, global_path)
    recorder = LogRecorder()
    ref_proj = ProjectionTracker()
    global_proj = ProjectionTracker()
    traces: list[dict[str, Any]] | None = [] if trace else None
    local_paths: list[tuple[float, FloatArray]] = []
    odometer = 0.0
    last_version = -1
    faults = sim.faults
    fail_next = getattr(nav.tracker, "fail_next", None)
    while True:
        if faults.tracker_failures(obs.time) and fail_next is not None:
            fail_next(1)  # an injected MPC failure or deadline miss, through the tracker's hook
        t0 = _time.perf_counter()
        cycle = nav.step(obs, trace=plan_trace)
        control_ms = 1e3 * (_time.perf_counter() - t0)
        ref = cycle.reference
        new_local = ref.kind == "local" and ref.version != last_version
        if new_local:
            local_paths.append((obs.time, ref.path.points.copy()))
        last_version = ref.version
        row = _row(
            obs.time, sim.pose, sim.velocity, cycle, ref_proj, global_proj, nav.global_path,
            nav.global_version, sim.clearance(),
        )  # fmt: skip
        row.update(faults.cycle_info())
        if sim.crowd is not None:
            row.update(sim.crowd.log_row())
        row.update(cycle.info)
        recorder.add(row, {"control_ms": control_ms, **cycle.timing})
        if traces is not None:
            entry = {"t": obs.time, "mode": str(cycle.mode), **(cycle.plan.trace or {})}
            entry["command"] = cycle.command.tolist()
            entry["tracker"] = {**cycle.tracker.info, **cycle.timing}
            if cycle.tracker.prediction is not None:
                entry["prediction"] = cycle.tracker.prediction.tolist()
            traces.append(entry)
        if observers:
            frame = CycleFrame(
                row=MappingProxyType(row), observation=obs, cycle=cycle, new_local_path=new_local
            )
            for observer in observers:
                observer.on_cycle(frame)
        sim.set_yielding(cycle.info.get("planner_state") == "yield")
        if sim.status is not Status.RUNNING:
            break  # yielded for longer than sim.progress.max_yield
        prev = sim.pose[:2].copy()
        obs, _, terminated, truncated, _info = sim.step(cycle.command)
        odometer += float(np.linalg.norm(sim.pose[:2] - prev))
        if on_cycle is not None:
            on_cycle(sim.time)
        if terminated or truncated:
            break
        fault = cycle.fault
        if fault is not None and (
            bool(np.all(np.abs(sim.velocity) < 1e-9)) or sim.time - fault.time >= FAULT_STOP_TIMEOUT
        ):  # stopped safely on a detected fault: the episode ends with its status
            sim.end_episode(Status(str(fault.kind)), fault.reason)
            break
    status = sim.status
    meta = {
        "scenario": scenario.name,
        "planner": p_name,
        "controller": c_name,
        "seed": seed,
        "status": status,
        "collision_reason": sim.collision_reason,
        "final_pose": sim.pose.tolist(),
        "safety_enabled": nav.safety is not None,
    }
    if sim.end_reason:
        meta["end_reason"] = sim.end_reason
    if sim.crowd is not None:
        meta["people"] = list(sim.crowd.names)
    if faults.active:
        meta["faults"] = scenario.spec.faults.model_dump(mode="json")
    log = recorder.build(meta)
    metrics = episode_metrics(
        log,
        status=status,
        time_s=sim.time,
        path_length_m=odometer,
        safety_distance=scenario.robot.safety_margin,
        control_period=scenario.spec.sim.control_period,
        goal=(float(scenario.spec.goal[0]), float(scenario.spec.goal[1])),
        goal_tolerance=scenario.spec.sim.goal_tolerance,
    )
    metrics.update(
        {"scenario": scenario.name, "planner": p_name, "controller": c_name, "seed": seed}
    )
    if sim.collision_reason:
        metrics["collision_reason"] = sim.collision_reason
    metrics["safety_enabled"] = nav.safety is not None
    if nav.replanner is not None:
        stats = nav.replanner.stats
        metrics["global_plans"] = stats.plans
        metrics["global_replans"] = stats.adopted
    if sim.end_reason:
        metrics["end_reason"] = sim.end_reason
    if faults.active:
        metrics["faults"] = ",".join(scenario.spec.faults.kinds())
    return EpisodeResult(
        status=status,
        metrics=metrics,
        log=log,
        global_path=global_path,
        final_pose=sim.pose.copy(),
        planner=p_name,
        controller=c_name,
        seed=seed,
        trace=traces,
        local_paths=local_paths,
    )


def _row(
    time: float,
    pose: FloatArray,
    velocity: FloatArray,
    cycle: CycleResult,
    ref_proj: ProjectionTracker,
    global_proj: ProjectionTracker,
    global_path: Path,
    global_version: int,
    clearance: float,
) -> dict[str, float | int | str]:
    """The log row of one cycle at the robot's true ``pose`` (3,) and ``velocity`` (2,);
    ``gref``/``gerr`` against the global path followed then (``global_version``)."""
    ref = cycle.reference
    gp = global_proj.project(global_path, pose, global_version)
    rp = gp if ref.kind == "global" else ref_proj.project(ref.path, pose, ref.version)
    return {
        "t": time,
        "x": pose[0],
        "y": pose[1],
        "yaw": pose[2],
        "v": velocity[0],
        "omega": velocity[1],
        "cmd_v": cycle.command[0],
        "cmd_omega": cycle.command[1],
        "mode": 1.0 if cycle.mode is Mode.AVOIDANCE else 0.0,
        "ref_local": 1.0 if ref.kind == "local" else 0.0,
        "ref_version": float(ref.version),
        "ref_x": rp.point[0],
        "ref_y": rp.point[1],
        "err_x": pose[0] - rp.point[0],
        "err_y": pose[1] - rp.point[1],
        "gref_x": gp.point[0],
        "gref_y": gp.point[1],
        "gerr_x": pose[0] - gp.point[0],
        "gerr_y": pose[1] - gp.point[1],
        "clearance": clearance,
    }


__all__ = ["EpisodeResult", "Navigator", "run_episode"]
