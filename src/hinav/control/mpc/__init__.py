"""Model predictive path tracking (SPEC section 3, paper sections 3.2.1-3.2.2).

* :mod:`~hinav.control.mpc.problem`: the frozen problem description (eqs. 19-23),
  :class:`Solution`, the backend protocol, base class and registry
  (:class:`SolveStatus` lives in :mod:`hinav.interfaces.control`).
* :mod:`~hinav.control.mpc.functions`: the problem's dynamics, costs and constraints as
  named CasADi functions, defined once; the backends transcribe them.
* :mod:`~hinav.control.mpc.casadi_backend`: CasADi NLP backend (sqpmethod, ipopt, fatrop).
* :mod:`~hinav.control.mpc.osqp_backend`: OSQP linear time-varying QP backend.
* :mod:`~hinav.control.mpc.reference`: reference states and inputs from a path.
* :mod:`~hinav.control.mpc.adaptive`: curvature-adaptive reference point and horizons
  (eqs. 24-33), as pure functions.
* :mod:`~hinav.control.mpc.tracker`: the ``"mpc"`` and ``"adaptive-mpc"`` trackers.
"""

from hinav.control.mpc.adaptive import (
    AdaptationConfig,
    AdaptiveStep,
    adapt,
    control_horizon,
    curvature_variation,
    distance_along_path,
    distance_to_path,
    lookahead_distance,
    prediction_horizon,
    reference_arclength,
    sgn,
    update_lookahead,
)
from hinav.control.mpc.casadi_backend import CasadiBackend, CasadiOptions
from hinav.control.mpc.functions import Constraint, MPCFunctions
from hinav.control.mpc.osqp_backend import OSQPBackend, OSQPOptions
from hinav.control.mpc.problem import (
    MPC_BACKENDS,
    BackendBase,
    MPCBackend,
    MPCProblem,
    Solution,
    SolveStatus,
    hold_inputs,
    unwrap_headings,
)
from hinav.control.mpc.reference import ReferenceTrajectory, desired_speed, reference_trajectory
from hinav.control.mpc.tracker import (
    AdaptiveMPCConfig,
    MPCConfig,
    MPCTracker,
    StandardMPCConfig,
    stop_command,
)

__all__ = [
    "MPC_BACKENDS",
    "AdaptationConfig",
    "AdaptiveMPCConfig",
    "AdaptiveStep",
    "BackendBase",
    "CasadiBackend",
    "CasadiOptions",
    "Constraint",
    "MPCBackend",
    "MPCConfig",
    "MPCFunctions",
    "MPCProblem",
    "MPCTracker",
    "OSQPBackend",
    "OSQPOptions",
    "ReferenceTrajectory",
    "Solution",
    "SolveStatus",
    "StandardMPCConfig",
    "adapt",
    "control_horizon",
    "curvature_variation",
    "desired_speed",
    "distance_along_path",
    "distance_to_path",
    "hold_inputs",
    "lookahead_distance",
    "prediction_horizon",
    "reference_arclength",
    "reference_trajectory",
    "sgn",
    "stop_command",
    "unwrap_headings",
    "update_lookahead",
]
