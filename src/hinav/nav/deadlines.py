"""The navigation cycle's time budget: one per stage, and the whole cycle's.

The navigator times each stage of a cycle (the planning layer: perception, risk, sub-goal
and local path; the tracker; the safety layer) on the wall clock and counts the stages
and cycles that ran over their budget. The budgets bound the work, not just measure it,
where a stage can stop early and answer with its best so far: the planning layer's replan
runs a bounded number of DWA evaluations per cycle (``planner.search_budget``) or until
a wall-clock limit (``planner.search_deadline``), and goes on next cycle. The counts are
wall-clock measurements, so they stay out of the deterministic per-cycle log: they are
timing columns (``plan_ms``, ``track_ms``, ``safety_ms``, ``deadline_overrun``) and the
``deadline_overruns`` metrics.
"""

from __future__ import annotations

from pydantic import Field

from hinav.config import Config, PosFloat

STAGES = ("plan", "track", "safety")
"""The timed stages, in the order a cycle runs them (timing columns ``<stage>_ms``)."""


class CycleBudget(Config):
    """Wall-clock budgets of a navigation cycle and of its stages [s]."""

    cycle: PosFloat = Field(0.025, le=10.0, description="The whole cycle [s].")
    plan: PosFloat = Field(
        0.015, le=10.0, description="The planning layer (perception to local path) [s]."
    )
    track: PosFloat = Field(0.008, le=10.0, description="The tracker (MPC) [s].")
    safety: PosFloat = Field(0.002, le=10.0, description="The safety layer [s].")

    def overruns(self, stage_ms: dict[str, float], total_ms: float) -> dict[str, float]:
        """Timing entries for one cycle: ``deadline_overrun`` (1 when the cycle or any
        stage ran over) and ``<stage>_overrun`` per stage, from times in [ms]."""
        out = {}
        any_over = total_ms > 1e3 * self.cycle
        for stage in STAGES:
            over = stage_ms.get(stage, 0.0) > 1e3 * float(getattr(self, stage))
            out[f"{stage}_overrun"] = float(over)
            any_over = any_over or over
        out["deadline_overrun"] = float(any_over)
        return out


__all__ = ["STAGES", "CycleBudget"]
