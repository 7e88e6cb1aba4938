"""Shared pieces of the fuzz tests: valid seed documents, mutation strategies, the targets.

Every target takes one generated input through an input path of hinav the way the CLI
does, and accepts only hinav's own validation error (:class:`~hinav.errors.InputError`,
one line naming the field) or success; anything else (another exception, a traceback, a
run longer than :data:`HANG_S`) fails the test. The count of inputs tried per path is
kept in :data:`TRIED` and printed at the end of the session (``tests/fuzz/conftest.py``).
"""

from __future__ import annotations

import contextlib
import copy
import math
import os
import resource
import signal
import traceback
from collections import Counter
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import yaml
from hypothesis import HealthCheck, settings
from hypothesis import strategies as st

from hinav.errors import InputError

TRIED: Counter[str] = Counter()
"""Inputs tried per input path in this session."""
ACCEPTED: Counter[str] = Counter()
"""Of those, inputs hinav accepted (and ran, where the path runs an episode)."""

FAST_EXAMPLES = int(os.environ.get("HINAV_FUZZ_EXAMPLES", "300"))
"""Examples per input path in ``make test`` (``HINAV_FUZZ_EXAMPLES`` to change)."""
LONG_EXAMPLES = int(os.environ.get("HINAV_FUZZ_LONG", "10000"))
"""Examples per input path in the ``slow``-marked long run."""
HANG_S = float(os.environ.get("HINAV_FUZZ_HANG_S", "30"))
"""An input that keeps hinav busy this long [s] is a hang."""


RANDOM = os.environ.get("HINAV_FUZZ_RANDOM", "") not in ("", "0")
"""Draw fresh inputs in ``make test`` too (it replays a fixed sequence by default)."""


def fuzz_settings(examples: int) -> settings:
    """Hypothesis settings for a fuzz target: no deadline, no example database.

    The short run (``make test``, CI) replays the same derandomised inputs every time, so
    a CI result is reproducible; the long run (``make test-slow``) and
    ``HINAV_FUZZ_RANDOM=1`` draw fresh ones, to find what the fixed sequence does not.
    """
    return settings(
        max_examples=examples,
        deadline=None,
        database=None,
        derandomize=examples < LONG_EXAMPLES and not RANDOM,
        suppress_health_check=[
            HealthCheck.too_slow,
            HealthCheck.data_too_large,
            HealthCheck.filter_too_much,
            HealthCheck.function_scoped_fixture,
        ],
    )


class Hang(Exception):
    """An input kept hinav busy longer than :data:`HANG_S`."""


MEMORY_MB = float(os.environ.get("HINAV_FUZZ_MEMORY_MB", "2000"))
"""An input may make hinav allocate at most this much more memory [MB] (else MemoryError)."""
SESSION_MEMORY_MB = float(os.environ.get("HINAV_FUZZ_SESSION_MB", "8000"))
"""The whole fuzz session may grow by at most this much address space [MB]."""


def _vm_size() -> int:
    """This process's virtual memory size [bytes] (0 where /proc is missing)."""
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("VmSize:"):
                return int(line.split()[1]) * 1024
    except OSError:
        pass
    return 0


def cap_address_space(memory_mb: float) -> tuple[int, int]:
    """Lower the soft address-space limit to this process's size plus ``memory_mb`` [MB]
    (never above the hard limit); returns the limits before, to restore."""
    limits = resource.getrlimit(resource.RLIMIT_AS)
    base = _vm_size()
    if base:
        soft = base + int(memory_mb * 2**20)
        if limits[1] != resource.RLIM_INFINITY:
            soft = min(soft, limits[1])
        resource.setrlimit(resource.RLIMIT_AS, (soft, limits[1]))
    return limits


@contextlib.contextmanager
def no_hang(seconds: float = HANG_S, memory_mb: float = MEMORY_MB) -> Iterator[None]:
    """Raise :class:`Hang` in the body after ``seconds`` (SIGALRM; main thread only), and
    ``MemoryError`` when it allocates more than ``memory_mb`` (the soft address-space
    limit, so that a runaway allocation fails instead of exhausting a shared machine)."""

    def _alarm(signum: int, frame: Any) -> None:
        raise Hang(f"no answer within {seconds:.0f} s")

    old = signal.signal(signal.SIGALRM, _alarm)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    limits = cap_address_space(memory_mb)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0.0)
        signal.signal(signal.SIGALRM, old)
        resource.setrlimit(resource.RLIMIT_AS, limits)


class Crash(AssertionError):
    """hinav raised something other than its own validation error (the message holds the
    traceback as text)."""


# ============================================================================ documents

SCENARIO: dict[str, Any] = {
    "name": "fuzz",
    "robot": {
        "model": "unicycle",
        "radius": 0.15,
        "max_speed": 0.3,
        "max_yaw_rate": 1.0,
        "max_accel": 0.5,
        "max_yaw_accel": 2.0,
        "safety_margin": 0.1,
    },
    "start": [0.0, 0.0, 0.0],
    "goal": [4.0, 0.0],
    "global_path": {"points": [[0.0, 0.0], [2.0, 0.0], [4.0, 0.0]], "corner_radius": 0.0},
    "world": {
        "bounds": [-1.0, -2.0, 5.0, 2.0],
        "obstacles": [
            {"circle": {"center": [2.0, 0.6], "radius": 0.2}},
            {"box": {"center": [3.0, -0.8], "size": [0.4, 0.3], "yaw": 0.3}},
            {"polygon": {"points": [[1.0, 1.0], [1.5, 1.0], [1.2, 1.5]]}},
            {
                "moving": {
                    "circle": {"radius": 0.2},
                    "waypoints": [[3.0, 1.5], [3.0, -1.5]],
                    "speed": 0.3,
                    "mode": "pingpong",
                }
            },
        ],
    },
    "sensor": {"lidar": {"range": 5.0, "beams": 90, "noise_std": 0.01}},
    "sim": {"dt": 0.05, "control_period": 0.1, "max_time": 0.3, "goal_tolerance": 0.2},
    "planner": {"name": "improved-dwa", "lookahead": 2.0, "dwa": {"v_samples": 5}},
    "controller": {"name": "mpc", "horizon": 6, "backend": "osqp"},
    "safety": {"enabled": True, "stop_margin": 0.03, "reaction_time": 0.2},
    "faults": {
        "start": 0.0,
        "lidar": {"noise_std": 0.01, "beam_dropout": 0.1, "scan_dropout": 0.3, "spurious": 0.05},
        "pose": {"noise_std": 0.01, "jump_at": [0.1], "jump_size": 0.1, "nan_at": [0.25]},
        "actuation": {"delay": 0.05, "slip": 0.2, "speed_scale": 0.8},
        "mpc": {"failure_rate": 0.3, "deadline_miss_rate": 0.2},
        "obstacles": [{"time": 0.1, "distance": 0.3, "duration": 0.1}],
    },
    "seed": 3,
}
"""A small valid scenario that touches every section (a 0.3 s episode)."""

MAP_YAML: dict[str, Any] = {
    "image": "map.pgm",
    "resolution": 0.1,
    "origin": [-1.0, -1.0, 0.0],
    "negate": 0,
    "occupied_thresh": 0.65,
    "free_thresh": 0.196,
    "mode": "trinary",
}

NAV2: dict[str, Any] = {
    "controller_server": {
        "ros__parameters": {
            "controller_frequency": 10.0,
            "controller_plugins": ["FollowPath"],
            "progress_checker": {"required_movement_radius": 0.5, "movement_time_allowance": 10.0},
            "general_goal_checker": {"xy_goal_tolerance": 0.25, "yaw_goal_tolerance": 0.25},
            "FollowPath": {
                "plugin": "dwb_core::DWBLocalPlanner",
                "min_vel_x": 0.0,
                "max_vel_x": 0.26,
                "max_vel_theta": 1.0,
                "acc_lim_x": 2.5,
                "decel_lim_x": -2.5,
                "acc_lim_theta": 3.2,
                "vx_samples": 10,
                "vtheta_samples": 10,
                "sim_time": 1.0,
                "critics": ["BaseObstacle", "GoalDist"],
            },
        }
    },
    "local_costmap": {"local_costmap": {"ros__parameters": {"robot_radius": 0.2}}},
    "global_costmap": {
        "global_costmap": {
            "ros__parameters": {
                "robot_radius": 0.2,
                "inflation_layer": {"cost_scaling_factor": 3.0, "inflation_radius": 0.55},
            }
        }
    },
}

ROS2_PARAMS: dict[str, Any] = {
    "hinav": {
        "ros__parameters": {
            "robot": {"radius": 0.15, "max_speed": 0.3},
            "planner": {"name": "improved-dwa"},
            "controller": {"name": "pid"},
            "control_rate": 10.0,
            "goal_tolerance": 0.2,
            "laser_offset": [0.0, 0.0, 0.0],
            "topics": {"odom": "/odom", "scan": "/scan"},
        }
    }
}


def pgm(width: int, height: int, maxval: int = 255, fill: int = 254) -> bytes:
    """A binary PGM image."""
    header = f"P5\n# fuzz\n{width} {height}\n{maxval}\n".encode()
    sample = 2 if maxval > 255 else 1
    return header + bytes([fill % 256]) * (width * height * sample)


# ============================================================================ strategies

NAMES = st.sampled_from(
    [
        "improved-dwa", "dwa", "none", "mpc", "adaptive-mpc", "pid", "dwa-direct", "casadi",
        "osqp", "unicycle", "bicycle", "pingpong", "loop", "once", "trinary", "scale", "raw",
        "standard", "improved", "fixed", "adaptive", "kind", "speed", "horizon_end", "",
    ]
)  # fmt: skip
KEYS = st.sampled_from(
    [
        "name", "radius", "footprint", "max_speed", "min_speed", "horizon", "np_max",
        "np_min", "v_samples", "w_samples", "predict_time", "beams", "range", "fov", "dt",
        "control_period", "max_time", "enabled", "delay", "outages", "jump_at", "image",
        "resolution", "origin", "mode", "negate", "ros__parameters", "unknown_key",
        "subgoal", "dwa", "tracking", "backend_options", "critics", "seed", "time",
    ]
)  # fmt: skip

FLOATS = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0.0, -0.0, 1e-12, -1.0, 0.5, 1.0, 2.0, 1e3, 1e9, 1e300, math.pi]),
)
SCALARS = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(min_value=-(2**64), max_value=2**64),
    st.sampled_from([0, 1, -1, 2, 3, 10, 100, 10**6, 10**9]),
    FLOATS,
    st.text(max_size=12),
    NAMES,
)
VALUES = st.recursive(
    SCALARS,
    lambda inner: st.one_of(
        st.lists(inner, max_size=5), st.dictionaries(KEYS | st.text(max_size=6), inner, max_size=4)
    ),
    max_leaves=12,
)


def _paths(doc: Any, prefix: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    """Every path into a nested dict/list document (the root is ``()``)."""
    out = [prefix]
    if isinstance(doc, dict):
        for k, v in doc.items():
            out += _paths(v, (*prefix, k))
    elif isinstance(doc, list):
        for i, v in enumerate(doc):
            out += _paths(v, (*prefix, i))
    return out


def _get(doc: Any, path: tuple[Any, ...]) -> Any:
    for p in path:
        doc = doc[p]
    return doc


_OPS = ["tweak"] * 4 + ["replace", "delete", "add", "grow", "number"]
_FACTORS = [0.0, -1.0, 0.5, 2.0, 10.0, 1e3, 1e6, 1e-3, 1e-9, 1.0000001]


def mutate(doc: Any, data: st.DataObject, max_edits: int = 4) -> Any:
    """A copy of ``doc`` with up to ``max_edits`` random edits: a number scaled (most
    often, so that many inputs stay valid and reach the code behind the validation), a
    value replaced (by a scalar, a container or a near-miss number), a key deleted or
    added, a list grown or emptied."""
    out = copy.deepcopy(doc)
    for _ in range(data.draw(st.integers(0, max_edits), label="edits")):
        paths = _paths(out)
        path = data.draw(st.sampled_from(paths), label="path")
        op = data.draw(st.sampled_from(_OPS), "op")
        if path == ():
            if op == "replace":
                out = data.draw(VALUES, label="root")
            continue
        parent, key = _get(out, path[:-1]), path[-1]
        target = parent[key]
        if op == "tweak" and isinstance(target, int | float) and not isinstance(target, bool):
            factor = data.draw(st.sampled_from(_FACTORS), label="factor")
            parent[key] = type(target)(target * factor) if math.isfinite(factor) else factor
        elif op == "replace":
            parent[key] = data.draw(VALUES, label="value")
        elif op == "number":
            parent[key] = data.draw(FLOATS | st.integers(-(10**12), 10**12), label="number")
        elif op == "delete":
            del parent[key]
        elif op == "add" and isinstance(target, dict):
            target[data.draw(KEYS, label="key")] = data.draw(VALUES, label="value")
        elif op == "grow" and isinstance(target, list):
            if target and data.draw(st.booleans(), label="dup"):
                target.append(copy.deepcopy(target[-1]))
            else:
                target.clear()
        else:
            parent[key] = data.draw(VALUES, label="value")
    return out


def dump(doc: Any) -> str:
    """YAML text of a document (nan/inf allowed, as YAML writes them)."""
    return yaml.safe_dump(doc, sort_keys=False, allow_unicode=True)


def text_edits(text: str, data: st.DataObject, max_edits: int = 6) -> str:
    """``text`` with a few characters inserted, deleted or replaced at random places."""
    chars = st.sampled_from(list(":-[]{},#&*!|>'\"%@`\n\t ") + list("0123456789.eE+-abcxyz"))
    out = text
    for _ in range(data.draw(st.integers(1, max_edits), label="text edits")):
        i = data.draw(st.integers(0, len(out)), label="at")
        op = data.draw(st.sampled_from(["insert", "delete", "replace"]), label="text op")
        c = data.draw(chars | st.characters(), label="char")
        if op == "insert":
            out = out[:i] + c + out[i:]
        elif op == "delete":
            out = out[:i] + out[i + 1 :]
        else:
            out = out[:i] + c + out[i + 1 :]
    return out


# ============================================================================ targets


def short_run(scenario: Any) -> None:
    """Build the stack for a validated scenario and run a few control cycles of it."""
    from hinav.scenario.spec import build_scenario
    from hinav.sim.episode import run_episode

    spec = scenario.spec
    sim = spec.sim.model_copy(update={"max_time": min(spec.sim.max_time, 0.3)})
    short = build_scenario(spec.model_copy(update={"sim": sim}), source=scenario.source)
    run_episode(short)


def attempt(key: str, body: Callable[[], object]) -> str:
    """Run ``body`` on one input of path ``key``: ``"ok"``, ``"refused"`` (a one-line
    :class:`InputError`), or :class:`Crash` / :class:`Hang` with the traceback as text.

    The crash is raised outside the ``except`` block and holds no frames, so a failing
    example (hypothesis keeps and replays them) keeps no memory alive.
    """
    TRIED[key] += 1
    error: str | None = None
    try:
        with no_hang():
            body()
    except InputError as exc:
        msg = str(exc)
        if "\n" in msg or not msg.strip():
            error = f"InputError not on one line: {msg!r}"
        else:
            return "refused"
    except Exception as exc:
        error = f"{type(exc).__name__}: {exc}\n" + "".join(traceback.format_exception(exc))
    if error is not None:
        raise Crash(error)
    ACCEPTED[key] += 1
    return "ok"


def scenario_file(text: str, directory: Path, *, run: bool = True) -> str:
    """``hinav validate`` + a short ``hinav run`` of a scenario file's text."""

    def body() -> None:
        from hinav.scenario.spec import load_scenario
        from hinav.scenario.stack import build_navigator

        path = directory / "scenario.yaml"
        # a lone surrogate cannot be UTF-8: it is written as the invalid bytes a user's
        # broken file would hold, and hinav must refuse them in one line
        path.write_bytes(text.encode("utf-8", "surrogatepass"))
        scn = load_scenario(path)
        build_navigator(scn)
        if run:
            short_run(scn)

    return attempt("scenario YAML", body)


def map_files(doc: Any, image: bytes, image_name: str, directory: Path) -> str:
    """``load_map`` of a map YAML and its image."""

    def body() -> None:
        from hinav.io.mapio import load_map

        (directory / image_name).write_bytes(image)
        path = directory / "map.yaml"
        path.write_text(dump(doc), encoding="utf-8")
        load_map(path, warn=lambda _w: None)

    return attempt("map YAML + PGM", body)


def component_params(
    planner: str, controller: str, planner_params: Any, controller_params: Any, base: Any
) -> str:
    """A planner/controller section's parameters through ``build_navigator`` (in
    ``run_episode``) and a short run."""

    def body() -> None:
        from hinav.sim.episode import run_episode

        if not isinstance(planner_params, dict) or not isinstance(controller_params, dict):
            raise InputError("parameters must be a mapping", field="planner")
        run_episode(
            base,
            planner=planner,
            controller=controller,
            planner_params=planner_params,
            controller_params=controller_params,
        )

    return attempt("planner/controller params", body)


def nav2_file(doc: Any, scenario: Path, directory: Path) -> str:
    """``hinav validate NAV2`` and ``load_scenario_with_nav2`` + ``build_navigator``."""

    def body() -> None:
        from hinav.io.nav2params import map_nav2_params
        from hinav.scenario.nav2 import load_scenario_with_nav2
        from hinav.scenario.stack import build_navigator

        path = directory / "nav2.yaml"
        path.write_text(dump(doc), encoding="utf-8")
        map_nav2_params(doc, source=str(path))
        scn, _ = load_scenario_with_nav2(scenario, path)
        build_navigator(scn)

    return attempt("nav2 params", body)


def ros2_params(doc: Any, directory: Path) -> str:
    """``hinav ros2 --params``'s validation: the params file and the navigator it builds."""

    def body() -> None:
        from hinav.ros2.config import load_node_config
        from hinav.ros2.core import NavigatorCore

        path = directory / "ros2.yaml"
        path.write_text(dump(doc), encoding="utf-8")
        config, base = load_node_config(path)
        NavigatorCore(config, base)

    return attempt("ros2 params", body)


__all__ = [
    "FAST_EXAMPLES",
    "LONG_EXAMPLES",
    "MAP_YAML",
    "NAV2",
    "ROS2_PARAMS",
    "SCENARIO",
    "TRIED",
    "attempt",
    "component_params",
    "dump",
    "fuzz_settings",
    "map_files",
    "mutate",
    "nav2_file",
    "no_hang",
    "pgm",
    "ros2_params",
    "scenario_file",
    "short_run",
    "text_edits",
]
