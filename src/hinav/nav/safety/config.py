"""The safety layer's records: its configuration, the faults it reports, its verdicts.

:class:`SafetyConfig` is the scenario's ``safety:`` section (see :mod:`hinav.nav.safety`
for what each part does with it); :class:`SafetyVerdict` is what the layer answers each
control cycle, :class:`Fault` what the fault monitor reports.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum

from pydantic import Field

from hinav._types import FloatArray
from hinav.config import Bool, Config, NonNegFloat, NonNegInt, PosFloat, PosInt, UnitFloat
from hinav.planning.tracking import TrackingConfig


class FaultKind(StrEnum):
    """The typed failures the monitor reports (the episode statuses of the same name)."""

    SENSOR = "sensor_fault"
    LOCALIZATION = "localization_fault"
    ACTUATION = "actuation_fault"
    CONTROLLER = "controller_fault"


class SafetyAction(StrEnum):
    """What the safety layer did to a command."""

    NONE = "none"
    SLOW = "slow"
    STOP = "stop"
    EVADE = "evade"  # a moving obstacle would reach the robot at rest: move out of its way
    TURN = "turn"  # only the command's turn in place: driving would get closer, turning not


@dataclass(frozen=True)
class Fault:
    """A detected fault: its kind, a one-line reason and when it was detected [s]."""

    kind: FaultKind
    reason: str
    time: float


MAX_ROLLOUT_STEPS = 400
"""Most samples of a stopping rollout (the sample step grows for robots slow to stop)."""


class SafetyConfig(Config):
    """``safety:``: the safety layer (on by default; see :mod:`hinav.nav.safety`)."""

    enabled: Bool = Field(True, description="Run the safety layer (false: the bare stack).")
    reaction_time: PosFloat | None = Field(
        None, le=5.0, description="Command held this long before braking; default 2 periods [s]."
    )
    stop_margin: NonNegFloat = Field(
        0.03, description="Clearance the stopping rollout must keep from obstacles [m]."
    )
    horizon: PosFloat = Field(
        1.0,
        le=10.0,
        description="Least rollout length, for moving obstacles (at rest after stopping) [s].",
    )
    step: PosFloat = Field(0.05, description="Rollout sample step [s].")
    speed_scales: PosInt = Field(
        11, ge=2, le=101, description="Candidate scales of the command: 1 .. 0 in this many [-]."
    )
    neighbor_radius: PosFloat = Field(
        0.15, description="A scan point needs a neighbour within this to count [m]."
    )
    min_neighbors: NonNegInt = Field(
        1, description="Neighbours a scan point needs to count (0: keep every point) [-]."
    )
    stale_scale: UnitFloat = Field(
        0.5, description="Speed cap (share of the command) while the scan is stale [-]."
    )
    track_moving: Bool = Field(
        True, description="Check moving obstacles along their velocity (own tracker if needed)."
    )
    near_moving: NonNegFloat = Field(
        0.6,
        description="Within this clearance of a moving obstacle the speed is capped at "
        "near_moving_speed (speed and separation monitoring; 0: off) [m].",
    )
    near_moving_speed: NonNegFloat = Field(
        0.15, description="Speed cap near a moving obstacle [m/s]."
    )
    evade: Bool = Field(
        True,
        description="Move out of the way of a moving obstacle that would hit the robot "
        "at rest (false: stop whatever comes).",
    )
    evade_horizon: PosFloat = Field(
        5.0, le=10.0, description="How far ahead a moving obstacle is followed to evade [s]."
    )
    evade_headings: PosInt = Field(
        8, ge=2, le=64, description="Escape headings, evenly spaced around the robot [-]."
    )
    evade_exit_margin: NonNegFloat = Field(
        0.1,
        description="While evading, standing still must keep this much more clearance "
        "before the evasion ends [m].",
    )
    evade_spread: NonNegFloat = Field(
        0.1,
        description="A moving obstacle's predicted position is uncertain by this much per "
        "second ahead: evading, the clearance from it is counted this much smaller [m/s].",
    )
    evade_speed_share: UnitFloat = Field(
        1.0,
        description="Escapes are predicted at this share of their speed at most (and at "
        "the share of the odometry the robot was seen to move, slip); they are sent at "
        "full speed [-].",
    )
    evade_corridor: NonNegFloat = Field(
        1.0,
        description="Escapes keep within this distance of the global path (or do not get "
        "farther from it than the robot is); 0: anywhere [m].",
    )
    evade_stick: NonNegFloat = Field(
        0.5,
        description="Last cycle's escape is kept unless another one meets the obstacle "
        "this much later [s].",
    )
    tracking: TrackingConfig = Field(
        default_factory=TrackingConfig, description="The own moving-obstacle tracker."
    )
    scan_timeout: PosFloat = Field(0.5, description="No valid scan this long: sensor_fault [s].")
    max_invalid_beams: UnitFloat = Field(
        0.5, description="A scan with a larger share of nan beams is not valid [-]."
    )
    max_pose_jump: PosFloat = Field(
        0.3, description="Pose moving this much beyond max_speed dt: localization_fault [m]."
    )
    max_yaw_jump: PosFloat = Field(
        0.5, description="Yaw turning this much beyond max_yaw_rate dt: localization_fault [rad]."
    )
    actuation_tolerance: PosFloat = Field(
        0.08, description="Speed mismatch tolerated between drive model and odometry [m/s]."
    )
    yaw_rate_tolerance: PosFloat = Field(
        0.3, description="Yaw-rate mismatch tolerated between drive model and odometry [rad/s]."
    )
    actuation_relative: UnitFloat = Field(
        0.25, description="... or this share of the command, whichever is larger [-]."
    )
    actuation_timeout: PosFloat = Field(
        1.0, description="A mismatch lasting this long: actuation_fault [s]."
    )
    slip_ratio: UnitFloat = Field(
        0.6, description="Moving less than this share of the odometry distance: slip [-]."
    )
    controller_timeout: PosFloat = Field(
        3.0, description="The tracker failing this long in a row: controller_fault [s]."
    )


@dataclass(frozen=True)
class SafetyVerdict:
    """The safety layer's decision for one cycle.

    Attributes:
        command: ``(2,)`` the command to send (v [m/s], omega [rad/s]).
        action: What was done to the command (none, slow, turn, stop or evade).
        reason: Why (``""`` for none): ``obstacle``, ``moving_obstacle``, ``stale_scan``,
            ``unavoidable``, ``invalid_command`` or a fault kind.
        clearance: Least clearance [m] of the sent command's stopping rollout (``inf``
            with no obstacle in reach, ``nan`` when not computed).
        scale: The scale applied to the tracker's command [-].
        fault: The fault detected (this cycle or before), or ``None``.
    """

    command: FloatArray
    action: SafetyAction
    reason: str
    clearance: float
    scale: float
    fault: Fault | None = None

    def info(self) -> dict[str, float | int | str]:
        """Scalars for the log."""
        return {
            "safety": str(self.action),
            "safety_reason": self.reason,
            "safety_clearance": float(self.clearance),
            "safety_scale": float(self.scale),
            "fault": "" if self.fault is None else str(self.fault.kind),
        }


__all__ = [
    "MAX_ROLLOUT_STEPS",
    "Fault",
    "FaultKind",
    "SafetyAction",
    "SafetyConfig",
    "SafetyVerdict",
]
