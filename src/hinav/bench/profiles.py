"""Robot profiles and the stacks compared on the public benchmarks (BARN, MRPB).

A method of a public-benchmark suite is a robot profile (the method's ``scenario``
sections: robot and sensor) x a stack:

* ``jackal/...``: the Clearpath Jackal of the challenge: footprint 0.42 x 0.33 m
  (BARN's costmap ``footprint +/-0.21, +/-0.165``), safety margin 0.1 m (its
  ``footprint_padding``); limits of the organisers' DWA (``TrajectoryPlannerROS`` in
  ``base_local_planner_params.yaml``): 0.5 m/s, 1.57 rad/s, 10 m/s^2, 20 rad/s^2. (The
  Jackal's own controller limits, ``jackal_control/config/control.yaml``, are 2.0 m/s,
  4.0 rad/s, 20 m/s^2, 25 rad/s^2; at those speeds the paper's stack, tuned for 0.3 m/s,
  cuts corners into cylinders, so the comparison with the organisers' DWA is made at their
  speed.) Lidar: the Hokuyo UST-10 of ``jackal_description`` in Gazebo: 720 beams over
  270 degrees, 0.1-30 m.
* ``paper/...``: the paper's robot (§4.1, Table 1): a 0.15 m disc, 0.3 m/s, 1 rad/s, the
  project's 5 m, 360-beam, full-circle lidar (:data:`~hinav.bench.suites.SENSOR_SPEC`).

Stacks: ``improved-dwa+adaptive-mpc`` (the full stack), ``dwa+adaptive-mpc`` (standard
DWA, fixed sub-goals) and ``none+dwa-direct`` (the DWA's best ``(v, omega)`` drives the
robot along the global path: the closest analogue of the organisers' move_base DWA, with
its ``sim_time`` 2 s and 6 x 20 samples). The Jackal's two hierarchical stacks use 2 cm
instead of 5 cm for the avoidance-exit hysteresis and the local paths' extra margin
(:data:`JACKAL_LAYER_PARAMS` says why); everything else is the stacks' defaults.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Final

from hinav.bench.suite import Method
from hinav.bench.worlds import SENSOR_SPEC


@dataclass(frozen=True)
class RobotProfile:
    """A robot and its sensor, as scenario sections (``robot:``, ``sensor:``).

    Attributes:
        name: Prefix of the method names (``jackal``).
        robot: The ``robot:`` section.
        sensor: The ``sensor:`` section.
    """

    name: str
    robot: dict[str, Any]
    sensor: dict[str, Any]

    def sections(self) -> dict[str, Any]:
        return {"robot": dict(self.robot), "sensor": dict(self.sensor)}


JACKAL: Final = RobotProfile(
    name="jackal",
    robot={
        "model": "unicycle",
        "footprint": [[0.21, 0.165], [-0.21, 0.165], [-0.21, -0.165], [0.21, -0.165]],
        "safety_margin": 0.1,  # [m] BARN costmap footprint_padding
        "max_speed": 0.5,  # [m/s] organisers' DWA max_vel_x (Jackal hardware: 2.0)
        "max_yaw_rate": 1.57,  # [rad/s] max_vel_theta (hardware: 4.0)
        "max_accel": 10.0,  # [m/s^2] acc_lim_x (hardware: 20)
        "max_yaw_accel": 20.0,  # [rad/s^2] acc_lim_theta (hardware: 25)
    },
    sensor={
        "lidar": {
            "range": 30.0,  # [m] jackal_description hokuyo_ust10 max_range
            "min_range": 0.1,  # [m]
            "beams": 720,  # samples
            "fov": round(1.5 * math.pi, 6),  # [rad] -2.35619 .. 2.35619
            "noise_std": 0.0,
        }
    },
)
"""The Clearpath Jackal of the BARN challenge (module docstring)."""

PAPER_ROBOT: Final = RobotProfile(
    name="paper",
    robot={
        "model": "unicycle",
        "radius": 0.15,
        "safety_margin": 0.1,
        "max_speed": 0.3,
        "max_yaw_rate": 1.0,
        "max_accel": 0.5,
        "max_yaw_accel": 2.0,
    },
    sensor=dict(SENSOR_SPEC),
)
"""The paper's robot (§4.1, Table 1) with the project's lidar."""

PIONEER: Final = RobotProfile(
    name="pioneer",
    robot={
        "model": "unicycle",
        "radius": 0.25,  # [m] MRPB costmap robot_radius
        "safety_margin": 0.1,
        "max_speed": 0.55,  # [m/s] MRPB DWA max_vel_x
        "max_yaw_rate": 1.0,  # [rad/s] max_rot_vel
        "max_accel": 2.5,  # [m/s^2] acc_lim_x
        "max_yaw_accel": 3.2,  # [rad/s^2] acc_lim_theta
    },
    sensor=dict(SENSOR_SPEC),
)
"""The Pioneer-like robot of MRPB's configuration (:mod:`hinav.bench.suites.mrpb`)."""

DWA_DIRECT_PARAMS: Final = {"dwa": {"predict_time": 2.0, "v_samples": 6, "w_samples": 20}}
"""dwa-direct as move_base's TrajectoryPlannerROS in BARN: sim_time 2 s, 6 x 20 samples."""


JACKAL_LAYER_PARAMS: Final = {"exit_margin": 0.02, "dwa": {"generator": {"extra_margin": 0.02}}}
"""Planning-layer parameters of the Jackal methods (defaults 0.05 and 0.05).

BARN's A* paths keep 0.29-0.375 m from the cylinder surfaces (BARN's C-space: the 5 x 5
cells around every path cell are free). The least clearance of the Jackal's covering
circles (two of radius 0.196 m) along the path is then 0.094-0.20 m over the 300 worlds
(median 0.152 m): about its 0.1 m margin, but in 141 worlds less than the margin plus the
hysteresis band (``exit_margin``) needed to leave avoidance mode, and less than the margin
plus the ``extra_margin`` that DWA local paths must keep. Once in avoidance there (a
cylinder seen close, a phantom moving track), the layer could neither return to the global
path nor generate a local path, and would stand still until the time limit. 2 cm bands
fit the Jackal into BARN's passages with its full 0.1 m margin.
"""


def stacks(profile: RobotProfile | None, layer: dict[str, Any] | None = None) -> tuple[Method, ...]:
    """The three compared stacks, with ``profile``'s robot and sensor (if given) and the
    planning-layer parameters ``layer`` for the two hierarchical stacks."""
    prefix = f"{profile.name}/" if profile is not None else ""
    sections = profile.sections() if profile is not None else {}
    params = dict(layer or {})
    return (
        Method(
            name=f"{prefix}improved-dwa+adaptive-mpc",
            planner="improved-dwa",
            controller="adaptive-mpc",
            planner_params=params,
            scenario=sections,
        ),
        Method(
            name=f"{prefix}dwa+adaptive-mpc",
            planner="dwa",
            controller="adaptive-mpc",
            planner_params=params,
            scenario=sections,
        ),
        Method(
            name=f"{prefix}none+dwa-direct",
            planner="none",
            controller="dwa-direct",
            controller_params=DWA_DIRECT_PARAMS,
            scenario=sections,
        ),
    )


PROFILES: Final = {p.name: p for p in (JACKAL, PAPER_ROBOT, PIONEER)}
"""The robot profiles by name."""


__all__ = [
    "DWA_DIRECT_PARAMS",
    "JACKAL",
    "JACKAL_LAYER_PARAMS",
    "PAPER_ROBOT",
    "PIONEER",
    "PROFILES",
    "RobotProfile",
    "stacks",
]
