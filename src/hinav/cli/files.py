"""``hinav validate`` and ``hinav export``: checking input files, writing bags."""

from __future__ import annotations

import zipfile
import zlib
from pathlib import Path as FsPath
from typing import Annotated, Any

import typer

from hinav.cli.common import (
    _fail_input,
    _fmt,
    _read_trace,
    _require,
    app,
    console,
    err_console,
)
from hinav.errors import (
    EXIT_INVALID,
    InputError,
)
from hinav.io.outputs import writable_file


@app.command()
def validate(
    file: Annotated[
        FsPath,
        typer.Argument(
            help="A scenario YAML (or a built-in scenario's name), a map_server map YAML, a "
            "nav2 params file or a `hinav ros2` params file."
        ),
    ],
) -> None:
    """Check a scenario, map, nav2 or ROS 2 params file; print what it holds, or one error
    line (exit 2)."""
    from hinav.io.yamlio import read_yaml
    from hinav.scenario.spec import resolve_scenario

    try:
        if not file.exists():
            file = resolve_scenario(str(file))  # a built-in name, else "file not found"
        data = read_yaml(file)
        from hinav.io.nav2params import is_nav2_params
        from hinav.ros2.config import is_node_params

        if is_node_params(data):
            _validate_node_params(file)
            return
        if is_nav2_params(data):
            _validate_nav2(file, data)
            return
        if isinstance(data, dict) and "image" in data and "start" not in data:
            from hinav.io.mapio import load_map

            m = load_map(file, warn=lambda w: err_console.print(f"warning: {w}", markup=False))
            g = m.grid
            console.print(
                f"{file}: map {g.shape[1]}x{g.shape[0]} cells at {g.resolution} m, origin "
                f"{g.origin}, mode {m.mode}, {int(g.occupied.sum())} occupied, "
                f"{int(g.unknown.sum())} unknown"
            )
        else:
            from hinav.scenario.spec import load_scenario
            from hinav.scenario.stack import build_navigator

            scn = load_scenario(file, data=data)
            build_navigator(scn)  # validates planner/controller sections too
            w = scn.world
            console.print(
                f"{file}: scenario '{scn.name}', robot {scn.robot.model.name}, "
                f"{len(w.circles)} circles, {len(w.polygons)} polygons, {len(w.moving)} moving"
                f"{f', {len(people)} people' if (people := scn.spec.world.people) else ''}"
                f"{', map ' + str(w.grid.shape) if w.grid is not None else ''}: OK"
            )
    except InputError as exc:
        _fail_input(exc)


def _validate_node_params(file: FsPath) -> None:
    """Check a ``hinav ros2`` params file as the node does at start-up (no ROS needed)."""
    from hinav.ros2.config import load_node_config
    from hinav.ros2.core import NavigatorCore

    config, base = load_node_config(file)
    NavigatorCore(config, base, file)
    t = config.topics
    console.print(
        f"{file}: hinav ros2 params, control at {config.control_rate:g} Hz, topics "
        f"{t.odom} {t.scan} {t.path} {t.goal} -> {t.cmd_vel}"
        f"{', map ' + str(config.map) if config.map else ''}: OK",
        markup=False,
        highlight=False,
        soft_wrap=True,
    )


def _validate_nav2(file: FsPath, data: Any) -> None:
    """Print what a nav2 params file maps onto (validated) and what it does not."""
    from hinav.config import validate as validate_model
    from hinav.io.nav2params import map_nav2_params
    from hinav.planning.costmap import InflationConfig
    from hinav.planning.dwa import DWAConfig
    from hinav.scenario.world import RobotSpec

    mapped, unmapped = map_nav2_params(data, source=str(file))
    robot = mapped.get("robot", {})
    if robot:
        validate_model(RobotSpec, robot, source=file, prefix="robot")
    dwa = mapped.get("planner", {}).get("dwa", {})
    if dwa:
        validate_model(DWAConfig, dwa, source=file, prefix="planner.dwa")
    if mapped.get("costmap"):
        validate_model(InflationConfig, mapped["costmap"], source=file, prefix="costmap")

    def leaves(d: dict[str, Any], prefix: str = "") -> list[str]:
        out: list[str] = []
        for k, v in d.items():
            key = f"{prefix}.{k}" if prefix else k
            out.extend(leaves(v, key) if isinstance(v, dict) else [f"{key} = {_fmt(v)}"])
        return out

    for w in unmapped:
        err_console.print(f"warning: {w}", markup=False, highlight=False, soft_wrap=True)
    lines = leaves(mapped)
    console.print(
        f"{file}: nav2 params, {len(lines)} value(s) mapped, {len(unmapped)} not mapped "
        "(warnings above): OK",
        markup=False,
        highlight=False,
        soft_wrap=True,
    )
    for line in lines:
        console.print(f"  {line}", markup=False, highlight=False)


@app.command()
def export(
    log_dir: Annotated[FsPath, typer.Argument(help="A `hinav run` output directory (log.npz).")],
    bag: Annotated[FsPath, typer.Option(help="The ROS 2 bag (MCAP) file to write.")],
    scenario: Annotated[
        str | None,
        typer.Option(help="Scenario to use instead of the one recorded in the log."),
    ] = None,
) -> None:
    """Write a run's log (+ trace.json) as a ROS 2 bag in MCAP for Foxglove / ros2 bag."""
    _require("rosbags", "bag", "--bag")
    from hinav.scenario.stack import resolve_global_path
    from hinav.sim.log import EpisodeLog
    from hinav.viz.bag import (
        SCAN_RECAST,
        local_paths_from_trace,
        replay_scans,
        write_bag,
    )

    npz = log_dir / "log.npz"
    if not npz.is_file():
        _fail_input(InputError("no log.npz here (a `hinav run --out` directory?)", source=log_dir))
    try:
        log = EpisodeLog.load(npz)
        missing = [c for c in ("t", "x", "y", "yaw", "v", "omega") if c not in log.columns]
        if missing:
            raise ValueError(f"no column {missing[0]!r}")
    except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile, zlib.error) as exc:
        reason = "pickled data" if "pickle" in str(exc) else " ".join(str(exc).split())[:80]
        _fail_input(InputError(f"not a log written by hinav run ({reason})", source=npz))
        return
    meta = log.meta
    ref = scenario or meta.get("scenario_source") or meta.get("scenario")
    try:
        if ref is None:
            raise InputError("the log names no scenario; give --scenario", source=npz)
        nav2 = meta.get("nav2_params") if scenario is None else None
        if nav2 is not None:
            from hinav.scenario.nav2 import load_scenario_with_nav2

            scn, _ = load_scenario_with_nav2(ref, nav2, planner=meta.get("planner"))
        else:
            from hinav.scenario.spec import load_scenario

            scn = load_scenario(ref)
        global_path = resolve_global_path(scn)
    except InputError as exc:
        err_console.print(
            f"hinav: error: {npz}: cannot re-load the scenario ({exc})",
            markup=False,
            highlight=False,
            soft_wrap=True,
        )
        raise typer.Exit(EXIT_INVALID) from None
    try:
        writable_file(bag, "--bag")
        trace = _read_trace(log_dir / "trace.json", log.columns["t"])
    except InputError as exc:
        _fail_input(exc)
        return
    seed = int(meta.get("seed", scn.spec.seed))
    scans, source = replay_scans(scn, log.columns, seed)
    summary = write_bag(
        bag,
        scn,
        log.columns,
        global_path=global_path,
        scans=scans,
        scan_source=source,
        local_paths=local_paths_from_trace(trace) if trace else (),
        trace=trace,
    )
    if source == SCAN_RECAST:
        console.print(
            "scans: re-cast noise-free from the logged poses (replaying the logged commands "
            "did not reproduce the log: the scenario changed since the run)"
        )
    else:
        console.print("scans: reproduced exactly by replaying the logged commands")
    for note in summary.notes:
        console.print(f"note: {note}", markup=False, highlight=False, soft_wrap=True)
    counts = ", ".join(f"{k} {v}" for k, v in sorted(summary.counts.items()))
    console.print(f"wrote {summary.path}: {counts}", markup=False, highlight=False, soft_wrap=True)
