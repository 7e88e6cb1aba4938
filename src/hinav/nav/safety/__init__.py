"""The safety layer: the last check before the motors, and the stack's fault monitor.

Beyond the paper (its stack has no such layer), in the manner of nav2's collision monitor.
:class:`SafetyLayer` runs after the tracker every control cycle (:class:`~hinav.nav.
navigator.Navigator` calls :meth:`SafetyLayer.guard`) and composes three parts, each in
its own module:

* :mod:`~hinav.nav.safety.monitor`: the fault monitor. The inputs are checked before the
  command (sensor, localization, actuation and controller faults); a fault sticks: from
  then on every command is a stop, and the episode ends with the fault's status once the
  robot is at rest.
* :mod:`~hinav.nav.safety.guard`: the command guard. The tracker's command is simulated
  over its stopping distance (:mod:`~hinav.nav.safety.rollouts`, the drive model of
  :mod:`hinav.core.drive`) against the scan and the moving obstacles
  (:mod:`~hinav.nav.safety.obstacles`), and scaled down, turned in place or stopped until
  the robot can stop with the margin kept; near a moving obstacle the speed is capped.
* :mod:`~hinav.nav.safety.evasion`: when the robot is about to stand still and a moving
  obstacle would reach it at rest, an escape out of its way.

:mod:`~hinav.nav.safety.config` holds the ``safety:`` section and the records (faults,
verdicts). Everything here is pure computation on the observation; the layer never
touches the simulator.
"""

from hinav.core.drive import drive_response
from hinav.nav.safety.config import (
    MAX_ROLLOUT_STEPS,
    Fault,
    FaultKind,
    SafetyAction,
    SafetyConfig,
    SafetyVerdict,
)
from hinav.nav.safety.layer import SafetyLayer, make_safety
from hinav.nav.safety.rollouts import (
    heading_rollouts,
    moving_clearance,
    stopping_rollouts,
    velocity_profiles,
)

__all__ = [
    "MAX_ROLLOUT_STEPS",
    "Fault",
    "FaultKind",
    "SafetyAction",
    "SafetyConfig",
    "SafetyLayer",
    "SafetyVerdict",
    "drive_response",
    "heading_rollouts",
    "make_safety",
    "moving_clearance",
    "stopping_rollouts",
    "velocity_profiles",
]
