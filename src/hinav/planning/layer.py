"""The local planning layer of Algorithm 1: collision risk, modes, sub-goal, DWA local path.

Each control cycle the layer

1. reads the obstacles it knows (the latest scan plus the prior map);
2. checks the global path ahead for collision risk (:mod:`hinav.planning.risk`);
3. in nominal mode hands the global path to the tracker; when the path is blocked it
   switches to obstacle-avoidance mode: it picks a sub-goal on the global path
   (:mod:`hinav.planning.subgoal`), lets the DWA generate a local path to it
   (:meth:`~hinav.planning.dwa.DWAPlanner.generate_path`) and hands that to the tracker
   (a new reference version: the tracker resets its horizons, Algorithm 1 line 9);
4. in avoidance mode it keeps the local path and replans only when it is needed: the
   local path is blocked, the robot strayed from it, it is nearly used up while the global
   path is still blocked, or its clearance has dropped since it was planned because
   obstacles moved or came into view (at most every ``replan_period``) — never blindly
   every cycle;
5. returns to nominal mode once the robot is back on the global path (or at the end of
   the local path) and the way ahead is clear by a wider margin (hysteresis) and it has
   spent ``min_avoid_time`` in avoidance, so it does not chatter between modes.

When no local path reaches any sub-goal candidate and ``via_points`` is on (beyond the
paper, a property of the path generation that both planners share, so the baseline keeps
its fixed sub-goals and standard critics but is not crippled by the greedy search), the
layer tries
a detour through a via point: the DWA is greedy and cannot find an S-shaped way through a
gap on its own, so it is led to the point nearest the global path, beside the blocked
stretch, where the footprint fits with its margin, and from there to the sub-goal.
Failing that it keeps the best partial path if it makes progress and is collision-free,
otherwise it asks the tracker to stop (reference speed 0) and tries again after
``retry_period``.

``dwa`` is the paper's standard baseline (standard critics, fixed-interval sub-goal),
``improved-dwa`` the proposed planner (improved critics, adaptive sub-goal); the
``subgoal`` and ``dwa.critics`` parameters mix them for ablations.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from hinav._types import FloatArray
from hinav.core.geometry import wrap_angle
from hinav.core.observation import Observation
from hinav.core.path import Path, Projection, ProjectionTracker
from hinav.interfaces.types import Mode, PlanOutput, Reference, StackContext
from hinav.planning.config import PlannerConfig
from hinav.planning.dwa import DWAPlanner, LocalPathResult
from hinav.planning.perception import ObstacleView
from hinav.planning.risk import (
    ClearanceProfile,
    Risk,
    clearance_profile,
    path_clearance,
    risk_from_profile,
)
from hinav.planning.subgoal import SubgoalQuery, make_selector
from hinav.planning.tracking import MovingObstacleTracker


def _lateral_and_heading(path: Path, s: float, pose: FloatArray) -> tuple[float, float]:
    point = path.point_at(s)
    heading = float(path.heading_at(s))
    lateral = float(np.hypot(pose[0] - point[0], pose[1] - point[1]))
    return lateral, float(abs(wrap_angle(pose[2] - heading)))


class HierarchicalPlanner:
    """Algorithm 1's planning layer; see the module docstring.

    Args:
        name: Registered name (``dwa`` or ``improved-dwa``).
        config: Layer parameters.
        dwa: The DWA.
        subgoal: Name of the sub-goal rule.
        context: Robot, global path, goal, period, prior map.
    """

    def __init__(
        self, name: str, config: PlannerConfig, dwa: DWAPlanner, subgoal: str, context: StackContext
    ) -> None:
        self.name = name
        self.config = config
        self.via_points = config.via_points
        self.dwa = dwa
        self.selector = make_selector(subgoal, config.subgoal_params)
        self.context = context
        self.robot = context.robot
        self.speed = config.speed or self.robot.limits.max_speed
        self.margin = dwa.margin
        self.offsets, self.radius = self.robot.footprint.covering_circles()
        self.global_path = context.global_path
        self._gproj = ProjectionTracker()
        self._lproj = ProjectionTracker()
        self.movers = MovingObstacleTracker(config.tracking)
        self.reset(context.global_path)

    # ------------------------------------------------------------------ state
    def reset(self, global_path: Path) -> None:
        self.global_path = global_path
        self._gproj.reset()
        self._lproj.reset()
        self.movers.reset()
        self.mode = Mode.NOMINAL
        self.version = 0
        self.local: Path | None = None
        self.local_reached = False
        self.subgoal: FloatArray | None = None
        self.plan_time = -np.inf
        self.avoid_since = 0.0
        self.failed_at = -np.inf
        self.plan_clearance = float("inf")
        self.last_command = np.zeros(2)
        self.command_hint: FloatArray | None = None
        self.replans = 0
        self.failures = 0
        self._still_since = 0.0
        self._profile: ClearanceProfile | None = None
        self._profile_key: tuple[float, int] | None = None
        self._cycle = 0
        self._backing_off = False  # following a back-off path (see _backoff)
        self._failed_in_a_row = 0  # replans that found no local path since the last success
        self._backoff_at = -np.inf  # when the last back-off path was made [s]
        self._stopped = False
        self._approaching = False  # following a straight path to the goal (see _approach)
        self._approach_at = -np.inf  # when the last approach path was made [s]
        self._anchor: FloatArray | None = None  # the pose progress is measured from

    def moving_obstacles(self) -> MovingObstacleTracker | None:
        """The moving-obstacle tracker, when the layer tracks moving obstacles."""
        return self.movers if self.config.track_moving else None

    def _unmapped(self, view: ObstacleView) -> FloatArray:
        """The scan points not explained by the prior map (``tracking.prior_margin``)."""
        margin = self.config.tracking.prior_margin
        if (
            margin <= 0
            or view.prior is None
            or not view.prior.has_obstacles
            or not len(view.points)
        ):
            return view.points
        keep = np.asarray(view.prior.query(view.points)) > margin
        return view.points[keep]

    def _global_ref(self, speed: float | None = None) -> Reference:
        return Reference(
            path=self.global_path,
            kind="global",
            version=self.version,
            speed=self.speed if speed is None else speed,
            goal=self.context.goal_xy,
        )

    # ------------------------------------------------------------------ main
    def plan(self, obs: Observation, *, trace: bool = False) -> PlanOutput:
        cfg = self.config
        self._cycle += 1  # the clearance profile of the path ahead is computed once a cycle
        view = ObstacleView.from_scan(obs.scan, self.context.prior)
        moving = 0
        if cfg.track_moving:
            moving = len(
                self.movers.update(self._unmapped(view), obs.time, view.origin, obs.scan.range_max)
            )
            predicted = self.movers.predicted_points()
            if len(predicted):
                view = ObstacleView(
                    points=np.vstack([view.points, predicted]),
                    prior=view.prior,
                    time=view.time,
                    origin=view.origin,
                )
        gp = self._gproj.project(self.global_path, obs.pose, 0)
        risk = self._risk(gp.s, view, self.margin)
        info: dict[str, float | int | str] = {
            "blocked": int(risk.blocked),
            "s_global": gp.s,
            "moving_tracks": moving,
        }
        tr: dict[str, Any] | None = {} if trace else None
        if tr is not None:
            tr["risk"] = {
                "blocked": risk.blocked,
                "s_blocked": list(risk.s_blocked),
                "obstacle": risk.obstacle.tolist(),
                "min_clearance": risk.min_clearance,
            }
        self.last_command = np.asarray(obs.velocity, dtype=float)

        if self.mode is Mode.NOMINAL:
            if risk.blocked and obs.time - self.failed_at >= cfg.retry_period:
                self._replan(obs, view, gp.s, risk, "blocked", tr)
            elif risk.blocked:
                self._stopped = True
            else:
                self._stopped = False
                self._approach(obs, view, gp, tr)
                if self.mode is Mode.NOMINAL:
                    self._unstick(obs, view, gp.s, tr)
        else:
            self._avoidance_step(obs, view, gp.s, risk, tr)

        if self.mode is Mode.AVOIDANCE and self.local is not None and not self._stopped:
            ref = Reference(
                path=self.local,
                kind="local",
                version=self.version,
                speed=self.speed,
                goal=self.context.goal_xy,
                stop_at_end=not self.local_reached,
                command_hint=self.command_hint,
            )
        elif self._stopped:
            ref = self._global_ref(speed=0.0)
        else:
            ref = self._global_ref()
        state = "approach" if self._approaching else str(self.mode)  # approaching: avoidance
        info["planner_state"] = "stopped" if self._stopped else state
        info["replans"] = self.replans
        if tr is not None:
            tr["subgoal"] = None if self.subgoal is None else self.subgoal.tolist()
            tr["mode"] = str(self.mode)
            tr["stopped"] = self._stopped
        return PlanOutput(mode=self.mode, reference=ref, trace=tr, info=info)

    # ------------------------------------------------------------------ pieces
    def _risk(self, s: float, view: ObstacleView, threshold: float) -> Risk:
        """The collision risk ahead for ``threshold``; one clearance profile per cycle."""
        key = (s, self._cycle)
        if self._profile_key != key:
            self._profile = clearance_profile(
                self.global_path,
                s,
                view,
                self.offsets,
                self.radius,
                lookahead=self.config.lookahead,
            )
            self._profile_key = key
        assert self._profile is not None
        return risk_from_profile(
            self._profile,
            self.global_path,
            view,
            self.offsets,
            self.radius,
            threshold=threshold,
            lookahead=self.config.lookahead,
        )

    def _avoidance_step(
        self,
        obs: Observation,
        view: ObstacleView,
        s_global: float,
        risk: Risk,
        tr: dict[str, Any] | None,
    ) -> None:
        cfg = self.config
        clear = not self._risk(s_global, view, self.margin + cfg.exit_margin).blocked
        if self.local is None:  # stopped after a failed replan
            if clear:
                self._to_nominal()
            elif obs.time - self.failed_at >= cfg.retry_period:
                self._replan(obs, view, s_global, risk, "retry", tr)
            return
        lp = self._lproj.project(self.local, obs.pose, self.version)
        remaining = self.local.length - lp.s
        if self._approaching:
            self._approach_step(obs, view, lp, remaining)
            return
        lateral, heading = _lateral_and_heading(self.global_path, s_global, obs.pose)
        on_global = lateral <= cfg.exit_lateral and heading <= cfg.exit_heading
        dwell = obs.time - self.avoid_since >= cfg.min_avoid_time
        if clear and dwell and (on_global or remaining < cfg.end_slack):
            self._to_nominal()
            return
        moving = abs(float(obs.velocity[0])) > 0.02 or abs(float(obs.velocity[1])) > 0.05
        if moving:
            self._still_since = obs.time
        stalled = obs.time - self._still_since >= cfg.stall_time
        reason = None
        if lp.distance > cfg.replan_deviation:
            reason = "deviation"
        elif remaining < cfg.end_slack and not clear:
            reason = "end_of_local_path"
        elif stalled:
            reason = "stalled"  # standing on a local path that leads nowhere any more
        elif not self._backing_off:  # a back-off path starts inside the margin on purpose
            clearance = self._local_clearance(lp.s, view)
            if clearance < 0.5 * self.margin:
                reason = "local_path_blocked"
            elif (
                obs.time - self.plan_time >= cfg.replan_period
                and clearance < self.plan_clearance - cfg.moved_distance
            ):
                reason = "clearance_dropped"
        if (
            reason is not None
            and obs.time - self.failed_at >= cfg.retry_period
            and obs.time - self.plan_time >= cfg.min_replan_interval
        ):
            blocking = (
                risk if risk.blocked else self._risk(s_global, view, self.margin + cfg.exit_margin)
            )
            self._replan(obs, view, s_global, blocking, reason, tr)

    def _via_path(
        self, obs: Observation, view: ObstacleView, s_block: tuple[float, float], choice: Any
    ) -> tuple[LocalPathResult, int] | None:
        """A local path to the best sub-goal through a via point beside the blocked stretch."""
        path = self.global_path
        s_mid = 0.5 * (float(s_block[0]) + float(s_block[1]))
        centre = path.point_at(s_mid)
        heading = float(path.heading_at(s_mid))
        normal = np.array([-np.sin(heading), np.cos(heading)])
        offsets = np.arange(0.1, self.config.via_offsets + 1e-9, 0.1)
        offsets = np.concatenate([offsets, -offsets])
        cands = centre + offsets[:, None] * normal
        need = self.radius + self.margin + self.dwa.config.generator.extra_margin + 0.05
        clear = view.distance(cands)
        ok = clear >= need
        if not np.any(ok):
            return None
        order = np.argsort(np.abs(offsets[ok]) + 0.01 * (offsets[ok] < 0), kind="stable")
        points = cands[ok][order]
        tried = set()
        for via in points:
            side = float(np.sign(np.dot(via - centre, normal)))
            if side in tried:
                continue
            tried.add(side)
            first = self.dwa.generate_path(obs.pose, obs.velocity, via, view, self.last_command)
            if not first.reached:
                continue
            end = first.poses[-1]
            v_end = first.commands[-1] if len(first.commands) else obs.velocity
            second = self.dwa.generate_path(end, v_end, choice.points[0], view, v_end)
            if not second.reached:
                continue
            joined = LocalPathResult(
                status="reached",
                poses=np.vstack([first.poses, second.poses[1:]]),
                commands=np.vstack([first.commands, second.commands]),
                iterations=first.iterations + second.iterations,
                distance_to_goal=second.distance_to_goal,
                first=first.first,
            )
            return joined, 0
        return None

    def _to_nominal(self) -> None:
        self.mode = Mode.NOMINAL
        self.local = None
        self.subgoal = None
        self.command_hint = None
        self._stopped = False
        self._backing_off = False
        self._approaching = False
        self._anchor = None  # progress is measured afresh in nominal mode
        self.version += 1

    def _standing(self, obs: Observation) -> float:
        """How long [s] the robot has made no progress: moved less than
        :data:`STALL_DISTANCE` and turned less than :data:`STALL_TURN` (a yaw-rate jitter
        of a robot that goes nowhere does not count as motion); restarts with each path."""
        pose = np.asarray(obs.pose, dtype=float)
        if not np.all(np.isfinite(pose)):
            return 0.0  # no pose, no progress to judge (the safety layer stops the robot)
        a = self._anchor
        if (
            a is None
            or float(np.hypot(pose[0] - a[0], pose[1] - a[1])) > STALL_DISTANCE
            or abs(float(wrap_angle(pose[2] - a[2]))) > STALL_TURN
        ):
            self._anchor = pose.copy()
            self._still_since = obs.time
        return obs.time - self._still_since

    def _at_goal(self, obs: Observation) -> bool:
        """Within the goal tolerance of the goal (false for a non-finite pose)."""
        here = np.asarray(obs.pose[:2], dtype=float)
        return bool(
            float(np.linalg.norm(self.context.goal_xy - here)) <= self.context.goal_tolerance
        )

    def _approach(
        self, obs: Observation, view: ObstacleView, gp: Projection, tr: dict[str, Any] | None
    ) -> None:
        """Drive straight to the goal when the global path will be used up short of it
        (the tracker stops at the path's end): within ``approach_distance`` of the end and
        more than half the goal tolerance beside the path (an avoidance that rejoined
        late), or past the end, if that straight path keeps the safety margin. A robot on
        the path just follows it to the goal."""
        cfg = self.config
        if not cfg.goal_approach or obs.time - self._approach_at < cfg.retry_period:
            return
        remaining = self.global_path.length - gp.s
        if remaining > cfg.approach_distance:
            return
        if remaining > 1e-3 and not gp.distance > 0.5 * self.context.goal_tolerance:
            return
        here = np.asarray(obs.pose[:2], dtype=float)
        goal = self.context.goal_xy
        if not np.all(np.isfinite(here)) or self._at_goal(obs):
            return
        try:
            path = Path(np.vstack([here, goal]))
        except ValueError:  # at the goal to the last digit: nothing to approach
            return
        s = np.append(np.arange(0.0, path.length, 0.05), path.length)
        clear, _ = path_clearance(path, s, view, self.offsets, self.radius)
        if float(np.min(clear)) < self.margin:
            return
        self._approach_at = obs.time
        self._adopt(obs, view, path, False, goal, None)
        self._approaching = True
        if tr is not None:
            tr["approach"] = path.points.tolist()

    def _unstick(
        self, obs: Observation, view: ObstacleView, s_global: float, tr: dict[str, Any] | None
    ) -> None:
        """Back off when the robot has stood ``stall_time`` in nominal mode inside its
        safety margin, short of the goal: the global path ahead is clear, but the safety
        layer refuses every forward command (the robot ended an avoidance or an evasion
        beside an obstacle, off the path), so no replan would ever be asked for."""
        cfg = self.config
        if (
            not cfg.backoff
            or self._standing(obs) < cfg.stall_time
            or obs.time - self._backoff_at < BACKOFF_INTERVAL
            or self._at_goal(obs)
        ):
            return
        ahead = self.global_path.point_at(min(s_global + 1.0, self.global_path.length))
        path = self._backoff(obs, view, np.asarray(ahead, dtype=float))
        if path is None:  # outside the margin: standing for another reason
            return
        self._backoff_at = obs.time
        self.failures += 1
        self._adopt(obs, view, path, False, None, None, backing_off=True)
        if tr is not None:
            tr["unstick"] = path.points.tolist()

    def _approach_step(
        self, obs: Observation, view: ObstacleView, lp: Projection, remaining: float
    ) -> None:
        """Follow the approach path to its end; give it up when it is blocked, left or
        leads nowhere (the nominal mode then stops at the goal or tries again)."""
        cfg = self.config
        if (
            remaining < APPROACH_DONE
            or lp.distance > cfg.replan_deviation
            or self._standing(obs) >= cfg.stall_time
            or self._local_clearance(lp.s, view) < 0.5 * self.margin
        ):
            self._to_nominal()

    def _local_clearance(self, s_local: float, view: ObstacleView) -> float:
        """Smallest footprint clearance [m] along the local path ahead (look-ahead long)."""
        assert self.local is not None
        hi = min(self.local.length, s_local + self.config.lookahead)
        if not np.isfinite(s_local) or hi - s_local < 0.05:
            return float("inf")
        s = np.arange(s_local, hi, 0.05)
        clear, _ = path_clearance(self.local, s, view, self.offsets, self.radius)
        return float(np.min(clear))

    def _replan(
        self,
        obs: Observation,
        view: ObstacleView,
        s_global: float,
        risk: Risk,
        reason: str,
        tr: dict[str, Any] | None,
    ) -> None:
        cfg = self.config
        s_block = risk.s_blocked if risk.blocked else (s_global, s_global)
        obstacle = risk.obstacle if risk.blocked else obs.pose[:2]
        query = SubgoalQuery(
            path=self.global_path,
            s_robot=s_global,
            position=np.asarray(obs.pose[:2]),
            obstacle=np.asarray(obstacle),
            s_blocked=(float(s_block[0]), float(s_block[1])),
            view=view,
            free_distance=self.dwa.circle_radius + self.margin,
            offsets=self.offsets,
            radius=self.radius,
            margin=self.margin + self.dwa.config.generator.extra_margin,
            tail=cfg.join_length,
        )
        choice = self.selector.select(query)
        if choice.rule == "deferred":
            if tr is not None:
                tr["replan"] = {"reason": reason, "attempts": 0, **choice.trace()}
            if self.mode is Mode.AVOIDANCE and reason in ("end_of_local_path", "retry", "stalled"):
                self._to_nominal()  # the local path is used up: approach on the global path
            return  # obstacle still far and nothing feasible within the radius: come closer
        best: tuple[LocalPathResult, int] | None = None
        attempts = 0
        for i in range(min(len(choice.points), cfg.max_attempts)):
            attempts += 1
            res = self.dwa.generate_path(
                obs.pose, obs.velocity, choice.points[i], view, self.last_command
            )
            if res.reached:
                best = (res, i)
                break
            start_d = float(np.linalg.norm(choice.points[i] - obs.pose[:2]))
            progress = start_d - res.distance_to_goal
            driven = float(np.sum(np.linalg.norm(np.diff(res.poses[:, :2], axis=0), axis=1)))
            direct = progress > 0.3 and driven <= cfg.partial_detour * progress + 0.5
            if (
                cfg.accept_partial
                and direct
                and (best is None or res.distance_to_goal < best[0].distance_to_goal)
            ):
                best = (res, i)
        if (best is None or not best[0].reached) and self.via_points and len(choice.points):
            via = self._via_path(obs, view, s_block, choice)
            if via is not None:
                best = via
                attempts += 1
        if tr is not None:
            tr["replan"] = {"reason": reason, "attempts": attempts, **choice.trace()}
        self.replans += 1
        self.plan_time = obs.time
        at_rest = abs(float(obs.velocity[0])) < 0.02 and abs(float(obs.velocity[1])) < 0.05
        if (
            best is None
            and cfg.backoff
            and at_rest
            and self._failed_in_a_row >= BACKOFF_AFTER_FAILURES
            and obs.time - self._backoff_at >= BACKOFF_INTERVAL
        ):  # stuck for real (not a phantom return next to the robot for a cycle)
            backoff = self._backoff(obs, view, choice.best)
        else:
            backoff = None
        if backoff is not None:
            self._backoff_at = obs.time
            self.failures += 1
            self._adopt(obs, view, backoff, False, choice.best, None, backing_off=True)
            if tr is not None:
                tr["replan"]["status"] = "backoff"
                tr["local_path"] = backoff.points.tolist()
            return
        if best is None:
            self.failures += 1
            self._failed_in_a_row += 1
            self.failed_at = obs.time
            self.local = None
            self.subgoal = choice.best
            self._stopped = True
            if self.mode is Mode.NOMINAL:
                self.mode = Mode.AVOIDANCE
                self.avoid_since = obs.time
            if tr is not None:
                tr["replan"]["status"] = "failed"
            return
        res, i = best
        points = res.poses[:, :2]
        points = np.vstack([obs.pose[None, :2], points[1:]]) if len(points) > 1 else points
        reached = res.reached
        if reached and cfg.join_length > 0:
            s_sub = float(choice.s[i])
            if s_sub < self.global_path.length - 1e-6:
                tail = self.global_path.slice(s_sub, s_sub + cfg.join_length, spacing=0.05)
                points = np.vstack([points, tail.points[1:]])
        try:
            local = Path(points)
        except ValueError:  # a path of one point: the robot is at the sub-goal
            local = Path(np.vstack([points[:1], self.global_path.point_at(s_global + 0.1)[None]]))
        hint = res.commands[0].copy() if len(res.commands) else None
        self._adopt(obs, view, local, reached, np.asarray(choice.points[i]), hint)
        if tr is not None:
            tr["replan"]["status"] = res.status
            tr["replan"]["chosen"] = i
            tr["local_path"] = local.points.tolist()
            if res.first is not None:
                tr["dwa"] = res.first.trace()

    def _adopt(
        self,
        obs: Observation,
        view: ObstacleView,
        local: Path,
        reached: bool,
        subgoal: FloatArray | None,
        hint: FloatArray | None,
        *,
        backing_off: bool = False,
    ) -> None:
        """Follow ``local`` from now on (avoidance mode, a new reference version)."""
        self.local = local
        self.local_reached = reached
        self.plan_clearance = self._local_clearance(0.0, view)
        self.subgoal = subgoal
        self.command_hint = hint
        if self.mode is Mode.NOMINAL:
            self.avoid_since = obs.time
        self.mode = Mode.AVOIDANCE
        self._stopped = False
        self._backing_off = backing_off
        self._approaching = False
        self._failed_in_a_row = 0
        self._still_since = obs.time
        self._anchor = np.asarray(obs.pose, dtype=float).copy()
        self.version += 1

    def _backoff(
        self, obs: Observation, view: ObstacleView, subgoal: FloatArray | None
    ) -> Path | None:
        """A short straight path out of the safety margin, or ``None`` when the robot is
        outside it (or no direction gets out).

        The robot's footprint clearance [m] is ``c < margin + extra_margin``; the path is
        ``max(margin + extra_margin - c, end_slack) + 0.15`` m long, in the one of
        :data:`BACKOFF_DIRECTIONS` directions whose clearance never drops below ``c``
        along it and is largest at its end (ties: towards the sub-goal). The tracker
        turns onto it and drives it, then the layer replans from outside the margin.
        """
        keep = self.margin + self.dwa.config.generator.extra_margin
        here = np.asarray(obs.pose[:2], dtype=float)
        # the covering circles' reach from the centre: a bound at any heading
        reach = self.radius + float(np.max(np.linalg.norm(self.offsets, axis=1), initial=0.0))
        now = float(view.distance(here[None])[0]) - reach
        if not np.isfinite(now) or now >= keep:
            return None
        length = max(keep - max(now, 0.0), self.config.end_slack) + 0.15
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


STALL_DISTANCE = 0.05
"""[m] Moving less than this (and turning less than STALL_TURN) is standing."""
STALL_TURN = 0.2
"""[rad] See STALL_DISTANCE."""
APPROACH_DONE = 0.02
"""[m] An approach path is finished with this much of it left."""
BACKOFF_DIRECTIONS = 16
"""Directions a back-off path is tried in (evenly spaced)."""
BACKOFF_AFTER_FAILURES = 3
"""Failed replans in a row, the robot at rest, before a back-off is tried."""
BACKOFF_INTERVAL = 5.0
"""[s] Least time between two back-off paths."""
