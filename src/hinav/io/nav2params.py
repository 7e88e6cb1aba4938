"""nav2 parameter files: DWB's kinematic and sampling names and the costmap's inflation.

A nav2 params file (``nav2_params.yaml``) holds one section per node, each with its
parameters under ``ros__parameters``. hinav reads three of them and maps what has a
counterpart onto its own settings:

=====================================================  =========================================
nav2                                                   hinav
=====================================================  =========================================
``controller_server.controller_frequency`` [Hz]        ``sim.control_period = 1 / f`` [s]
``<DWB>.max_vel_x`` (``max_speed_xy`` if lower)        ``robot.max_speed`` [m/s]
``<DWB>.min_vel_x`` (must be <= 0)                     ``robot.min_speed`` [m/s]
``<DWB>.max_vel_theta``                                ``robot.max_yaw_rate`` [rad/s]
``<DWB>.acc_lim_x`` / ``decel_lim_x`` (negative)       ``robot.max_accel`` / ``robot.max_decel``
``<DWB>.acc_lim_theta``                                ``robot.max_yaw_accel`` [rad/s^2]
``<DWB>.vx_samples`` / ``vtheta_samples``              ``planner.dwa.v_samples`` / ``w_samples``
``<DWB>.sim_time``                                     ``planner.dwa.predict_time`` [s]
``<DWB>.time_granularity`` (``discretize_by_time``)    ``planner.dwa.rollout_step`` [s]
``goal_checker.xy_goal_tolerance`` / ``yaw_...``       ``sim.goal_tolerance`` / ``yaw_tolerance``
``progress_checker.required_movement_radius`` / ...    ``sim.progress.distance`` / ``time``
``local_costmap.robot_radius`` or ``footprint``        ``robot.radius`` or ``robot.footprint``
``global_costmap.inflation_layer.*`` and the static    ``costmap`` (:class:`InflationConfig`), the
layer's ``lethal_cost_threshold`` etc.                 costmap the global path is planned on,
                                                       and ``replanning.costmap``
``global_costmap.<ObstacleLayer>.<source>.``           ``replanning.obstacle_layer.*`` (the
``obstacle_max_range``, ``raytrace_max_range``, ...    first observation source)
``planner_server.expected_planner_frequency`` [Hz]     ``replanning.period = 1 / f`` [s]
``planner_server.<planner>.allow_unknown``             ``replanning.planner.allow_unknown``
=====================================================  =========================================

The ``replanning.*`` values set the global replanning (:mod:`hinav.nav.replanning`); it
stays off unless the scenario says ``replanning: {enabled: true}`` (nav2's replanning
rate is its behaviour tree's ``RateController``; ``expected_planner_frequency`` is the
planner server's rate the closest to it).
``<DWB>`` is the controller plugin whose ``plugin`` is ``dwb_core::DWBLocalPlanner``
(usually ``FollowPath``). Everything else is returned as an *unmapped* line
``key.path: why`` (``ros__parameters`` left out of the path), never silently dropped:
DWB's critics (hinav's DWA scores with the paper's critics), holonomic ``y`` limits that are
not zero, a positive ``min_vel_x``, deadbands, ROS plumbing (frames, topics, frequencies),
the local costmap's inflation (hinav's local planner uses exact clearances to the scan
points, not an inflated local costmap) and every other node of the file.

:func:`hinav.scenario.nav2.load_scenario_with_nav2` overlays the mapped values on a scenario
file before it is validated, so a mapped value out of hinav's range is a one-line error
naming its path. The ``planner.dwa`` keys go to whichever planner runs if its registered
config takes a ``dwa`` section (:func:`overlay`'s ``planner_keys``); no planner is named here.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Collection
from pathlib import Path as FsPath
from typing import Any

from hinav.errors import InputError
from hinav.io.nav2reasons import (
    CONTROLLER_REASONS,
    COSTMAP_REASONS,
    LOCAL_COSTMAP,
    NO_COUNTERPART_DWB,
    PLANNER_REASONS,
)
from hinav.io.yamlio import parse_yaml, read_yaml

ROS_PARAMS = "ros__parameters"
DWB_PLUGIN = "dwb_core::DWBLocalPlanner"
READ_NODES = ("controller_server", "local_costmap", "global_costmap", "planner_server")

# DWB keys that are consistent with hinav when zero: a non-holonomic robot.
_Y_KEYS = ("max_vel_y", "min_vel_y", "acc_lim_y", "decel_lim_y")


def _float(value: Any, path: str, source: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise InputError(f"expected a number, got {value!r}", source=source, field=path)
    return float(value)


def _int(value: Any, path: str, source: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise InputError(f"expected an integer, got {value!r}", source=source, field=path)
    return int(value)


def _flatten(data: Any, prefix: str) -> list[tuple[str, Any]]:
    """Leaf ``(path, value)`` pairs of a nested mapping, ``ros__parameters`` left out."""
    if not isinstance(data, dict):
        return [(prefix, data)]
    out: list[tuple[str, Any]] = []
    for key, value in data.items():
        sub = prefix if key == ROS_PARAMS else (f"{prefix}.{key}" if prefix else str(key))
        out.extend(_flatten(value, sub))
    return out


def _node_params(data: dict[str, Any], node: str) -> dict[str, Any] | None:
    """The ``ros__parameters`` of ``node`` (costmaps nest one level: ``local_costmap:
    local_costmap: ros__parameters:``), or ``None`` when the file has no such node."""
    section = data.get(node)
    if not isinstance(section, dict):
        return None
    if isinstance(section.get(ROS_PARAMS), dict):
        return dict(section[ROS_PARAMS])
    inner = section.get(node)
    if isinstance(inner, dict) and isinstance(inner.get(ROS_PARAMS), dict):
        return dict(inner[ROS_PARAMS])
    return None


def is_nav2_params(data: Any) -> bool:
    """Whether parsed YAML looks like a nav2 params file (a node with ``ros__parameters``)."""
    if not isinstance(data, dict):
        return False
    return any(_node_params(data, str(node)) is not None for node in data)


def _parse_footprint(value: Any, path: str, source: str) -> list[tuple[float, float]] | None:
    """nav2's footprint string ``"[[x, y], ...]"`` (or a YAML list); ``None`` when empty."""
    points = value
    if isinstance(value, str):
        text = value.strip()
        if text in ("", "[]"):
            return None
        try:
            points = json.loads(text)
        except json.JSONDecodeError:
            points = parse_yaml(text, source=source)
    if not isinstance(points, list) or not points:
        raise InputError("footprint must be [[x, y], ...]", source=source, field=path)
    out: list[tuple[float, float]] = []
    for i, p in enumerate(points):
        if not isinstance(p, list) or len(p) != 2:
            raise InputError("footprint must be [[x, y], ...]", source=source, field=f"{path}[{i}]")
        out.append((_float(p[0], path, source), _float(p[1], path, source)))
    return out


class _Mapper:
    def __init__(self, source: str) -> None:
        self.source = source
        self.mapped: dict[str, Any] = {}
        self.unmapped: list[str] = []

    def put(self, dotted: str, value: Any) -> None:
        node = self.mapped
        *parents, leaf = dotted.split(".")
        for p in parents:
            node = node.setdefault(p, {})
        node[leaf] = value

    def has(self, dotted: str) -> bool:
        node: Any = self.mapped
        for p in dotted.split("."):
            if not isinstance(node, dict) or p not in node:
                return False
            node = node[p]
        return True

    def skip(self, path: str, why: str) -> None:
        self.unmapped.append(f"{path}: {why}")

    # ------------------------------------------------------------ controller_server
    def controller_server(self, params: dict[str, Any]) -> None:
        src = self.source
        pre = "controller_server"
        plugin_names: set[str] = set()
        for key in ("controller_plugins", "goal_checker_plugins", "progress_checker_plugins"):
            names = params.get(key, [])
            if isinstance(names, str):
                names = [names]
            if isinstance(names, list):
                plugin_names.update(str(n) for n in names)
        for key in ("progress_checker_plugin", "goal_checker_plugin"):  # Humble and older
            if isinstance(params.get(key), str):
                plugin_names.add(params[key])
        dwb_done = False
        for key, value in params.items():
            path = f"{pre}.{key}"
            if key == "controller_frequency":
                f = _float(value, path, src)
                if f <= 0:
                    raise InputError("must be > 0 [Hz]", source=src, field=path)
                self.put("sim.control_period", 1.0 / f)
            elif key in (
                "controller_plugins",
                "goal_checker_plugins",
                "progress_checker_plugins",
                "progress_checker_plugin",
                "goal_checker_plugin",
            ):
                continue  # only used to find the plugin sections
            elif isinstance(value, dict) and (key in plugin_names or "plugin" in value):
                kind = str(value.get("plugin", ""))
                if kind == DWB_PLUGIN and not dwb_done:
                    self.dwb(value, path)
                    dwb_done = True
                elif kind.endswith("GoalChecker"):
                    self.goal_checker(value, path)
                elif kind.endswith("ProgressChecker"):
                    self.progress_checker(value, path)
                elif kind == DWB_PLUGIN:
                    self.skip(path, "a second DWB controller; hinav maps the first one only")
                else:
                    self.skip(
                        path, f"plugin {kind or '(none)'}: hinav maps {DWB_PLUGIN}'s parameters"
                    )
            else:
                self.skip_leaves(value, path, CONTROLLER_REASONS.get(key, "no counterpart"))

    def skip_leaves(self, value: Any, path: str, why: str) -> None:
        for leaf, _ in _flatten(value, path):
            self.skip(leaf, why)

    def goal_checker(self, params: dict[str, Any], pre: str) -> None:
        for key, value in params.items():
            path = f"{pre}.{key}"
            if key == "plugin":
                continue
            if key == "xy_goal_tolerance":
                self.put("sim.goal_tolerance", _float(value, path, self.source))
            elif key == "yaw_goal_tolerance":
                self.put("sim.yaw_tolerance", _float(value, path, self.source))
            else:
                self.skip_leaves(value, path, "no counterpart in hinav's goal checker")

    def progress_checker(self, params: dict[str, Any], pre: str) -> None:
        for key, value in params.items():
            path = f"{pre}.{key}"
            if key == "plugin":
                continue
            if key == "required_movement_radius":
                self.put("sim.progress.distance", _float(value, path, self.source))
            elif key == "movement_time_allowance":
                self.put("sim.progress.time", _float(value, path, self.source))
            else:
                self.skip_leaves(value, path, "no counterpart in hinav's progress checker")

    def dwb(self, params: dict[str, Any], pre: str) -> None:
        src = self.source
        critic_names = params.get("critics", [])
        # critic names are strings; anything else in the list (a nested list) is no name
        critic_names = (
            {str(c) for c in critic_names if isinstance(c, str | int | float)}
            if isinstance(critic_names, list)
            else set()
        )
        by_time = bool(params.get("discretize_by_time", False))
        max_vel_x = params.get("max_vel_x")
        for key, value in params.items():
            path = f"{pre}.{key}"
            if key == "plugin":
                continue
            if key == "max_vel_x":
                self.put("robot.max_speed", _float(value, path, src))
            elif key == "max_speed_xy":
                v = _float(value, path, src)
                if max_vel_x is None or 0 < v < _float(max_vel_x, f"{pre}.max_vel_x", src):
                    self.put("robot.max_speed", v)
                elif v > 0:
                    self.skip(path, "not below max_vel_x, so max_vel_x limits the speed")
            elif key == "min_vel_x":
                v = _float(value, path, src)
                if v <= 0:
                    self.put("robot.min_speed", v)
                else:
                    self.skip(path, "hinav needs min_speed <= 0 (the robot must be able to stop)")
            elif key == "max_vel_theta":
                self.put("robot.max_yaw_rate", abs(_float(value, path, src)))
            elif key == "acc_lim_x":
                self.put("robot.max_accel", abs(_float(value, path, src)))
            elif key == "decel_lim_x":
                self.put("robot.max_decel", abs(_float(value, path, src)))
            elif key == "acc_lim_theta":
                self.put("robot.max_yaw_accel", abs(_float(value, path, src)))
            elif key == "decel_lim_theta":
                d = abs(_float(value, path, src))
                acc = params.get("acc_lim_theta")
                if acc is None or abs(d - abs(_float(acc, f"{pre}.acc_lim_theta", src))) > 1e-12:
                    self.skip(path, "hinav has one yaw acceleration limit (acc_lim_theta)")
            elif key in _Y_KEYS:
                if _float(value, path, src) != 0.0:
                    self.skip(path, "hinav's robots are not holonomic (no lateral velocity)")
            elif key == "vy_samples":
                if any(_float(params.get(k, 0.0), path, src) != 0.0 for k in _Y_KEYS[:2]):
                    self.skip(path, "hinav's robots are not holonomic (no lateral velocity)")
            elif key == "vx_samples":
                self.put("planner.dwa.v_samples", _int(value, path, src))
            elif key == "vtheta_samples":
                self.put("planner.dwa.w_samples", _int(value, path, src))
            elif key == "sim_time":
                self.put("planner.dwa.predict_time", _float(value, path, src))
            elif key == "time_granularity":
                if by_time:
                    self.put("planner.dwa.rollout_step", _float(value, path, src))
                else:
                    self.skip(path, "used by DWB only with discretize_by_time: true")
            elif key in critic_names or (isinstance(value, dict) and key[:1].isupper()):
                self.skip_leaves(
                    value,
                    path,
                    "DWB critic; hinav's DWA uses the paper's critics (planner.dwa.critics)",
                )
            elif "." in key and key.split(".", 1)[0] in critic_names:
                self.skip(path, "DWB critic parameter; hinav's DWA uses the paper's critics")
            else:
                self.skip_leaves(value, path, NO_COUNTERPART_DWB.get(key, "no counterpart"))

    # ------------------------------------------------------------ costmaps
    def costmap(self, params: dict[str, Any], node: str) -> None:
        src = self.source
        is_global = node == "global_costmap"
        plugins = params.get("plugins", [])
        plugins = set(plugins) if isinstance(plugins, list) else set()
        for key, value in params.items():
            path = f"{node}.{key}"
            if key == "robot_radius":
                r = _float(value, path, src)
                if isinstance(params.get("footprint"), str | list) and _parse_footprint(
                    params["footprint"], f"{node}.footprint", src
                ):
                    self.skip(path, "nav2 ignores robot_radius when a footprint is given")
                elif self.has("robot.footprint") or self.has("robot.radius"):
                    self.skip(path, "the robot's shape is already taken from local_costmap")
                else:
                    self.put("robot.radius", r)
            elif key == "footprint":
                poly = _parse_footprint(value, path, src)
                if poly is None:
                    continue  # "[]": nav2 then uses robot_radius
                if self.has("robot.footprint") or self.has("robot.radius"):
                    self.skip(path, "the robot's shape is already taken from local_costmap")
                else:
                    self.put("robot.footprint", [list(p) for p in poly])
            elif key in ("lethal_cost_threshold", "track_unknown_space", "trinary_costmap"):
                if is_global:
                    conv = _int if key == "lethal_cost_threshold" else _bool
                    self.put(f"costmap.{key}", conv(value, path, src))
                else:
                    self.skip(path, LOCAL_COSTMAP)
            elif isinstance(value, dict) and (key in plugins or "plugin" in value):
                kind = str(value.get("plugin", ""))
                if kind.endswith("InflationLayer") and is_global:
                    self.inflation(value, path)
                elif kind.endswith("InflationLayer"):
                    self.skip_leaves(value, path, LOCAL_COSTMAP)
                elif kind.endswith("ObstacleLayer") and is_global:
                    self.obstacle_layer(value, path)
                elif kind.endswith("StaticLayer") and is_global:
                    self.skip_leaves(
                        value, path, "hinav's global planner reads the scenario's world.map"
                    )
                else:
                    self.skip_leaves(
                        value,
                        path,
                        f"costmap layer {kind or '(none)'}: hinav senses obstacles "
                        "from the scan directly",
                    )
            else:
                self.skip_leaves(value, path, COSTMAP_REASONS.get(key, "no counterpart"))

    def inflation(self, params: dict[str, Any], pre: str) -> None:
        src = self.source
        for key, value in params.items():
            path = f"{pre}.{key}"
            if key == "plugin":
                continue
            if key in ("inflation_radius", "cost_scaling_factor"):
                self.put(f"costmap.{key}", _float(value, path, src))
            elif key in ("inflate_unknown", "inflate_around_unknown"):
                self.put(f"costmap.{key}", _bool(value, path, src))
            elif key == "enabled":
                if not _bool(value, path, src):
                    self.skip(path, "hinav always inflates the global costmap")
            else:
                self.skip_leaves(value, path, "no counterpart in hinav's inflation layer")

    def obstacle_layer(self, params: dict[str, Any], pre: str) -> None:
        """The global costmap's obstacle layer: its first observation source's ranges and
        switches go to the replanning's rolling costmap."""
        src = self.source
        names = params.get("observation_sources", "")
        sources = names.split() if isinstance(names, str) else []
        for key, value in params.items():
            path = f"{pre}.{key}"
            if key in ("plugin", "observation_sources"):
                continue
            if isinstance(value, dict) and key in sources[:1]:
                for sub, v in value.items():
                    sub_path = f"{path}.{sub}"
                    if sub in _OBSTACLE_RANGES:
                        self.put(f"replanning.obstacle_layer.{sub}", _float(v, sub_path, src))
                    elif sub in ("clearing", "marking", "inf_is_valid"):
                        self.put(f"replanning.obstacle_layer.{sub}", _bool(v, sub_path, src))
                    else:
                        self.skip_leaves(v, sub_path, "no counterpart in hinav's obstacle layer")
            elif isinstance(value, dict) and key in sources:
                self.skip_leaves(value, path, "hinav's obstacle layer reads one source, the lidar")
            elif key == "enabled" and _bool(value, path, src):
                continue  # replanning.enabled switches it on
            elif key == "combination_method" and value == 1:
                continue  # the maximum, as hinav combines
            else:
                self.skip_leaves(value, path, "no counterpart in hinav's obstacle layer")

    # ------------------------------------------------------------ planner_server
    def planner_server(self, params: dict[str, Any]) -> None:
        src = self.source
        names = params.get("planner_plugins", [])
        names = {str(n) for n in names} if isinstance(names, list) else set()
        for key, value in params.items():
            path = f"planner_server.{key}"
            if key == "expected_planner_frequency":
                f = _float(value, path, src)
                if f < 0:
                    raise InputError("must be >= 0 [Hz]", source=src, field=path)
                if f > 0:
                    self.put("replanning.period", 1.0 / f)
                else:
                    self.skip(path, "0 switches nav2's check off; replanning.period is kept")
            elif isinstance(value, dict) and (key in names or "plugin" in value):
                for sub, v in value.items():
                    if sub == "allow_unknown":
                        self.put("replanning.planner.allow_unknown", _bool(v, f"{path}.{sub}", src))
                    elif sub != "plugin":
                        self.skip_leaves(
                            v, f"{path}.{sub}", "hinav's global planner: replanning.planner"
                        )
            else:
                self.skip_leaves(value, path, PLANNER_REASONS.get(key, "no counterpart"))


_OBSTACLE_RANGES = (
    "obstacle_max_range",
    "obstacle_min_range",
    "raytrace_max_range",
    "raytrace_min_range",
)


def _bool(value: Any, path: str, source: str) -> bool:
    if not isinstance(value, bool):
        raise InputError(f"expected true or false, got {value!r}", source=source, field=path)
    return value


def map_nav2_params(data: Any, *, source: str = "nav2 params") -> tuple[dict[str, Any], list[str]]:
    """Map parsed nav2 parameters onto hinav's settings; see the module docstring.

    Args:
        data: The parsed YAML (a mapping of node name -> ``{ros__parameters: ...}``).
        source: Name of the file for error messages.

    Returns:
        ``(mapped, unmapped)``: ``mapped`` holds scenario sections (``robot``, ``sim``,
        ``planner``) plus ``costmap`` (:class:`~hinav.planning.costmap.InflationConfig`
        fields for planning the global path); ``unmapped`` lists ``"key.path: why"``.

    Raises:
        InputError: Not a nav2 params file, or a mapped value of the wrong type.
    """
    if not is_nav2_params(data):
        raise InputError("not a nav2 params file (no node with ros__parameters)", source=source)
    m = _Mapper(source)
    for node in READ_NODES:  # local_costmap before global_costmap: the robot's shape
        params = _node_params(data, node)
        if params is None:
            continue
        if node == "controller_server":
            m.controller_server(params)
        elif node == "planner_server":
            m.planner_server(params)
        else:
            m.costmap(params, node)
    for node in data:
        if str(node) not in READ_NODES:
            m.skip(str(node), f"node not read (hinav maps {', '.join(READ_NODES)})")
    return m.mapped, m.unmapped


def load_nav2_params(path: str | FsPath) -> tuple[dict[str, Any], list[str]]:
    """Read a nav2 params YAML file and map it; see :func:`map_nav2_params`."""
    return map_nav2_params(read_yaml(path), source=str(path))


def _merge(base: dict[str, Any], over: dict[str, Any]) -> dict[str, Any]:
    out = dict(base)
    for key, value in over.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = _merge(out[key], value)
        else:
            out[key] = value
    return out


PlannerKeys = Callable[[str | None], Collection[str]]
"""The top-level parameters a planner takes (its config model's fields), by name (``None``:
the default planner); the scenario layer answers from the planner registry."""


def overlay(
    scenario_data: dict[str, Any],
    mapped: dict[str, Any],
    *,
    planner: str | None = None,
    planner_keys: PlannerKeys | None = None,
) -> tuple[dict[str, Any], list[str]]:
    """Overlay mapped nav2 values on raw scenario data.

    Args:
        scenario_data: The scenario file's parsed YAML.
        mapped: The first result of :func:`map_nav2_params`.
        planner: The planner that will run (``None``: the scenario's, else the default).
        planner_keys: What that planner takes; a mapped ``planner`` section it does not
            take (the DWA's sampling parameters for a planner without a DWA) is left out
            with a warning. ``None``: everything is applied.

    Returns:
        ``(data, warnings)``: the new raw scenario data (the ``costmap`` entry is not a
        scenario section and is left out) and what the overlay had to adjust.
    """
    warnings: list[str] = []
    sections = {k: v for k, v in mapped.items() if k != "costmap"}
    data = dict(scenario_data)
    robot = sections.get("robot", {})
    if "footprint" in robot and isinstance(data.get("robot"), dict):
        data["robot"] = {k: v for k, v in data["robot"].items() if k != "radius"}
    if "radius" in robot and isinstance(data.get("robot"), dict):
        data["robot"] = {k: v for k, v in data["robot"].items() if k != "footprint"}
    planner_section = sections.get("planner")
    if planner_section is not None and planner_keys is not None:
        scn_planner = data.get("planner") if isinstance(data.get("planner"), dict) else {}
        chosen = planner or (scn_planner or {}).get("name")
        takes = planner_keys(chosen)
        dropped = [key for key in planner_section if key not in takes]
        if dropped:
            kept = {k: v for k, v in planner_section.items() if k not in dropped}
            sections = {k: v for k, v in sections.items() if k != "planner"}
            if kept:
                sections["planner"] = kept
            name = chosen if chosen is not None else "(default)"
            for key in dropped:
                warnings.append(
                    f"planner {name!r} has no {key} parameters: the DWB sampling keys "
                    f"(planner.{key}.*) are not used"
                )
    data = _merge(data, sections)
    sim = data.get("sim")
    if isinstance(sim, dict) and "control_period" in sim:
        period = float(sim["control_period"])
        dt = float(sim.get("dt", 0.02))
        ratio = period / dt
        if abs(ratio - round(ratio)) > 1e-6 or round(ratio) < 1:
            new_dt = period / max(1, math.ceil(ratio))
            sim = dict(sim, dt=new_dt)
            data["sim"] = sim
            warnings.append(
                f"sim.dt {dt:g} s -> {new_dt:.6g} s so that the control period "
                f"{period:g} s is a whole number of physics steps"
            )
    return data, warnings


__all__ = [
    "PlannerKeys",
    "is_nav2_params",
    "load_nav2_params",
    "map_nav2_params",
    "overlay",
]
