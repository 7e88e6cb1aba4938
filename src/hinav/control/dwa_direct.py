"""The textbook DWA as a controller: the best ``(v, omega)`` is the command (no tracker).

An extra baseline beside the paper's stack (SPEC section 0, "Reading"): each cycle the DWA
looks at the latest scan, targets the point ``lookahead`` ahead of the robot's projection
on the reference path (the global path, or the planning layer's local path), and sends
its best velocity to the motors directly.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from pydantic import Field

from hinav.config import Config, PosFloat, validate
from hinav.core.observation import Observation
from hinav.core.path import ProjectionTracker
from hinav.interfaces.registry import CONTROLLERS
from hinav.interfaces.types import Reference, StackContext, TrackerOutput
from hinav.planning.dwa import DWAConfig, DWAPlanner
from hinav.planning.perception import ObstacleView


class DWADirectConfig(Config):
    """Parameters of the direct DWA controller (``controller:`` with name dwa-direct)."""

    dwa: dict[str, Any] = Field(default_factory=dict, description="DWA parameters (DWAConfig).")
    lookahead: PosFloat = Field(1.5, description="Target this far ahead on the reference path [m].")


class DWADirectTracker:
    """Runs one DWA cycle per control period and returns its command."""

    name = "dwa-direct"

    def __init__(self, config: DWADirectConfig, dwa: DWAPlanner, context: StackContext) -> None:
        self.config = config
        self.dwa = dwa
        self.prior = context.prior
        self._proj = ProjectionTracker()
        self.reset()

    def reset(self) -> None:
        self._proj.reset()
        self._last = np.zeros(2)

    def track(self, obs: Observation, ref: Reference) -> TrackerOutput:
        if ref.speed <= 0.0:
            cmd = self.dwa.braking_command(obs.velocity, self.dwa.period)
            self._last = cmd
            return TrackerOutput(command=cmd, info={"dwa_ok": 1})
        proj = self._proj.project(ref.path, obs.pose, ref.version, ref.s_hint)
        target = ref.path.point_at(min(proj.s + self.config.lookahead, ref.path.length))
        view = ObstacleView.from_scan(obs.scan, self.prior)
        field = self.dwa.field_for(view, obs.pose[:2])
        res = self.dwa.evaluate(obs.pose, obs.velocity, target, field, self._last)
        self._last = res.command.copy()
        shares = res.rejection_shares()
        return TrackerOutput(
            command=res.command,
            info={"dwa_ok": int(res.ok), "dwa_valid_share": shares["valid"]},
            prediction=res.trajectories[res.index] if res.index >= 0 else None,
        )


@CONTROLLERS.register(
    "dwa-direct",
    help="Textbook DWA: its best (v, omega) drives the robot",
    config=DWADirectConfig,
)
def make_dwa_direct(params: dict[str, Any], context: StackContext) -> DWADirectTracker:
    config = validate(DWADirectConfig, params, prefix="controller")
    dwa_config = validate(DWAConfig, {"critics": "improved", **config.dwa}, prefix="controller.dwa")
    dwa = DWAPlanner(dwa_config, context.robot, context.control_period)
    return DWADirectTracker(config, dwa, context)
