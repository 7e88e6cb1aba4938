"""The planning layer's states and its transition function.

Algorithm 1 has two modes, nominal (track the global path) and avoidance (track a local
path). The layer refines them into the states of :class:`PlannerState`; each state
belongs to one mode (:attr:`PlannerState.mode`, the log's ``mode`` column), and what the
log calls the planner state (``planner_state``: ``nominal``, ``avoidance``, ``approach``,
``stopped``) is :attr:`PlannerState.label`.

Each cycle the layer gathers the facts of the cycle (:class:`CycleFacts`: the risk verdict
on the global path, the timers, whether the robot is back on the global path, why the path
it follows needs replacing, a recovery's verdict), asks :func:`request` which action the
state calls for (nothing, a replan, or trying the nominal recoveries), runs it, and passes
the facts with the action's :class:`Outcome` to :func:`transition`, which names the next
state and the transition that fired. Both functions are pure: the same state and facts give
the same answer, and neither touches the layer.

============  =================  ========================================================
state         on                 next state (transition)
============  =================  ========================================================
NOMINAL,      blocked, retry due replan: AVOIDANCE (``local_path``), BACKOFF (``backoff``),
HOLD                             STOPPED (``replan_failed``), unchanged (``deferred``)
              blocked            HOLD (``hold``): stop on the global path
              clear              APPROACH (``approach``), BACKOFF (``unstick``), else
                                 NOMINAL (``clear``, or ``unblocked`` from HOLD)
any           replan pending     unchanged (``planning``): the replan used up the cycle's
                                 budget (``search_budget``) and goes on next cycle
STOPPED       exit margin clear  NOMINAL (``cleared``)
              retry due          replan (trigger ``retry``), a deferral returns NOMINAL
APPROACH      verdict            NOMINAL (``approach_done`` / ``approach_abandoned``)
AVOIDANCE,    rejoined           NOMINAL (``rejoined``)
BACKOFF       trigger, replan    replan; a deferral returns NOMINAL when the path is used
              due                up (``end_of_local_path``, ``stalled``)
============  =================  ========================================================
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any, NamedTuple

import numpy as np

from hinav._types import FloatArray
from hinav.core.path import Path
from hinav.interfaces.types import Mode
from hinav.planning.risk import ClearanceProfile
from hinav.planning.search import BudgetedSearch


class PlannerState(StrEnum):
    """What the planning layer is doing."""

    NOMINAL = "nominal"  # tracking the global path
    HOLD = "hold"  # nominal mode, the path blocked, waiting to retry: stop on the global path
    AVOIDANCE = "avoidance"  # following a local path of the DWA to a sub-goal
    BACKOFF = "backoff"  # following a short back-off path out of the safety margin
    APPROACH = "approach"  # following a straight path to the goal
    STOPPED = "stopped"  # avoidance mode, no local path after a failed replan: stop, retry

    @property
    def mode(self) -> Mode:
        """Algorithm 1's mode of this state."""
        return Mode.NOMINAL if self in (PlannerState.NOMINAL, PlannerState.HOLD) else Mode.AVOIDANCE

    @property
    def follows_local(self) -> bool:
        """Whether the reference is the layer's own path (local, back-off or approach)."""
        return self in (PlannerState.AVOIDANCE, PlannerState.BACKOFF, PlannerState.APPROACH)

    @property
    def stops(self) -> bool:
        """Whether the reference is the global path at speed 0."""
        return self in (PlannerState.HOLD, PlannerState.STOPPED)

    @property
    def label(self) -> str:
        """The ``planner_state`` log column: ``nominal``, ``avoidance``, ``approach`` or
        ``stopped`` (a back-off is an avoidance)."""
        if self.stops:
            return "stopped"
        if self is PlannerState.APPROACH:
            return "approach"
        return str(self.mode)


class Trigger(StrEnum):
    """Why a replan is asked for (the trace's ``replan.reason``)."""

    BLOCKED = "blocked"  # nominal: the global path ahead is blocked
    RETRY = "retry"  # stopped: the retry period since the failed replan has passed
    DEVIATION = "deviation"  # the robot strayed from the local path
    END_OF_LOCAL_PATH = "end_of_local_path"  # nearly used up, the global path still blocked
    STALLED = "stalled"  # standing on a local path that leads nowhere any more
    LOCAL_PATH_BLOCKED = "local_path_blocked"  # an obstacle on the local path ahead
    CLEARANCE_DROPPED = "clearance_dropped"  # obstacles moved or came into view


class Action(StrEnum):
    """What a state asks the layer to do this cycle."""

    NONE = "none"
    REPLAN = "replan"  # select a sub-goal and generate a local path to it
    RECOVER = "recover"  # try the nominal recoveries in order (goal approach, unstick)


class Outcome(StrEnum):
    """What this cycle's action produced (``failed``/``backoff``: the trace's replan status)."""

    LOCAL_PATH = "local_path"  # a replan made a local path
    BACKOFF = "backoff"  # a replan found none and a back-off path was started
    FAILED = "failed"  # a replan found no path
    DEFERRED = "deferred"  # the sub-goal selection deferred: no sub-goal yet
    PENDING = "pending"  # the replan used up this cycle's budget: it goes on next cycle
    APPROACH = "approach"  # the goal approach started
    UNSTICK = "unstick"  # the nominal back-off started
    NONE = "none"  # no recovery applied


class RecoveryStatus(StrEnum):
    """A running recovery's verdict on a cycle (nav2's behaviour status)."""

    RUNNING = "running"
    SUCCEEDED = "succeeded"
    FAILED = "failed"


class TransitionName(StrEnum):
    """The transition that fired (the trace's ``transition``)."""

    CLEAR = "clear"  # nominal, way clear: keep tracking the global path
    UNBLOCKED = "unblocked"  # hold -> nominal
    HOLD = "hold"  # blocked within the retry period: stop on the global path
    LOCAL_PATH = "local_path"  # a replan made a local path
    BACKOFF = "backoff"  # a replan found none: back off
    REPLAN_FAILED = "replan_failed"  # a replan found no path: stop
    DEFERRED = "deferred"  # no sub-goal yet: keep the reference
    DEFERRED_REJOIN = "deferred_rejoin"  # no sub-goal and the local path used up: nominal
    PLANNING = "planning"  # the replan goes on next cycle: keep the reference
    APPROACH = "approach"  # the goal approach started
    UNSTICK = "unstick"  # the nominal back-off started
    CLEARED = "cleared"  # stopped, exit margin clear: nominal
    WAIT = "wait"  # stopped, retry period not over
    APPROACH_DONE = "approach_done"  # the approach path is used up
    APPROACH_ABANDONED = "approach_abandoned"  # blocked, left or stalled on the approach
    REJOINED = "rejoined"  # back on the global path with the way clear: nominal
    FOLLOW = "follow"  # keep following the local path


@dataclass(frozen=True)
class CycleFacts:
    """What the layer knows about this cycle when it decides; fields a state does not use
    keep their defaults.

    Attributes:
        blocked: The global path ahead is blocked within the safety margin.
        retry_due: ``retry_period`` has passed since the last failed replan.
        exit_clear: The global path ahead is clear by the wider exit margin.
        rejoin: Avoidance: ``exit_clear``, ``min_avoid_time`` spent, and the robot back on
            the global path or at the end of its local path.
        trigger: Why the path followed needs replacing, or ``None``.
        replan_due: ``retry_due`` and ``min_replan_interval`` since the last replan.
        recovery: The running recovery's verdict (approach), or ``None``.
        outcome: What the action :func:`request` asked for produced, or ``None``.
    """

    blocked: bool = False
    retry_due: bool = True
    exit_clear: bool = False
    rejoin: bool = False
    trigger: Trigger | None = None
    replan_due: bool = True
    recovery: RecoveryStatus | None = None
    outcome: Outcome | None = None


class Request(NamedTuple):
    """The action a state asks for, with the replan's trigger."""

    action: Action
    trigger: Trigger | None = None


class Transition(NamedTuple):
    """The next state and the transition that fired."""

    state: PlannerState
    name: TransitionName


def request(state: PlannerState, facts: CycleFacts) -> Request:
    """The action ``state`` calls for on ``facts`` (``facts.outcome`` is not read)."""
    if state.mode is Mode.NOMINAL:
        if not facts.blocked:
            return Request(Action.RECOVER)
        return Request(Action.REPLAN, Trigger.BLOCKED) if facts.retry_due else Request(Action.NONE)
    if state is PlannerState.STOPPED:
        if not facts.exit_clear and facts.retry_due:
            return Request(Action.REPLAN, Trigger.RETRY)
        return Request(Action.NONE)
    if state is PlannerState.APPROACH or facts.rejoin:
        return Request(Action.NONE)
    if facts.trigger is not None and facts.replan_due:
        return Request(Action.REPLAN, facts.trigger)
    return Request(Action.NONE)


_USED_UP = (Trigger.END_OF_LOCAL_PATH, Trigger.RETRY, Trigger.STALLED)
"""Triggers after which a deferred sub-goal returns the layer to nominal mode (the local
path is used up: approach the obstacle on the global path)."""


def transition(state: PlannerState, facts: CycleFacts) -> Transition:
    """The next state and the transition that fired, for ``state`` on ``facts``.

    ``facts.outcome`` must hold the outcome of the action :func:`request` asks for on the
    same facts (``ValueError`` otherwise).
    """
    S, T = PlannerState, TransitionName
    req = request(state, facts)
    outcome = facts.outcome
    if req.action is Action.REPLAN:
        if outcome is Outcome.LOCAL_PATH:
            return Transition(S.AVOIDANCE, T.LOCAL_PATH)
        if outcome is Outcome.BACKOFF:
            return Transition(S.BACKOFF, T.BACKOFF)
        if outcome is Outcome.FAILED:
            return Transition(S.STOPPED, T.REPLAN_FAILED)
        if outcome is Outcome.DEFERRED:
            if state.mode is Mode.AVOIDANCE and req.trigger in _USED_UP:
                return Transition(S.NOMINAL, T.DEFERRED_REJOIN)
            return Transition(state, T.DEFERRED)
        if outcome is Outcome.PENDING:
            return Transition(state, T.PLANNING)
        raise ValueError(
            "a replan ends in a local path, a back-off, a failure or a deferral, or is "
            f"pending, not {outcome}"
        )
    if req.action is Action.RECOVER:
        if outcome is Outcome.APPROACH:
            return Transition(S.APPROACH, T.APPROACH)
        if outcome is Outcome.UNSTICK:
            return Transition(S.BACKOFF, T.UNSTICK)
        if outcome is Outcome.NONE:
            return Transition(S.NOMINAL, T.CLEAR if state is S.NOMINAL else T.UNBLOCKED)
        raise ValueError(f"a recovery starts the approach, the unstick or nothing, not {outcome}")
    if state.mode is Mode.NOMINAL:  # blocked, within the retry period
        return Transition(S.HOLD, T.HOLD)
    if state is S.STOPPED:
        return Transition(S.NOMINAL, T.CLEARED) if facts.exit_clear else Transition(state, T.WAIT)
    if state is S.APPROACH:
        if facts.recovery is RecoveryStatus.SUCCEEDED:
            return Transition(S.NOMINAL, T.APPROACH_DONE)
        if facts.recovery is RecoveryStatus.FAILED:
            return Transition(S.NOMINAL, T.APPROACH_ABANDONED)
        return Transition(state, T.FOLLOW)
    return Transition(S.NOMINAL, T.REJOINED) if facts.rejoin else Transition(state, T.FOLLOW)


@dataclass(frozen=True)
class Attempt:
    """What a replan or a recovery produced this cycle.

    Attributes:
        outcome: Its kind.
        path: The path to follow from now on, or ``None`` (failure, deferral, nothing).
        reached: Whether ``path`` reaches its sub-goal (the tracker need not stop at its end).
        subgoal: ``(2,)`` the sub-goal [m] (of a failure too: the decision trace shows it).
        hint: ``(2,)`` the DWA's first command, or ``None``.
    """

    outcome: Outcome
    path: Path | None = None
    reached: bool = False
    subgoal: FloatArray | None = None
    hint: FloatArray | None = None


@dataclass
class EpisodeMemory:
    """The planning layer's mutable state of one episode; :meth:`HierarchicalPlanner.reset`
    makes a fresh one. Times are simulation times [s].

    Attributes:
        state: The current state.
        version: The reference version (increases with every path handed over).
        local: The path followed in the states that follow one, else ``None``.
        local_reached: Whether ``local`` reaches its sub-goal.
        subgoal: ``(2,)`` the current sub-goal [m], or ``None``.
        command_hint: ``(2,)`` the DWA's first command for ``local``, or ``None``.
        plan_time: When the last replan ran.
        plan_clearance: Footprint clearance [m] of ``local`` when it was planned.
        avoid_since: When avoidance mode was entered.
        failed_at: When the last replan found no path.
        failed_in_a_row: Replans that found no path since the last path.
        backoff_at: When the last back-off path was made.
        approach_at: When the last approach path was made.
        still_since: Since when the robot has been standing.
        moved_since: Since when the robot has not driven (turning in place included).
        drive_anchor: ``(3,)`` the pose it last drove from, or ``None``.
        turned: The farthest it has turned from that pose's heading since [rad].
        anchor: ``(3,)`` the pose progress is measured from, or ``None``.
        last_command: ``(2,)`` the robot's velocity this cycle.
        replans: Replans that ran (deferrals not counted).
        failures: Replans that found no path, plus back-offs.
        cycle: Cycles planned.
        profile: The clearance profile of the global path ahead, this cycle's.
        profile_key: ``(s, cycle)`` ``profile`` was computed for.
        search: The pending replan, or ``None``.
        search_trace: The pending replan's decision trace, or ``None``.
    """

    state: PlannerState = PlannerState.NOMINAL
    version: int = 0
    local: Path | None = None
    local_reached: bool = False
    subgoal: FloatArray | None = None
    command_hint: FloatArray | None = None
    plan_time: float = -np.inf
    plan_clearance: float = float("inf")
    avoid_since: float = 0.0
    failed_at: float = -np.inf
    failed_in_a_row: int = 0
    backoff_at: float = -np.inf
    approach_at: float = -np.inf
    still_since: float = 0.0
    moved_since: float = 0.0
    drive_anchor: FloatArray | None = None
    turned: float = 0.0
    anchor: FloatArray | None = None
    last_command: FloatArray = field(default_factory=lambda: np.zeros(2))
    replans: int = 0
    failures: int = 0
    cycle: int = 0
    profile: ClearanceProfile | None = None
    profile_key: tuple[float, int] | None = None
    search: BudgetedSearch[Attempt] | None = None
    search_trace: dict[str, Any] | None = None
