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
* ``dynamic`` (office02_dynamic, shopping_mall_dynamic, six_people): the pedestrians move
  only as Gazebo actor plugins, so there is no motion to simulate; these tests are listed
  but not available (:attr:`MrpbTest.available` is false).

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
"""Scenes with pedestrians that move only in Gazebo (not available here)."""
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
        raise InputError(
            f"MRPB scene {scene!r} is dynamic: its pedestrians exist only as Gazebo plugins",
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
        """Whether it can be simulated here (dynamic scenes cannot)."""
        return self.kind != "dynamic"

    @property
    def world_scene(self) -> str:
        """The scene whose map is the true world."""
        return PARTIALLY_UNKNOWN.get(self.scene, self.scene)

    @property
    def prior_scene(self) -> str:
        """The scene whose map the planner is given."""
        return self.scene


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
    "DYNAMIC_SCENES",
    "PARTIALLY_UNKNOWN",
    "STATIC_SCENES",
    "MrpbTest",
    "load_tests",
    "map_yaml",
    "mrpb_dir",
    "parse_config",
    "scene_kind",
]
