"""The DWA's parameters (``planner.dwa`` in a scenario): sampling, rollouts, critics and
the local-path generator.

``critics`` says which registered critics score and with what weight: a preset
(``standard``: eq. 5, ``improved``: eq. 11) whose weights are the critics' own (Table 1
unless ``params.<critic>.weight`` changes them), or ``{name: weight}`` (these weights,
not the critics' own). ``params`` holds
each critic's constants under its name (:class:`~hinav.planning.critics.CriticParams`).
"""

from __future__ import annotations

from typing import Any, Literal

from pydantic import Field, field_validator, model_validator

from hinav.config import Bool, Config, NonNegFloat, PosFloat, PosInt, tune_range
from hinav.planning.critics import CRITICS, PRESETS, CriticParams

MAX_SAMPLES = 200
"""Most samples of v or omega (a window of 200 x 200 rollouts)."""
MAX_PREDICT_TIME = 60.0
"""[s] Longest prediction of a rollout."""
MAX_ROLLOUT_POSES = 5_000_000
"""Most poses in one batch of rollouts (v samples x omega samples x steps)."""


class GeneratorConfig(Config):
    """Local-path generation (the DWA run cycle after cycle to the sub-goal)."""

    step: PosFloat = Field(
        0.3,
        ge=0.01,
        description="Time each chosen (v, omega) is applied before choosing again [s].",
    )
    tolerance: PosFloat = Field(0.15, description="Sub-goal reached within this [m].")
    max_time: PosFloat = Field(
        30.0, le=600.0, description="Give up after this much simulated time [s]."
    )
    stall_time: PosFloat = Field(
        4.0, description="Give up when the distance to the sub-goal has not shrunk for this [s]."
    )
    stall_progress: PosFloat = Field(
        0.05, description="Shrinking by less than this over stall_time counts as no progress [m]."
    )
    max_length_factor: PosFloat = Field(
        4.0, description="Give up past this multiple of the straight distance (+2 m) [-]."
    )
    extra_margin: NonNegFloat = Field(
        0.05,
        description="Clearance a generated path keeps on top of the margin, room for the "
        "tracker's error [m].",
    )
    max_turn: PosFloat = Field(
        4.7, description="Give up when the path has turned this much in total: circling [rad]."
    )
    predict_time: PosFloat | None = Field(
        None,
        le=MAX_PREDICT_TIME,
        description="Prediction time of the generation cycles [s]; default: long enough for "
        "a rollout at full speed to reach 1.2x the sub-goal's distance, within "
        "[DWA predict_time, max_predict_time].",
    )
    max_predict_time: PosFloat = Field(
        8.0, le=MAX_PREDICT_TIME, description="Cap of the automatic prediction [s]."
    )
    v_samples: PosInt = Field(
        10, le=MAX_SAMPLES, description="Samples of v per generation cycle [-]."
    )
    w_samples: PosInt = Field(
        15, le=MAX_SAMPLES, description="Samples of omega per generation cycle [-]."
    )


class DWAConfig(Config):
    """Parameters of the DWA (the paper's Table 1 weights are the defaults)."""

    critics: dict[str, NonNegFloat] | Literal["standard", "improved"] = Field(
        "improved",
        description="Critic weights by name, or a preset: standard (eq. 5) / improved (eq. 11).",
    )
    v_samples: PosInt = Field(20, le=MAX_SAMPLES, description="Samples of v in the window [-].")
    w_samples: PosInt = Field(20, le=MAX_SAMPLES, description="Samples of omega in the window [-].")
    predict_time: PosFloat = Field(
        3.0,
        le=MAX_PREDICT_TIME,
        description="Prediction time of each rollout [s].",
        json_schema_extra=tune_range(1.0, 6.0),
    )
    rollout_step: PosFloat = Field(
        0.1, ge=0.005, description="Integration step of the rollouts [s]."
    )
    window_dt: PosFloat | None = Field(
        None, description="Delta t of the reachable window V_d [s]; default: the cycle period."
    )
    discard_colliding: Bool = Field(
        True,
        description="Reject trajectories that collide within the prediction (SPEC); false "
        "keeps those that can still brake (V_a only, Fox et al.'s original rule).",
    )
    params: CriticParams = Field(default_factory=CriticParams)
    field_resolution: PosFloat = Field(
        0.05, ge=0.005, description="Cell of the local clearance grid [m]."
    )
    margin: NonNegFloat | None = Field(
        None,
        le=10.0,
        description="Clearance kept from obstacles [m]; default: robot.safety_margin.",
    )
    generator: GeneratorConfig = Field(default_factory=GeneratorConfig)

    @field_validator("critics")
    @classmethod
    def _known(cls, value: Any) -> Any:
        if isinstance(value, dict):
            for name in value:
                if name not in CRITICS:
                    raise ValueError(
                        f"unknown critic {name!r} (known: {', '.join(CRITICS.names())})"
                    )
            if not value or sum(value.values()) <= 0:
                raise ValueError("need at least one critic with a positive weight")
        return value

    @model_validator(mode="after")
    def _rollouts_fit(self) -> DWAConfig:
        # one batch of rollouts is (K, T + 1, 3): bound it so that it fits in memory
        gen = self.generator
        for name, v, w, predict in (
            ("", self.v_samples, self.w_samples, self.predict_time),
            ("generator.", gen.v_samples, gen.w_samples, gen.predict_time or gen.max_predict_time),
        ):
            poses = v * w * (predict / self.rollout_step + 1.0)
            if poses > MAX_ROLLOUT_POSES:
                raise ValueError(
                    f"{name}v_samples x {name}w_samples x predict_time / rollout_step is "
                    f"{poses:.3g} poses; at most {MAX_ROLLOUT_POSES}"
                )
        return self

    def weights(self) -> dict[str, float]:
        """The weight of each scoring critic, in summation order."""
        if isinstance(self.critics, str):
            return {name: self.params.sections[name].weight for name in PRESETS[self.critics]}
        return dict(self.critics)


__all__ = ["MAX_PREDICT_TIME", "MAX_ROLLOUT_POSES", "MAX_SAMPLES", "DWAConfig", "GeneratorConfig"]
