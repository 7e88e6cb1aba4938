"""A Gymnasium environment over hinav's simulator: drive a robot to the goal by (v, omega).

``HinavEnv(scenario)`` wraps :class:`~hinav.sim.simulator.Simulator`:

* **action** ``Box(2)``: ``(v [m/s], omega [rad/s])`` within the robot's limits
  (``[min_speed, max_speed] x [-max_yaw_rate, max_yaw_rate]``); the simulator applies the
  acceleration limits and holds it for one control period.
* **observation** ``Dict``:

  - ``goal`` ``(3,)``: the goal in the robot's frame (x ahead [m], y left [m]) and the
    bearing to it [rad];
  - ``velocity`` ``(2,)``: measured (v [m/s], omega [rad/s]);
  - ``scan`` ``(n_beams,)``: the lidar downsampled to ``n_beams`` evenly spaced beams
    (the minimum over each group of beams) [m], "no return" as the sensor's range.

  ``gymnasium.wrappers.FlattenObservation`` turns it into one ``Box``.
* **reward**: progress towards the goal [m] each step, ``+10`` on reaching it, ``-10`` on a
  collision (the simulator's reward), minus ``time_penalty`` per step.
* ``terminated`` / ``truncated`` are the simulator's: the task is over (goal or collision)
  vs. the time limit or the progress checker (``stuck``) ended it.

The environment owns its generator: ``reset(seed=s)`` seeds it, and each episode's
simulator seed (lidar noise) is drawn from it. ``render_mode="rgb_array"`` draws the world,
the robot and the scan (:func:`hinav.viz.animate.render_frame`).

Registered ids: ``hinav/Aisle-v0`` (the built-in ``aisle``) and ``hinav/AisleClear-v0``
(``aisle-clear``); ``gymnasium.make("hinav/Aisle-v0")`` after ``import hinav.gym``.
"""

from __future__ import annotations

import math
from pathlib import Path as FsPath
from typing import TYPE_CHECKING, Any, SupportsFloat

import gymnasium
import numpy as np
from gymnasium import spaces

from hinav._types import FloatArray
from hinav.core.geometry import wrap_angle
from hinav.core.observation import Observation
from hinav.scenario.spec import Scenario, load_scenario
from hinav.sim.simulator import Simulator

if TYPE_CHECKING:
    from hinav.viz.animate import Renderer

ObsDict = dict[str, Any]


class HinavEnv(gymnasium.Env[ObsDict, FloatArray]):
    """Gymnasium environment over a hinav scenario; see the module docstring.

    Args:
        scenario: A built-in scenario name, a scenario file, or a loaded scenario.
        n_beams: Number of beams of the downsampled scan [-].
        time_penalty: Reward subtracted every step [-].
        max_time: Episode time limit [s] (default: the scenario's ``sim.max_time``).
        render_mode: ``None`` or ``"rgb_array"``.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}  # noqa: RUF012

    def __init__(
        self,
        scenario: str | FsPath | Scenario = "aisle",
        *,
        n_beams: int = 36,
        time_penalty: float = 0.01,
        max_time: float | None = None,
        render_mode: str | None = None,
    ) -> None:
        scn = scenario if isinstance(scenario, Scenario) else load_scenario(scenario)
        if max_time is not None:
            scn = _with_max_time(scn, float(max_time))
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be None or 'rgb_array', not {render_mode!r}")
        if n_beams < 1 or n_beams > scn.lidar.beams:
            raise ValueError(f"n_beams must be in [1, {scn.lidar.beams}]")
        self.scenario = scn
        self.sim = Simulator(scn)
        self.n_beams = int(n_beams)
        self.time_penalty = float(time_penalty)
        self.render_mode = render_mode
        self.metadata = {**self.metadata, "render_fps": round(1.0 / scn.spec.sim.control_period)}
        lim = scn.robot.limits
        self._action_low = np.array([lim.min_speed, -lim.max_yaw_rate], dtype=np.float64)
        self._action_high = np.array([lim.max_speed, lim.max_yaw_rate], dtype=np.float64)
        self.action_space = spaces.Box(self._action_low, self._action_high, dtype=np.float64)
        self._vel_low = np.array([min(lim.min_speed, 0.0), -lim.max_yaw_rate])
        self._vel_high = np.array([lim.max_speed, lim.max_yaw_rate])
        x0, y0, x1, y1 = scn.world.bounds
        reach = math.hypot(x1 - x0, y1 - y0)
        rng = scn.lidar.range
        self.observation_space = spaces.Dict(
            {
                "goal": spaces.Box(
                    low=np.array([-reach, -reach, -math.pi]),
                    high=np.array([reach, reach, math.pi]),
                    dtype=np.float64,
                ),
                "velocity": spaces.Box(self._vel_low, self._vel_high, dtype=np.float64),
                "scan": spaces.Box(0.0, rng, shape=(self.n_beams,), dtype=np.float64),
            }
        )
        self._obs: Observation | None = None
        self._renderer: Renderer | None = None
        self._groups = np.array_split(np.arange(scn.lidar.beams), self.n_beams)

    def _observation(self, obs: Observation) -> ObsDict:
        pose = obs.pose
        goal = np.asarray(self.scenario.goal[:2], dtype=float)
        d = goal - pose[:2]
        c, s = math.cos(pose[2]), math.sin(pose[2])
        gx, gy = c * d[0] + s * d[1], -s * d[0] + c * d[1]
        bearing = float(wrap_angle(math.atan2(gy, gx)))
        rng = self.scenario.lidar.range
        ranges = np.where(np.isfinite(obs.scan.ranges), obs.scan.ranges, rng)
        scan = np.array([ranges[g].min() for g in self._groups], dtype=np.float64)
        return {
            "goal": np.array([gx, gy, bearing], dtype=np.float64),
            "velocity": np.clip(
                np.asarray(obs.velocity, dtype=np.float64), self._vel_low, self._vel_high
            ),
            "scan": np.clip(scan, 0.0, rng),
        }

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[ObsDict, dict[str, Any]]:
        """Start an episode; ``seed`` seeds the environment's generator."""
        super().reset(seed=seed)
        sim_seed = int(self.np_random.integers(0, 2**31 - 1))
        obs, info = self.sim.reset(seed=sim_seed)
        self._obs = obs
        return self._observation(obs), dict(info, sim_seed=sim_seed)

    def step(self, action: FloatArray) -> tuple[ObsDict, SupportsFloat, bool, bool, dict[str, Any]]:
        """Apply ``action`` = (v [m/s], omega [rad/s]) for one control period."""
        if self._obs is None:
            raise RuntimeError("call reset() before step()")
        a = np.clip(np.asarray(action, dtype=float).reshape(2), self._action_low, self._action_high)
        obs, reward, terminated, truncated, info = self.sim.step(a)
        self._obs = obs
        return (
            self._observation(obs),
            float(reward) - self.time_penalty,
            bool(terminated),
            bool(truncated),
            info,
        )

    def render(self) -> Any:
        """An ``(H, W, 3)`` uint8 picture of the world, the robot and the scan."""
        if self.render_mode != "rgb_array" or self._obs is None:
            return None
        from hinav.viz.animate import FrameState, Renderer

        if self._renderer is None:
            self._renderer = Renderer(self.scenario, size=(6.0, 4.0), dpi=60)
        crowd = self.sim.crowd
        state = FrameState(
            t=self._obs.time,
            pose=self._obs.pose,
            scan=self._obs.scan,
            people=crowd.positions.copy() if crowd is not None else None,
        )
        return self._renderer.draw(state)

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None


def _with_max_time(scn: Scenario, max_time: float) -> Scenario:
    from hinav.config import validate
    from hinav.scenario.spec import ScenarioSpec, build_scenario

    data = scn.spec.model_dump()
    data["sim"]["max_time"] = max_time
    spec = validate(ScenarioSpec, data, source=scn.source)
    return build_scenario(spec, source=scn.source)


ENV_IDS = {"hinav/Aisle-v0": "aisle", "hinav/AisleClear-v0": "aisle-clear"}

for _env_id, _scenario in ENV_IDS.items():
    if _env_id not in gymnasium.registry:
        gymnasium.register(
            id=_env_id, entry_point="hinav.gym:HinavEnv", kwargs={"scenario": _scenario}
        )

__all__ = ["ENV_IDS", "HinavEnv"]
