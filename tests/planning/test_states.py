"""The planning layer's states: the pure transition function and the recoveries' contract."""

from __future__ import annotations

from dataclasses import FrozenInstanceError, replace

import numpy as np
import pytest

from hinav.core.lidar import Scan
from hinav.core.models import Footprint, Robot, Unicycle
from hinav.core.observation import Observation
from hinav.core.path import Path
from hinav.interfaces.registry import PLANNERS
from hinav.interfaces.types import Mode, StackContext
from hinav.planning.perception import ObstacleView
from hinav.planning.recoveries import (
    APPROACH_DONE,
    BACKOFF_AFTER_FAILURES,
    BACKOFF_INTERVAL,
    BackOff,
    GoalApproach,
    Situation,
    Unstick,
)
from hinav.planning.states import (
    Action,
    CycleFacts,
    Outcome,
    PlannerState,
    RecoveryStatus,
    Transition,
    TransitionName,
    Trigger,
    request,
    transition,
)
from hinav.scenario.stack import load_components

S, T, OC = PlannerState, TransitionName, Outcome
NOMINAL_MODE = (S.NOMINAL, S.HOLD)
FOLLOWING = (S.AVOIDANCE, S.BACKOFF)


# ------------------------------------------------------------------ the states


def test_each_state_belongs_to_one_mode_and_logs_its_old_label() -> None:
    modes = {s: s.mode for s in S}
    assert modes == {
        S.NOMINAL: Mode.NOMINAL,
        S.HOLD: Mode.NOMINAL,
        S.AVOIDANCE: Mode.AVOIDANCE,
        S.BACKOFF: Mode.AVOIDANCE,
        S.APPROACH: Mode.AVOIDANCE,
        S.STOPPED: Mode.AVOIDANCE,
    }
    labels = {s: s.label for s in S}
    assert labels == {
        S.NOMINAL: "nominal",
        S.HOLD: "stopped",
        S.AVOIDANCE: "avoidance",
        S.BACKOFF: "avoidance",
        S.APPROACH: "approach",
        S.STOPPED: "stopped",
    }
    assert all(type(s.label) is str for s in S)  # plain strings for the log's legend
    assert {s for s in S if s.follows_local} == {S.AVOIDANCE, S.BACKOFF, S.APPROACH}
    assert {s for s in S if s.stops} == {S.HOLD, S.STOPPED}


# ------------------------------------------------------------------ nominal mode


@pytest.mark.parametrize("state", NOMINAL_MODE)
def test_nominal_blocked_and_retry_due_asks_for_a_replan(state: PlannerState) -> None:
    facts = CycleFacts(blocked=True, retry_due=True)
    assert request(state, facts) == (Action.REPLAN, Trigger.BLOCKED)
    ends = {o: transition(state, replace(facts, outcome=o)) for o in (OC.LOCAL_PATH, OC.BACKOFF)}
    assert ends[OC.LOCAL_PATH] == Transition(S.AVOIDANCE, T.LOCAL_PATH)
    assert ends[OC.BACKOFF] == Transition(S.BACKOFF, T.BACKOFF)
    assert transition(state, replace(facts, outcome=OC.FAILED)) == (S.STOPPED, T.REPLAN_FAILED)
    # a deferred sub-goal keeps the state: the robot comes closer on its reference
    assert transition(state, replace(facts, outcome=OC.DEFERRED)) == (state, T.DEFERRED)


@pytest.mark.parametrize("state", NOMINAL_MODE)
def test_nominal_blocked_within_the_retry_period_holds(state: PlannerState) -> None:
    facts = CycleFacts(blocked=True, retry_due=False)
    assert request(state, facts).action is Action.NONE
    assert transition(state, facts) == (S.HOLD, T.HOLD)
    # the other facts do not matter in nominal mode
    noisy = replace(facts, exit_clear=True, rejoin=True, trigger=Trigger.DEVIATION)
    assert transition(state, noisy) == (S.HOLD, T.HOLD)


def test_nominal_clear_tries_the_recoveries() -> None:
    facts = CycleFacts(blocked=False, retry_due=False)
    for state in NOMINAL_MODE:
        assert request(state, facts) == (Action.RECOVER, None)
        assert transition(state, replace(facts, outcome=OC.APPROACH)) == (S.APPROACH, T.APPROACH)
        assert transition(state, replace(facts, outcome=OC.UNSTICK)) == (S.BACKOFF, T.UNSTICK)
    none = replace(facts, outcome=OC.NONE)
    assert transition(S.NOMINAL, none) == (S.NOMINAL, T.CLEAR)
    assert transition(S.HOLD, none) == (S.NOMINAL, T.UNBLOCKED)


def test_an_action_without_its_outcome_is_an_error() -> None:
    with pytest.raises(ValueError, match="replan"):
        transition(S.NOMINAL, CycleFacts(blocked=True))
    with pytest.raises(ValueError, match="recovery"):
        transition(S.NOMINAL, CycleFacts(blocked=False))
    with pytest.raises(ValueError, match="recovery"):  # a replan's outcome for a recovery
        transition(S.NOMINAL, CycleFacts(blocked=False, outcome=OC.LOCAL_PATH))


# ------------------------------------------------------------------ stopped


def test_stopped_returns_when_clear_retries_when_due_and_waits_otherwise() -> None:
    # clear by the exit margin: nominal, even with the retry due
    clear = CycleFacts(blocked=False, exit_clear=True, retry_due=True)
    assert request(S.STOPPED, clear).action is Action.NONE
    assert transition(S.STOPPED, clear) == (S.NOMINAL, T.CLEARED)
    wait = CycleFacts(blocked=True, exit_clear=False, retry_due=False)
    assert transition(S.STOPPED, wait) == (S.STOPPED, T.WAIT)
    retry = replace(wait, retry_due=True)
    assert request(S.STOPPED, retry) == (Action.REPLAN, Trigger.RETRY)
    assert transition(S.STOPPED, replace(retry, outcome=OC.FAILED)) == (S.STOPPED, T.REPLAN_FAILED)
    assert transition(S.STOPPED, replace(retry, outcome=OC.LOCAL_PATH)) == (
        S.AVOIDANCE,
        T.LOCAL_PATH,
    )
    # nothing to follow and no sub-goal: approach on the global path
    deferred = replace(retry, outcome=OC.DEFERRED)
    assert transition(S.STOPPED, deferred) == (S.NOMINAL, T.DEFERRED_REJOIN)


# ------------------------------------------------------------------ approach


def test_approach_ends_on_its_verdict_only() -> None:
    base = CycleFacts(blocked=True, exit_clear=False, rejoin=True, trigger=Trigger.STALLED)
    assert request(S.APPROACH, base).action is Action.NONE  # never replans
    ends = {
        v: transition(S.APPROACH, replace(base, recovery=v))
        for v in (*RecoveryStatus, None)  # type: ignore[misc]
    }
    assert ends == {
        RecoveryStatus.SUCCEEDED: (S.NOMINAL, T.APPROACH_DONE),
        RecoveryStatus.FAILED: (S.NOMINAL, T.APPROACH_ABANDONED),
        RecoveryStatus.RUNNING: (S.APPROACH, T.FOLLOW),
        None: (S.APPROACH, T.FOLLOW),
    }


# ------------------------------------------------------------------ following a path


@pytest.mark.parametrize("state", FOLLOWING)
def test_following_rejoins_before_anything_else(state: PlannerState) -> None:
    facts = CycleFacts(blocked=False, exit_clear=True, rejoin=True, trigger=Trigger.DEVIATION)
    assert request(state, facts).action is Action.NONE
    assert transition(state, facts) == (S.NOMINAL, T.REJOINED)
    assert transition(state, replace(facts, rejoin=False, trigger=None)) == (state, T.FOLLOW)


@pytest.mark.parametrize("state", FOLLOWING)
@pytest.mark.parametrize("trigger", list(Trigger))
def test_following_replans_on_a_trigger_when_due(state: PlannerState, trigger: Trigger) -> None:
    facts = CycleFacts(blocked=True, trigger=trigger, replan_due=True)
    assert request(state, facts) == (Action.REPLAN, trigger)
    assert transition(state, replace(facts, outcome=OC.LOCAL_PATH)) == (S.AVOIDANCE, T.LOCAL_PATH)
    assert transition(state, replace(facts, outcome=OC.BACKOFF)) == (S.BACKOFF, T.BACKOFF)
    assert transition(state, replace(facts, outcome=OC.FAILED)) == (S.STOPPED, T.REPLAN_FAILED)
    deferred = transition(state, replace(facts, outcome=OC.DEFERRED))
    used_up = trigger in (Trigger.END_OF_LOCAL_PATH, Trigger.STALLED, Trigger.RETRY)
    assert deferred == ((S.NOMINAL, T.DEFERRED_REJOIN) if used_up else (state, T.DEFERRED))
    # not due (retry or minimum replan interval): keep following
    assert request(state, replace(facts, replan_due=False)).action is Action.NONE
    assert transition(state, replace(facts, replan_due=False)) == (state, T.FOLLOW)


def test_transition_is_pure() -> None:
    facts = CycleFacts(blocked=True, trigger=Trigger.DEVIATION, outcome=OC.DEFERRED)
    first = transition(S.AVOIDANCE, facts)
    assert transition(S.AVOIDANCE, facts) == first
    assert facts == CycleFacts(blocked=True, trigger=Trigger.DEVIATION, outcome=OC.DEFERRED)
    with pytest.raises(FrozenInstanceError):
        facts.blocked = False  # type: ignore[misc]


# ------------------------------------------------------------------ recoveries

load_components()
PATH = Path(np.array([[0.0, 0.0], [20.0, 0.0]])).resample(0.05)
ROBOT = Robot(model=Unicycle(), footprint=Footprint.circle(0.15), safety_margin=0.1)


def planner(**params: object):  # type: ignore[no-untyped-def]
    ctx = StackContext(
        robot=ROBOT, global_path=PATH, goal=np.array([20.0, 0.0]), control_period=0.1
    )
    p = PLANNERS.get("improved-dwa")({"track_moving": False, **params}, ctx)
    p.reset(PATH)
    return p


def situation(
    pose: np.ndarray,
    points: np.ndarray,
    t: float,
    velocity: tuple[float, float] = (0.0, 0.0),
    local: Path | None = None,
    **kw: object,
) -> Situation:
    rel = points - pose[:2]
    ang = (np.arctan2(rel[:, 1], rel[:, 0]) - pose[2] + np.pi) % (2 * np.pi) - np.pi
    ranges = np.full(360, np.inf)
    idx = np.round((ang + np.pi) / (2 * np.pi / 360)).astype(int) % 360
    np.minimum.at(ranges, idx, np.linalg.norm(rel, axis=1))
    beams = np.linspace(-np.pi, np.pi, 360, endpoint=False)
    scan = Scan.from_arrays(ranges, beams, pose=pose, range_max=5.0, time=t)
    obs = Observation(time=t, pose=pose, velocity=np.array(velocity), scan=scan)
    lp = None if local is None else local.project(pose[:2])
    remaining = float("inf") if lp is None else local.length - lp.s  # type: ignore[union-attr]
    return Situation(
        obs=obs,
        view=ObstacleView.from_scan(scan),
        on_global=PATH.project(pose[:2]),
        on_local=lp,
        remaining=remaining,
        **kw,  # type: ignore[arg-type]
    )


def disc(center: tuple[float, float], radius: float) -> np.ndarray:
    a = np.linspace(0, 2 * np.pi, 200, endpoint=False)
    return np.array(center) + radius * np.stack([np.cos(a), np.sin(a)], axis=1)


def test_goal_approach_applies_starts_and_steps() -> None:
    p, rec = planner(), GoalApproach()
    far = disc((15.0, 2.0), 0.2)
    beside = situation(np.array([20.0, 0.4, 0.0]), far, 1.0)
    assert rec.applies(p, beside)
    # on the path short of its end, or at the goal: nothing to approach
    assert not rec.applies(p, situation(np.array([19.6, 0.0, 0.0]), far, 1.0))
    assert not rec.applies(p, situation(np.array([20.0, 0.1, 0.0]), far, 1.0))
    assert not rec.applies(planner(goal_approach=False), beside)
    attempt = rec.start(p, beside)
    assert attempt is not None and attempt.outcome is Outcome.APPROACH
    assert attempt.path is not None and not attempt.reached
    np.testing.assert_allclose(attempt.path.points, [[20.0, 0.4], [20.0, 0.0]])
    assert p.memory.approach_at == 1.0
    assert not rec.applies(p, replace(beside, obs=replace(beside.obs, time=1.2)))  # retry_period
    # blocked by a post between robot and goal: it does not start
    post = situation(np.array([20.0, 0.55, 0.0]), disc((20.0, 0.25), 0.05), 5.0)
    assert GoalApproach().start(planner(), post) is None

    p.memory.local = attempt.path
    path = attempt.path
    running = situation(np.array([20.0, 0.3, -np.pi / 2]), far, 1.1, local=path)
    assert rec.step(p, running).status is RecoveryStatus.RUNNING
    end = path.point_at(path.length - 0.5 * APPROACH_DONE)
    done = situation(np.array([*end, -np.pi / 2]), far, 1.2, local=path)
    assert rec.step(p, done).status is RecoveryStatus.SUCCEEDED
    left = situation(np.array([20.5, 0.3, 0.0]), far, 1.3, local=path)  # 0.5 m off it
    assert rec.step(p, left).status is RecoveryStatus.FAILED
    blocked = situation(np.array([20.0, 0.3, -np.pi / 2]), disc((20.0, 0.1), 0.05), 1.4, local=path)
    assert rec.step(p, blocked).status is RecoveryStatus.FAILED


BOX = np.array([[x, y] for x in np.linspace(0.6, 1.1, 26) for y in (-0.15, 0.35)])
BOX = np.vstack([BOX, [[x, y] for x in (0.6, 1.1) for y in np.linspace(-0.15, 0.35, 26)]])
INSIDE = np.array([0.44, -0.25, -0.48])  # 0.039 m of clearance from the box corner


def test_backoff_applies_after_failed_replans_at_rest_and_starts_out_of_the_margin() -> None:
    p, rec = planner(), BackOff()
    stuck = situation(INSIDE, BOX, 10.0, subgoal=np.array([2.0, 0.0]))
    assert not rec.applies(p, stuck)  # no failed replans yet
    p.memory.failed_in_a_row = BACKOFF_AFTER_FAILURES
    assert rec.applies(p, stuck)
    assert not rec.applies(p, situation(INSIDE, BOX, 10.0, velocity=(0.1, 0.0)))  # moving
    assert not rec.applies(planner(backoff=False), stuck)
    failures = p.memory.failures
    attempt = rec.start(p, stuck)
    assert attempt is not None and attempt.outcome is Outcome.BACKOFF
    assert attempt.path is not None
    np.testing.assert_allclose(attempt.path.start, INSIDE[:2])
    np.testing.assert_allclose(attempt.subgoal, [2.0, 0.0])
    assert p.memory.backoff_at == 10.0 and p.memory.failures == failures + 1
    later = replace(stuck, obs=replace(stuck.obs, time=10.0 + 0.5 * BACKOFF_INTERVAL))
    assert not rec.applies(p, later)  # at most one back-off per interval
    # far from everything there is nothing to back off from
    assert rec.start(p, situation(np.array([5.0, 0.0, 0.0]), BOX, 20.0)) is None


def test_backoff_step_names_the_replan_that_follows() -> None:
    p, rec = planner(), BackOff()
    path = Path(np.array([[0.0, 1.0], [0.6, 1.0]]))
    p.memory.local = path
    p.memory.still_since = 0.0
    here = np.array([0.1, 1.0, 0.0])
    moving = (0.2, 0.0)
    run = rec.step(p, situation(here, BOX, 0.5, velocity=moving, local=path))
    assert run.status is RecoveryStatus.RUNNING and run.trigger is None
    off = rec.step(p, situation(np.array([0.3, 1.5, 0.0]), BOX, 0.6, velocity=moving, local=path))
    assert off.status is RecoveryStatus.FAILED and off.trigger is Trigger.DEVIATION
    near_end = np.array([0.4, 1.0, 0.0])  # 0.2 m left: used up
    out = rec.step(p, situation(near_end, BOX, 0.7, velocity=moving, local=path))
    assert out.status is RecoveryStatus.SUCCEEDED and out.trigger is Trigger.END_OF_LOCAL_PATH
    cleared = situation(near_end, BOX, 0.7, velocity=moving, local=path, exit_clear=True)
    assert rec.step(p, cleared).status is RecoveryStatus.RUNNING  # the layer rejoins instead
    stalled = rec.step(p, situation(here, BOX, 0.8 + p.config.stall_time, local=path))
    assert stalled.status is RecoveryStatus.FAILED and stalled.trigger is Trigger.STALLED


def test_unstick_applies_after_standing_inside_the_margin() -> None:
    p, rec = planner(), Unstick()
    post = disc((1.0, 0.55), 0.05)
    pose = np.array([1.0, 0.3, 0.0])
    assert not rec.applies(p, situation(pose, post, 0.0))  # starts the standing timer
    assert not rec.applies(p, situation(pose, post, 0.5 * p.config.stall_time))
    standing = situation(pose, post, p.config.stall_time)
    assert rec.applies(p, standing)
    attempt = rec.start(p, standing)
    assert attempt is not None and attempt.outcome is Outcome.UNSTICK
    assert attempt.path is not None and attempt.subgoal is None
    gained = np.linalg.norm(attempt.path.end - [1.0, 0.55]) - np.linalg.norm(pose[:2] - [1.0, 0.55])
    assert gained > 0.05
    assert rec.state is S.BACKOFF
    # standing outside the margin is standing for another reason
    q = planner()
    assert not q.memory.failures
    far = np.array([5.0, 0.0, 0.0])
    rec.applies(q, situation(far, post, 0.0))
    away = situation(far, post, 2 * q.config.stall_time)
    assert rec.applies(q, away) and rec.start(q, away) is None
    assert q.memory.failures == 0
