"""The planning layer's parameters (``planner:`` in a scenario).

The nested sections are typed: ``subgoal`` names a registered sub-goal selector
(:data:`~hinav.planning.subgoal.SUBGOALS`), ``subgoal_params`` is validated into that
selector's registered config model and ``dwa`` into :class:`~hinav.planning.dwa.DWAConfig`,
so a wrong key names its full path (``planner.subgoal_params.radius``). A planner
registers a subclass that sets its defaults (``default_subgoal``, ``default_critics``).
"""

from __future__ import annotations

from typing import Any, ClassVar

from pydantic import Field, SerializeAsAny, ValidationInfo, field_validator

from hinav.config import Bool, Config, NonNegFloat, PosFloat, PosInt, Str
from hinav.planning.dwa_config import DWAConfig
from hinav.planning.prediction import PredictionConfig
from hinav.planning.subgoal import SUBGOALS
from hinav.planning.tracking import TrackingConfig
from hinav.planning.yielding import YieldConfig


class PlannerConfig(Config):
    """Parameters of the planning layer (``planner:`` in a scenario)."""

    default_subgoal: ClassVar[str] = "adaptive"
    """The sub-goal selector when ``subgoal`` is not given."""
    default_critics: ClassVar[str] = "improved"
    """The DWA's critics when ``dwa.critics`` is not given."""

    subgoal: Str | None = Field(
        None,
        description="Sub-goal selector (registered name); default: fixed for dwa, adaptive "
        "for improved-dwa.",
    )
    # the defaults are mappings that the validators below turn into the models
    subgoal_params: SerializeAsAny[Config] = Field(  # type: ignore[assignment]
        default_factory=dict,
        description="Parameters of the sub-goal selector (its config).",
    )
    dwa: DWAConfig = Field(  # type: ignore[assignment]
        default_factory=dict,
        description="DWA parameters (DWAConfig).",
    )
    speed: PosFloat | None = Field(None, description="Cruise speed [m/s]; default max_speed.")
    lookahead: PosFloat = Field(3.0, description="Arc length of global path checked ahead [m].")
    exit_margin: NonNegFloat = Field(
        0.05, description="Extra clearance needed to call the way clear again [m] (hysteresis)."
    )
    exit_lateral: PosFloat = Field(0.05, description="Back on the global path within this [m].")
    exit_heading: PosFloat = Field(0.5, description="... and this heading error [rad].")
    min_avoid_time: NonNegFloat = Field(1.0, description="Least time in avoidance mode [s].")
    replan_deviation: PosFloat = Field(
        0.35, description="Replan when this far off the local path [m]."
    )
    replan_period: PosFloat = Field(
        1.0, description="Replan at most this often when obstacles near the path move [s]."
    )
    moved_distance: PosFloat = Field(
        0.1,
        description="Replan when the local path's clearance dropped by this since planning [m].",
    )
    end_slack: PosFloat = Field(0.4, description="Local path nearly used up: this much left [m].")
    join_length: NonNegFloat = Field(
        0.6,
        le=100.0,
        description="Global path appended after the sub-goal for a smooth hand-over [m].",
    )
    max_attempts: PosInt = Field(3, description="Sub-goal candidates tried per replan [-].")
    retry_period: PosFloat = Field(0.5, description="Wait after a failed replan [s].")
    stall_time: PosFloat = Field(
        2.0,
        description="Replan when the robot has stood still this long in avoidance; give up "
        "a goal approach, or back off in nominal mode from inside the margin, after this "
        "long without progress [s].",
    )
    min_replan_interval: NonNegFloat = Field(
        0.3, description="Least time between two replans (except after a failure) [s]."
    )
    backoff: Bool = Field(
        True,
        description="When no local path can be generated from inside the safety margin "
        "(three failed replans in a row, the robot at rest), or the robot has stood "
        "stall_time inside it in nominal mode, back off: a short straight path away from "
        "the obstacle (as nav2's backup recovery), at most every 5 s [-].",
    )
    accept_partial: Bool = Field(
        True, description="Use a local path that did not reach the sub-goal if it makes progress."
    )
    partial_detour: PosFloat = Field(
        2.0,
        description="A partial local path is kept only if its length is at most this "
        "multiple of the progress it makes (plus 0.5 m): no loops [-].",
    )
    via_points: Bool = Field(
        True,
        description="Try a detour through a free point beside the blocked stretch when no "
        "direct local path reaches a sub-goal (beyond the paper; false: the paper's DWA).",
    )
    via_offsets: PosFloat = Field(
        1.5,
        le=100.0,
        description="Largest lateral offset from the global path for a via point [m].",
    )
    detour: Bool = Field(
        True,
        description="After detour_after failed replans in a row, ask the grid planner for "
        "a local path on a costmap of the scan and the prior map, to the global path past "
        "the blocked stretch (beyond the paper; the dwa baseline has it off) [-].",
    )
    detour_after: PosInt = Field(
        2, le=100, description="Failed replans in a row before a detour is tried [-]."
    )
    goal_approach: Bool = Field(
        True,
        description="Within approach_distance of the global path's end and farther than the "
        "goal tolerance from the goal (off to the side after an avoidance, or past it), "
        "follow a straight local path to the goal when it is clear (beyond the paper) [-].",
    )
    approach_distance: PosFloat = Field(
        0.5, description="Path left at which the goal approach is considered [m]."
    )
    track_moving: Bool = Field(
        True,
        description="Track moving clusters in the scan and avoid where they are going "
        "(beyond the paper; false: every scan point is treated as static).",
    )
    search_budget: PosInt | None = Field(
        32,
        le=100_000,
        description="DWA evaluations a replan may run per control cycle; one that needs "
        "more goes on in the next cycles while the robot slows (search_wait); null: the "
        "whole replan in one cycle, the paper's reading. Deterministic [-].",
    )
    search_cycles: PosInt | None = Field(
        None,
        le=1000,
        description="Cycles a replan may take; then it answers with its best so far (the "
        "path driven so far, the candidates not tried skipped) rather than plan on from an "
        "ever older pose (null: no limit) [-].",
    )
    search_wait: Bool = Field(
        True,
        description="While a replan goes on over several cycles, the reference speed is 0: "
        "the robot slows down where the replan starts from, rather than drive on towards "
        "what it is replanning around [-].",
    )
    search_deadline: PosFloat | None = Field(
        None,
        le=10.0,
        description="Wall-clock time a replan may run per cycle, from the cycle's start "
        "(null: none). For a real robot: the log then depends on the machine's speed [s].",
    )
    tracking: TrackingConfig = Field(default_factory=TrackingConfig)
    prediction: PredictionConfig = Field(
        default_factory=PredictionConfig,
        description="How the tracked movers are predicted (with track_moving).",
    )
    yielding: YieldConfig = Field(
        default_factory=YieldConfig,
        description="Waiting for a mover that crosses the path (with track_moving).",
    )

    @field_validator("subgoal")
    @classmethod
    def _known_subgoal(cls, value: str | None) -> str | None:
        return None if value is None else SUBGOALS.check(value)

    @field_validator("subgoal_params", mode="wrap")
    @classmethod
    def _subgoal_params(cls, value: Any, handler: Any, info: ValidationInfo) -> Any:
        if "subgoal" not in info.data:  # the name was refused: that error is reported
            return Config()
        name = info.data["subgoal"] or cls.default_subgoal
        config = SUBGOALS.validate_config(name, value)
        return config if config is not None else handler(value)

    @field_validator("dwa", mode="before")
    @classmethod
    def _dwa_critics(cls, value: Any) -> Any:
        if isinstance(value, dict) and "critics" not in value:
            return {"critics": cls.default_critics, **value}
        return value

    def selector(self) -> str:
        """The sub-goal selector in effect: ``subgoal``, else the planner's default."""
        return self.subgoal or self.default_subgoal
