"""``faults:``: the schema of the faults injected into an episode (none by default).

The injector that applies them is :class:`hinav.sim.faults.FaultInjector`.
"""

from __future__ import annotations

from typing import Annotated

from pydantic import AllowInfNan, Field, Strict, model_validator

from hinav.config import Config, Float, NonNegFloat, PosFloat, UnitFloat

Fraction = Annotated[float, Strict(), AllowInfNan(False), Field(gt=0.0, le=1.0)]
Slip = Annotated[float, Strict(), AllowInfNan(False), Field(ge=0.0, lt=1.0)]
Delay = Annotated[float, Strict(), AllowInfNan(False), Field(ge=0.0, le=10.0)]
Window = tuple[NonNegFloat, NonNegFloat]


# ============================================================================ schema


class LidarFaults(Config):
    """``faults.lidar``: what goes wrong with the scans."""

    noise_std: NonNegFloat = Field(0.0, description="Extra Gaussian range noise [m].")
    beam_dropout: UnitFloat = Field(
        0.0, description="Probability that a beam reads nan (invalid) in a scan [-]."
    )
    scan_dropout: UnitFloat = Field(
        0.0, description="Probability that a scan is not delivered (the last one stays) [-]."
    )
    spurious: UnitFloat = Field(
        0.0, description="Probability that a beam returns a phantom hit at a random range [-]."
    )
    outages: list[Window] = Field(
        default_factory=list, description="Windows [[start, end], ...] without any scan [s]."
    )

    @model_validator(mode="after")
    def _windows(self) -> LidarFaults:
        for start, end in self.outages:
            if not end > start:
                raise ValueError("an outage must be [start, end] with end > start")
        return self

    @property
    def active(self) -> bool:
        return bool(
            self.noise_std or self.beam_dropout or self.scan_dropout or self.spurious
        ) or bool(self.outages)


class PoseFaults(Config):
    """``faults.pose``: what goes wrong with the pose estimate."""

    noise_std: NonNegFloat = Field(0.0, description="White Gaussian noise on x and y [m].")
    yaw_noise_std: NonNegFloat = Field(0.0, description="White Gaussian noise on yaw [rad].")
    jump_at: list[NonNegFloat] = Field(
        default_factory=list, description="Times at which the estimate jumps [s]."
    )
    jump_probability: UnitFloat = Field(
        0.0, description="Probability of a jump per control cycle [-]."
    )
    jump_size: PosFloat = Field(0.5, description="Size of a jump, in a random direction [m].")
    nan_at: list[NonNegFloat] = Field(
        default_factory=list, description="Times at which the estimate becomes nan [s]."
    )
    nan_probability: UnitFloat = Field(
        0.0, description="Probability per control cycle that the estimate becomes nan [-]."
    )
    nan_duration: NonNegFloat = Field(
        0.0, description="How long the estimate stays nan (0: one cycle) [s]."
    )

    @property
    def active(self) -> bool:
        return bool(
            self.noise_std
            or self.yaw_noise_std
            or self.jump_at
            or self.jump_probability
            or self.nan_at
            or self.nan_probability
        )


class ActuationFaults(Config):
    """``faults.actuation``: what goes wrong between the command and the motion."""

    delay: Delay = Field(0.0, description="Commands take effect this much later (<= 10 s) [s].")
    slip: Slip = Field(
        0.0, description="The body moves 1 - U(0, slip) of the wheels' motion, per period [-]."
    )
    speed_scale: Fraction = Field(
        1.0, description="The drive reaches at most this share of the speed limits [-]."
    )
    yaw_rate_scale: Fraction = Field(
        1.0, description="The drive reaches at most this share of the yaw-rate limit [-]."
    )
    saturation_from: NonNegFloat = Field(0.0, description="Saturation starts at this time [s].")

    @property
    def active(self) -> bool:
        return bool(self.delay or self.slip) or self.saturated

    @property
    def saturated(self) -> bool:
        return self.speed_scale < 1.0 or self.yaw_rate_scale < 1.0


class MPCFaults(Config):
    """``faults.mpc``: forced MPC failures (through the tracker's ``fail_next`` hook)."""

    failure_rate: UnitFloat = Field(
        0.0, description="Probability per cycle that the solve is reported failed [-]."
    )
    deadline_miss_rate: UnitFloat = Field(
        0.0, description="Probability per cycle that the solve misses its deadline [-]."
    )

    @property
    def active(self) -> bool:
        return bool(self.failure_rate or self.deadline_miss_rate)


class AppearingObstacle(Config):
    """One entry of ``faults.obstacles``: a disc that appears right in front of the robot."""

    time: NonNegFloat | None = Field(None, description="When it appears [s].")
    probability: UnitFloat = Field(
        0.0, description="Or: probability per control cycle that it appears (once) [-]."
    )
    distance: PosFloat = Field(
        0.6, description="Gap between the footprint's front and the disc, along the heading [m]."
    )
    lateral: Float = Field(0.0, description="Offset of its centre to the robot's left [m].")
    radius: PosFloat = Field(0.2, description="Disc radius [m].")
    duration: PosFloat | None = Field(None, description="It vanishes after this long [s].")

    @model_validator(mode="after")
    def _when(self) -> AppearingObstacle:
        if (self.time is None) == (self.probability == 0.0):
            raise ValueError("give exactly one of time or a probability > 0")
        return self


class FaultsConfig(Config):
    """``faults:``: faults injected into an episode (none by default)."""

    start: NonNegFloat = Field(0.0, description="No fault before this time [s].")
    lidar: LidarFaults = Field(default_factory=LidarFaults)
    pose: PoseFaults = Field(default_factory=PoseFaults)
    actuation: ActuationFaults = Field(default_factory=ActuationFaults)
    mpc: MPCFaults = Field(default_factory=MPCFaults)
    obstacles: list[AppearingObstacle] = Field(default_factory=list)

    @property
    def active(self) -> bool:
        """Whether any fault is configured."""
        return (
            self.lidar.active
            or self.pose.active
            or self.actuation.active
            or self.mpc.active
            or bool(self.obstacles)
        )

    def kinds(self) -> list[str]:
        """Names of the configured fault groups (``lidar``, ``pose``, ...)."""
        out = [k for k in ("lidar", "pose", "actuation", "mpc") if getattr(self, k).active]
        return [*out, "obstacles"] if self.obstacles else out
