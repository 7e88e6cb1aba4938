"""DWA critics (SPEC section 1, eqs. 5-11): one small module per critic, registered by name.

Each critic scores all ``K`` candidate trajectories at once and returns raw, non-negative
scores ``(K,)`` where higher is better; the planner normalises each critic's scores over
the admissible candidates (``rho``), applies the weights and keeps the per-critic breakdown.
Each critic's module holds its config model (weight and constants), registered with it.
Adding a critic: a new module here with ``@CRITICS.register(name, config=...)`` and its
import below.
"""

from hinav.planning.critics.base import (
    CRITICS,
    Critic,
    CriticConfig,
    CriticInput,
    CriticParams,
)
from hinav.planning.critics.curvature import CurvatureContinuityCritic, CurvatureCriticConfig
from hinav.planning.critics.goal_distance import GoalDistanceCritic, GoalDistanceCriticConfig
from hinav.planning.critics.heading import HeadingCritic, HeadingCriticConfig
from hinav.planning.critics.obstacle import ObstacleCritic, ObstacleCriticConfig
from hinav.planning.critics.velocity import VelocityCritic, VelocityCriticConfig

PRESETS: dict[str, tuple[str, ...]] = {
    "standard": ("heading", "velocity", "obstacle"),
    "improved": ("goal_distance", "velocity", "obstacle", "curvature"),
}
"""The critics of eq. 5 (standard DWA) and eq. 11 (improved DWA), in summation order; their
weights are their configs' (Table 1 by default)."""

__all__ = [
    "CRITICS",
    "PRESETS",
    "Critic",
    "CriticConfig",
    "CriticInput",
    "CriticParams",
    "CurvatureContinuityCritic",
    "CurvatureCriticConfig",
    "GoalDistanceCritic",
    "GoalDistanceCriticConfig",
    "HeadingCritic",
    "HeadingCriticConfig",
    "ObstacleCritic",
    "ObstacleCriticConfig",
    "VelocityCritic",
    "VelocityCriticConfig",
]
