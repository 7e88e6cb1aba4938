"""MRPB 1.0 (Mobile Robot Local Planning Benchmark) scenes and start/goal tests.

Reads the copy of MRPB in ``<data>/mrpb`` (see its README; where: :mod:`hinav.io.datasets`):

* ``map10cm/<scene>/map.yaml`` (+ ``map.pgm``): the scenes at 0.1 m/px, 380 x 380 px with
  origin (-19, -19), the maps ``move_base_benchmark.launch`` uses by default; ``maps/<scene>``
  holds the same scenes at 0.05 m/px;
* ``map10cm/<scene>/config.txt``: up to three tests as ROS launch ``<arg>`` lines;
* ``mrpb_start_goal.csv``: the 32 tests of all those files, one row each
  (``scenario,test,start_x,start_y,start_yaw,goal_x,goal_y,goal_yaw``, map frame, m and rad).

Scenes come in three kinds (:attr:`MrpbTest.kind`):

* ``static``: the robot's prior map is the true map (maze, narrow_graph, office01add,
  office02, room02, shopping_mall, track);
* ``partially_unknown``: ``<scene>_partially_unknown`` is the *prior* map given to the
  planner and the full ``<scene>`` map is the true world, which has more obstacles;
* ``dynamic`` (office02_dynamic, shopping_mall_dynamic, six_people): a static scene with
  pedestrians (:data:`DYNAMIC_MAPS`: office02 and shopping_mall with 2 each; six_people is
  an empty ground plane with 6, and has no map). The data copy has no pedestrian data (the
  Gazebo worlds were not copied); :data:`PEDESTRIANS` transcribes the scripted actor
  trajectories of MRPB's ``gazebo_world/world/<scene>.world`` (commit ``ae2d4aa``): each
  actor walks a closed polyline of timed waypoints, in the map frame (the maps were made
  from the same Gazebo worlds, centred on its origin), and repeats it (a Gazebo script
  loops by default). :func:`pedestrians` turns them into ``world.people`` entries (see its
  docstring for what is kept and what is chosen where the worlds say nothing), with the
  model parameters :data:`PEDESTRIAN_CROWD`.

Every problem with a file (missing, a malformed CSV row, an unknown scene) is an
:class:`~hinav.errors.InputError` naming the file and the line.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Final, Literal

import numpy as np

from hinav._types import FloatArray
from hinav.errors import InputError
from hinav.io.barn import dataset_csv_rows
from hinav.io.datasets import dataset_dir

STATIC_SCENES: Final = (
    "maze",
    "narrow_graph",
    "office01add",
    "office02",
    "room02",
    "shopping_mall",
    "track",
)
"""Scenes whose prior map is the true map."""
PARTIALLY_UNKNOWN: Final = {
    "office02_partially_unknown": "office02",
    "shopping_mall_partially_unknown": "shopping_mall",
}
"""Scenes whose map is only the prior: scene name -> the full map (the true world)."""
DYNAMIC_SCENES: Final = ("office02_dynamic", "shopping_mall_dynamic", "six_people")
"""Scenes with pedestrians."""
DYNAMIC_MAPS: Final[dict[str, str | None]] = {
    "office02_dynamic": "office02",
    "shopping_mall_dynamic": "shopping_mall",
    "six_people": None,
}
"""Dynamic scene -> the static scene whose map is its world (``None``: an empty plane; the
Gazebo world ``six_people.world`` holds only the ground plane and the actors)."""

PEDESTRIANS: Final[dict[str, tuple[tuple[tuple[float, float, float], ...], ...]]] = {
    "six_people": (
        ((0, 1, 5), (20, 1, 0), (25, 1, 0), (45, 1, 5), (50, 1, 5)),
        ((0, -4, 7), (15, 0, 7), (20, 0, 7), (40, -4, 7)),
        ((0, -1, 8), (20, 4, 8), (25, 3, 8), (40, 0, 5), (45, 1, 6), (60, 3, 8), (65, 2, 8),
         (80, -1, 8)),
        ((0, -1, 8), (30, -1, 3), (35, -1, 2), (70, -1, 8), (75, -1, 8)),
        ((0, -3, 3), (30, 1, -1), (40, 1, -1), (65, -3, 3)),
        ((0, -2, 2), (35, 3, 1), (45, 3, 1), (70, -2, 2)),
    ),
    "office02_dynamic": (
        ((0, 0, 8), (20, 0, 4), (25, 1, 4), (45, 7, 4), (50, 6, 4), (65, 0, 4), (70, 0, 5),
         (80, 0, 8)),
        ((0, -1, 8), (20, 4, 8), (25, 3, 8), (40, 0, 5), (45, 1, 6), (60, 3, 8), (65, 2, 8),
         (80, -1, 8)),
    ),
    "shopping_mall_dynamic": (
        ((0, 1, 6), (20, 1, 0), (25, 1, 0), (45, 1, 6), (50, 1, 6)),
        ((0, -8, 7), (20, 0, 7), (30, 0, 7), (50, -8, 7)),
    ),
}  # fmt: skip
"""Per dynamic scene, per actor: the script's waypoints ``(time [s], x [m], y [m])`` in
order (their yaw left out), transcribed from MRPB's Gazebo worlds (module docstring)."""

PEDESTRIAN_CROWD: Final = {"goal_radius": 0.5, "wall_strength": 2.0, "wall_range": 0.1}
"""``world.crowd`` of the dynamic scenes (chosen): MRPB's actors walk their scripts at 0.2 to
0.4 m/s as close as 0.3 m (centre) to walls, and with the default wall repulsion (10
m/s^2 over 0.2 m, for people at 1.3 m/s) a person that slow stops short of such a wall
or goal (its driving force is only ``v0 / tau`` = 0.4 to 0.8 m/s^2); a weaker, shorter
wall repulsion and a 0.5 m goal radius keep every MRPB pedestrian on its loop (checked
over 300 s in ``tests/io/test_mrpb.py``)."""

PEDESTRIAN_RADIUS: Final = 0.25
"""[m] Body radius of an MRPB pedestrian (chosen: the worlds give the actors' collision
boxes per body part, about a shoulder width of 0.5 m)."""
RESOLUTIONS: Final = {"10cm": "map10cm", "5cm": "maps"}
"""Map sets: name -> folder."""

Kind = Literal["static", "partially_unknown", "dynamic"]
_CSV_COLUMNS: Final = (
    "scenario",
    "test",
    "start_x",
    "start_y",
    "start_yaw",
    "goal_x",
    "goal_y",
    "goal_yaw",
)
_ARG = re.compile(r'<arg\s+name="(\w+)"\s+default="([^"]*)"\s*/>')
_CONFIG_KEYS: Final = (
    "initial_pose_x",
    "initial_pose_y",
    "initial_pose_a",
    "goal_pose_x",
    "goal_pose_y",
    "goal_pose_a",
)


def mrpb_dir(root: Path | str | None = None) -> Path:
    """The MRPB folder: ``root / "mrpb"``, by default where
    :func:`hinav.io.datasets.find_dataset` finds it (it may not exist)."""
    return Path(root) / "mrpb" if root is not None else dataset_dir("mrpb")


def scene_kind(scene: str) -> Kind:
    """The kind of a scene name (see the module docstring).

    Raises:
        InputError: Not an MRPB scene.
    """
    if scene in STATIC_SCENES:
        return "static"
    if scene in PARTIALLY_UNKNOWN:
        return "partially_unknown"
    if scene in DYNAMIC_SCENES:
        return "dynamic"
    known = ", ".join([*STATIC_SCENES, *PARTIALLY_UNKNOWN, *DYNAMIC_SCENES])
    raise InputError(f"unknown MRPB scene {scene!r} (known: {known})", field="scene")


def map_yaml(scene: str, resolution: str = "10cm", root: Path | str | None = None) -> Path:
    """The map_server YAML of ``scene`` in the ``10cm`` (default) or ``5cm`` map set.

    Raises:
        InputError: An unknown scene or resolution, a dynamic scene (no map of its own), or
            a missing YAML or image file.
    """
    kind = scene_kind(scene)
    if kind == "dynamic":
        world = DYNAMIC_MAPS[scene]
        raise InputError(
            f"MRPB scene {scene!r} is dynamic: it has no map of its own (its world: "
            f"{'the map of ' + repr(world) if world else 'an empty plane'})",
            field="scene",
        )
    if resolution not in RESOLUTIONS:
        raise InputError(
            f"unknown MRPB map set {resolution!r} (known: {', '.join(RESOLUTIONS)})",
            field="resolution",
        )
    path = mrpb_dir(root) / RESOLUTIONS[resolution] / scene / "map.yaml"
    if not path.is_file():
        raise InputError("MRPB dataset file not found", source=path)
    image = path.with_name("map.pgm")
    if not image.is_file():
        raise InputError("MRPB dataset file not found", source=image)
    return path


@dataclass(frozen=True)
class MrpbTest:
    """One MRPB start/goal test.

    Attributes:
        scene: Scenario name as in the CSV (``office02_partially_unknown``).
        test: Test number within the scene (1..3).
        start: ``(3,)`` start pose (x [m], y [m], yaw [rad]) in the map frame.
        goal: ``(3,)`` goal pose [m, m, rad].
    """

    scene: str
    test: int
    start: FloatArray
    goal: FloatArray

    @property
    def name(self) -> str:
        """``<scene>-<test>``."""
        return f"{self.scene}-{self.test}"

    @property
    def kind(self) -> Kind:
        return scene_kind(self.scene)

    @property
    def available(self) -> bool:
        """Whether it can be simulated here (every test can: the dynamic scenes with
        :func:`pedestrians`)."""
        return True

    @property
    def world_scene(self) -> str | None:
        """The scene whose map is the true world (``None``: no map, an empty plane)."""
        if self.kind == "dynamic":
            return DYNAMIC_MAPS[self.scene]
        return PARTIALLY_UNKNOWN.get(self.scene, self.scene)

    @property
    def prior_scene(self) -> str | None:
        """The scene whose map the planner is given (``None``: no map)."""
        return self.world_scene if self.kind == "dynamic" else self.scene


def pedestrians(scene: str) -> list[dict[str, object]]:
    """The pedestrians of a dynamic scene as ``world.people`` entries.

    Each actor's script becomes a person who starts at its first waypoint and walks its
    waypoints in a ``loop`` (a repeated waypoint, where the actor turns on the spot, is one
    goal; the closing waypoint, equal to the first, is dropped), at the script's mean
    walking speed: the length of the polyline over the time of the segments that move
    (0.2 to 0.3 m/s). Chosen where the worlds say nothing, the same for every episode (no
    draw from the seed): the actors' pauses to turn (5 to 10 s) are left out, so a lap
    takes less than in Gazebo; the person is ``reactive`` (keeps away from the robot; the
    Gazebo actors follow their script blindly); a body of :data:`PEDESTRIAN_RADIUS`; and
    the lidar sees two legs (the Gazebo actors are swept by the laser at their legs'
    collision boxes).

    Raises:
        InputError: Not a dynamic scene.
    """
    if scene not in PEDESTRIANS:
        raise InputError(f"MRPB scene {scene!r} has no pedestrians", field="scene")
    out: list[dict[str, object]] = []
    for k, script in enumerate(PEDESTRIANS[scene]):
        times = np.array([w[0] for w in script], dtype=float)
        points = np.array([w[1:] for w in script], dtype=float)
        steps = np.linalg.norm(np.diff(points, axis=0), axis=1)
        moving = steps > 1e-9
        speed = float(steps.sum() / np.diff(times)[moving].sum())
        goals = [points[0]] + [p for p, m in zip(points[1:], moving, strict=True) if m]
        if len(goals) > 1 and np.allclose(goals[-1], goals[0]):
            goals.pop()
        out.append(
            {
                "name": f"actor{k + 1}",
                "goals": [[float(g[0]), float(g[1])] for g in goals],
                "speed": round(speed, 6),
                "radius": PEDESTRIAN_RADIUS,
                "mode": "loop",
                "reactive": True,
                "body": "legs",
            }
        )
    return out


def _float(text: str) -> float:
    value = float(text)
    if not math.isfinite(value):
        raise ValueError(text)
    return value


def load_tests(root: Path | str | None = None) -> list[MrpbTest]:
    """All tests of ``mrpb_start_goal.csv``, in file order (dynamic ones included).

    Raises:
        InputError: The file is missing, a column is missing, a row is malformed or names
            an unknown scene, or a ``(scene, test)`` repeats (the message names the line).
    """
    path = mrpb_dir(root) / "mrpb_start_goal.csv"
    tests: list[MrpbTest] = []
    seen: set[tuple[str, int]] = set()
    for line, row in dataset_csv_rows(path, _CSV_COLUMNS, "MRPB"):
        try:
            scene = (row["scenario"] or "").strip()
            number = int(row["test"])
            values = [_float(row[c]) for c in _CSV_COLUMNS[2:]]
        except (TypeError, ValueError):
            raise InputError(f"line {line}: malformed row {row!r}", source=path) from None
        try:
            scene_kind(scene)
        except InputError as exc:
            raise InputError(f"line {line}: {exc.reason}", source=path) from None
        if (scene, number) in seen:
            raise InputError(f"line {line}: repeated test {scene} {number}", source=path)
        seen.add((scene, number))
        tests.append(
            MrpbTest(
                scene=scene, test=number, start=np.array(values[:3]), goal=np.array(values[3:])
            )
        )
    if not tests:
        raise InputError("no tests in the file", source=path)
    return tests


def parse_config(path: Path | str) -> list[tuple[FloatArray, FloatArray]]:
    """The tests of one ``config.txt``: ``(start (3,), goal (3,))`` per ``# Test`` block.

    Raises:
        InputError: The file is missing, or a block lacks one of the six ``<arg>`` values
            or has one that is not a number.
    """
    p = Path(path)
    if not p.is_file():
        raise InputError("MRPB dataset file not found", source=p)
    blocks = re.split(r"^#\s*Test\b.*$", p.read_text(), flags=re.MULTILINE)
    out: list[tuple[FloatArray, FloatArray]] = []
    for number, block in enumerate(blocks[1:], start=1):
        args = dict(_ARG.findall(block))
        missing = [k for k in _CONFIG_KEYS if k not in args]
        if missing:
            raise InputError(f"test {number}: missing <arg> {', '.join(missing)}", source=p)
        try:
            v = [_float(args[k]) for k in _CONFIG_KEYS]
        except ValueError:
            raise InputError(f"test {number}: a pose value is not a number", source=p) from None
        out.append((np.array(v[:3]), np.array(v[3:])))
    if not out:
        raise InputError("no '# Test' block", source=p)
    return out


__all__ = [
    "DYNAMIC_MAPS",
    "DYNAMIC_SCENES",
    "PARTIALLY_UNKNOWN",
    "PEDESTRIANS",
    "PEDESTRIAN_CROWD",
    "PEDESTRIAN_RADIUS",
    "STATIC_SCENES",
    "MrpbTest",
    "load_tests",
    "map_yaml",
    "mrpb_dir",
    "parse_config",
    "pedestrians",
    "scene_kind",
]
