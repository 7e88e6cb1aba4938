"""The ``hinav`` command line.

Exit codes (a public contract): 0 success, 1 the episode or benchmark did not succeed,
2 invalid input (one line on stderr naming the file or option and the field), 3 an
internal error (a bug in hinav, with a hint to report it).
"""

from __future__ import annotations

import json
import os
import signal
import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path as FsPath
from typing import Annotated, Any

import typer
from rich.console import Console
from rich.table import Table

from hinav.config import MAX_SEED
from hinav.errors import (
    EXIT_FAILED,
    EXIT_INVALID,
    EXIT_OK,
    EXIT_TERMINATED,
    HinavError,
    InputError,
    Terminated,
)

EXIT_INTERNAL = 3
EXIT_INTERRUPTED = 130

app = typer.Typer(
    name="hinav",
    help="Hierarchical local planning (improved DWA) and curvature-adaptive MPC for mobile "
    "robots. Exit codes: 0 success, 1 episode/benchmark failed, 2 invalid input.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)
console = Console()
err_console = Console(stderr=True)


def error_line(message: str) -> None:
    """Write one unwrapped line to stderr (rich would fold long paths)."""
    print(message, file=sys.stderr, flush=True)


def _fail_input(exc: InputError) -> None:
    error_line(f"hinav: error: {exc}")
    raise typer.Exit(EXIT_INVALID)


def _fmt(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:.4g}"
    if value is None:
        return "-"
    return str(value)


def print_metrics(metrics: dict[str, Any], keys: list[str]) -> None:
    table = Table(title="episode metrics", show_header=True, header_style="bold")
    table.add_column("metric")
    table.add_column("value", justify="right")
    for k in keys:
        if k in metrics:
            table.add_row(k, _fmt(metrics[k]))
    console.print(table)


SUMMARY_KEYS = [
    "status", "time_s", "path_length_m", "iae_x", "iae_y", "iae_x_global", "iae_y_global",
    "min_clearance_m", "control_ms_mean", "control_ms_p95", "avoidance_time_s",
]  # fmt: skip


@app.command()
def run(
    scenario: Annotated[
        str | None,
        typer.Argument(help="Scenario YAML file or built-in name (default: the built-in 'aisle')."),
    ] = None,
    planner: Annotated[str | None, typer.Option(help="Planning layer (see `hinav list`).")] = None,
    controller: Annotated[str | None, typer.Option(help="Tracker (see `hinav list`).")] = None,
    subgoal: Annotated[
        str | None,
        typer.Option(help="Sub-goal selector of a DWA planner (see `hinav list`; ablations)."),
    ] = None,
    seed: Annotated[
        int | None,
        typer.Option(min=0, max=MAX_SEED, help="Random seed (default: the scenario's)."),
    ] = None,
    out: Annotated[
        FsPath | None, typer.Option(help="Output directory (default: out/<scenario name>).")
    ] = None,
    trace: Annotated[bool, typer.Option(help="Save the per-cycle decision trace.")] = False,
    plot: Annotated[bool, typer.Option(help="Write trajectory.png.")] = True,
    quiet: Annotated[bool, typer.Option(help="Print only the status line.")] = False,
    bag: Annotated[
        FsPath | None,
        typer.Option(help="Also write the episode as a ROS 2 bag (MCAP) to this file."),
    ] = None,
    nav2_params: Annotated[
        FsPath | None,
        typer.Option(help="Overlay a nav2 params file (DWB kinematics, costmap inflation)."),
    ] = None,
    animate: Annotated[
        bool, typer.Option(help="Write episode.mp4 (or .gif); implies --trace.")
    ] = False,
    fps: Annotated[
        float, typer.Option(min=0.1, help="Animation frames per second of simulation time.")
    ] = 5.0,
) -> None:
    """Run one episode; write metrics.json, log.npz/log.csv, timing.npz and trajectory.png."""
    from hinav.scenario.spec import load_scenario
    from hinav.sim.episode import run_episode

    trace = trace or animate
    if bag is not None:
        _require("rosbags", "bag", "--bag")
    if animate:
        _require("imageio", "animate", "--animate")
    try:
        if nav2_params is not None:
            from hinav.scenario.nav2 import load_scenario_with_nav2

            scn, warnings = load_scenario_with_nav2(scenario, nav2_params, planner=planner)
            for w in warnings:
                err_console.print(f"warning: {w}", markup=False, highlight=False, soft_wrap=True)
        else:
            scn = load_scenario(scenario)
        out_dir = out if out is not None else FsPath("out") / scn.name
        _writable_dir(out_dir, "--out")
        if bag is not None:
            _writable_file(bag, "--bag")
        planner_params = None
        if subgoal is not None:
            from hinav.planning.subgoal import SUBGOALS

            if subgoal not in SUBGOALS:
                known = " or ".join(SUBGOALS.names())
                raise InputError(f"must be {known}, not {subgoal!r}", field="--subgoal")
            planner_params = {"subgoal": subgoal}
        with _episode_progress(scn.spec.sim.max_time, enabled=not quiet) as on_cycle:
            result = run_episode(
                scn,
                planner=planner,
                controller=controller,
                seed=seed,
                trace=trace,
                planner_params=planner_params,
                on_cycle=on_cycle,
            )
    except InputError as exc:
        _fail_input(exc)
        return
    # where the scenario came from, so that `hinav export` can load it again
    if scn.source is not None:
        result.log.meta["scenario_source"] = str(FsPath(scn.source).resolve())
    if nav2_params is not None:
        result.log.meta["nav2_params"] = str(nav2_params.resolve())
    _clear_run_outputs(out_dir)  # a run's directory holds exactly one run
    (out_dir / "metrics.json").write_text(json.dumps(result.metrics, indent=2, sort_keys=True))
    written = [out_dir / "metrics.json", *result.log.save(out_dir)]
    if trace and result.trace is not None:
        (out_dir / "trace.json").write_text(json.dumps(result.trace))
        written.append(out_dir / "trace.json")
    if plot:
        from hinav.viz.plots import plot_trajectory

        subgoals = None
        if result.trace:
            subgoals = [e["subgoal"] for e in result.trace if e.get("subgoal") is not None]
        written.append(
            plot_trajectory(
                out_dir / "trajectory.png",
                scn.world,
                result.global_path,
                result.log.columns,
                start=scn.start,
                goal=scn.goal,
                final_pose=result.final_pose,
                local_paths=result.local_paths,
                subgoals=subgoals,
                title=f"{scn.name}: {result.planner} + {result.controller} ({result.status})",
            )
        )
    scans = None
    if bag is not None or animate:
        from hinav.viz.bag import replay_scans

        scans, scan_source = replay_scans(scn, result.log.columns, result.seed)
    if bag is not None and scans is not None:
        from hinav.viz.bag import write_bag

        summary = write_bag(
            bag,
            scn,
            result.log.columns,
            global_path=result.global_path,
            scans=scans,
            scan_source=scan_source,
            local_paths=result.local_paths,
            trace=result.trace,
        )
        written.append(summary.path)
    if animate and result.trace is not None:
        from hinav.viz.animate import animate_episode

        written.append(
            animate_episode(
                out_dir,
                scn,
                result.log.columns,
                trace=result.trace,
                global_path=result.global_path,
                local_paths=result.local_paths,
                scans=scans,
                fps=fps,
                progress=None if quiet else console,
            )
        )
    if not quiet:
        console.print(
            f"[bold]{scn.name}[/]: planner [cyan]{result.planner}[/], controller "
            f"[cyan]{result.controller}[/], seed {result.seed}"
        )
        print_metrics(result.metrics, SUMMARY_KEYS)
        console.print("wrote " + ", ".join(str(p) for p in written))
    style = "green" if result.success else "red"
    console.print(f"[{style}]{result.status}[/] in {result.metrics['time_s']:.1f} s")
    raise typer.Exit(EXIT_OK if result.success else EXIT_FAILED)


@contextmanager
def _episode_progress(
    max_time: float, *, enabled: bool
) -> Iterator[Callable[[float], None] | None]:
    """A progress bar of simulated time over ``max_time`` [s] on a terminal (on stderr, so
    piped output stays clean); nothing when not a terminal or not ``enabled``."""
    if not (enabled and err_console.is_terminal):
        yield None
        return
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

    with Progress(
        TextColumn("episode"),
        BarColumn(),
        TextColumn("{task.completed:.1f} / {task.total:.0f} s simulated"),
        TimeElapsedColumn(),
        console=err_console,
        transient=True,
    ) as bar:
        task = bar.add_task("episode", total=max_time)
        yield lambda t: bar.update(task, completed=min(t, max_time))


RUN_OUTPUTS = (
    "metrics.json", "log.npz", "log.csv", "timing.npz", "trajectory.png", "trace.json",
    "episode.mp4", "episode.gif",
)  # fmt: skip
"""What ``hinav run`` writes into its directory (and removes there before writing)."""


def _probe(directory: FsPath) -> None:
    probe = directory / f".hinav-write-test-{os.getpid()}"
    probe.write_bytes(b"")
    probe.unlink()


def _writable_dir(path: FsPath, option: str) -> None:
    """Make ``path`` and check that files can be written into it (before a long run)."""
    if path.exists() and not path.is_dir():
        raise InputError("is a file, not a directory", source=path, field=option)
    try:
        path.mkdir(parents=True, exist_ok=True)
        _probe(path)
    except OSError as exc:
        raise InputError(
            f"cannot write into this directory ({exc.strerror or exc})", source=path, field=option
        ) from None


def _writable_file(path: FsPath, option: str) -> None:
    """Check that the file ``path`` can be written (its folder is made if needed)."""
    if path.is_dir():
        raise InputError("is a directory, not a file", source=path, field=option)
    if path.exists() and not path.is_file():
        raise InputError("is not a regular file", source=path, field=option)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        _probe(path.parent)
    except OSError as exc:
        raise InputError(
            f"cannot write this file ({exc.strerror or exc})", source=path, field=option
        ) from None


def _clear_run_outputs(directory: FsPath) -> None:
    """Remove what an earlier ``hinav run`` wrote into ``directory`` (only that)."""
    directory.mkdir(parents=True, exist_ok=True)
    for name in RUN_OUTPUTS:
        (directory / name).unlink(missing_ok=True)


def _read_trace(path: FsPath, times: Any) -> list[dict[str, Any]] | None:
    """``trace.json`` beside a log, if any, checked to belong to that log (one entry per
    cycle, at the logged times); a damaged or foreign trace is an :class:`InputError`."""
    if not path.is_file():
        return None
    try:
        trace = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        reason = " ".join(str(exc).split())[:80]
        raise InputError(f"not a trace written by hinav run ({reason})", source=path) from None
    if not isinstance(trace, list) or not all(isinstance(e, dict) for e in trace):
        raise InputError("not a trace written by hinav run (a list of cycles)", source=path)
    stamps = [e.get("t") for e in trace]
    if len(stamps) != len(times) or any(
        not isinstance(a, int | float) or float(a) != float(b)
        for a, b in zip(stamps, times, strict=True)
    ):
        raise InputError(
            f"does not belong to the log beside it ({len(trace)} cycles, the log has "
            f"{len(times)}, or other times): re-run with --trace",
            source=path,
        )
    return trace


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


def _require(module: str, extra: str, option: str) -> None:
    """Exit 2 with one line when an optional dependency is missing."""
    import importlib.util

    if importlib.util.find_spec(module) is None:
        _fail_input(
            InputError(f"needs the '{extra}' extra: pip install 'hinav[{extra}]'", field=option)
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
    except (OSError, ValueError, KeyError) as exc:
        _fail_input(InputError(f"cannot read the log ({exc})", source=npz))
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
        _writable_file(bag, "--bag")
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


@app.command()
def ros2(
    params: Annotated[
        FsPath | None, typer.Option(help="Run the navigator node with this params YAML.")
    ] = None,
    sim_robot: Annotated[
        str | None,
        typer.Option(help="Instead, run a simulated robot node for this scenario."),
    ] = None,
    send: Annotated[
        str, typer.Option(help="Simulated robot: offer its global 'path' or only its 'goal'.")
    ] = "path",
    seed: Annotated[int | None, typer.Option(help="Simulated robot: the seed.")] = None,
    result: Annotated[
        FsPath | None, typer.Option(help="Simulated robot: write the episode result (JSON).")
    ] = None,
    exit_on_goal: Annotated[
        bool, typer.Option(help="Navigator: exit once the goal is reached.")
    ] = False,
    max_wall: Annotated[
        float | None, typer.Option(min=0.1, help="Exit after this many seconds [s].")
    ] = None,
) -> None:
    """Run hinav as a ROS 2 node (rclpy), or a simulated robot to drive with it."""
    if (params is None) == (sim_robot is None):
        _fail_input(InputError("give exactly one of --params FILE or --sim-robot SCENARIO"))
    if send not in ("path", "goal"):
        _fail_input(InputError("must be 'path' or 'goal'", field="--send"))
    _require("rclpy", "ros2", "ros2")
    from hinav.ros2.core import NavigatorCore, SimRobotCore, load_sim_scenario

    try:
        if params is not None:
            from hinav.ros2.config import load_node_config

            config, base = load_node_config(params)
            NavigatorCore(config, base, FsPath(params))  # validate before starting ROS
        else:
            assert sim_robot is not None
            sim_core = SimRobotCore(load_sim_scenario(sim_robot), seed=seed)
    except InputError as exc:
        _fail_input(exc)
        return
    from hinav.ros2 import node

    if params is not None:
        reached = node.run_navigator(config, base, exit_on_goal=exit_on_goal, max_wall=max_wall)
        raise typer.Exit(EXIT_OK if reached or not exit_on_goal else EXIT_FAILED)
    res = node.run_sim_robot(sim_core, send=send, result_file=result, max_wall=max_wall)
    style = "green" if res["status"] == "succeeded" else "red"
    console.print(f"[{style}]{res['status']}[/] in {res['time_s']:.1f} s")
    raise typer.Exit(EXIT_OK if res["status"] == "succeeded" else EXIT_FAILED)


@app.command("list")
def list_components() -> None:
    """Name the planners, controllers, sub-goal selectors, critics and built-in scenarios."""
    from hinav.interfaces.registry import CONTROLLERS, PLANNERS
    from hinav.planning.critics import CRITICS
    from hinav.planning.subgoal import SUBGOALS
    from hinav.registry import Registry
    from hinav.scenario.spec import builtin_scenarios
    from hinav.scenario.stack import DEFAULT_CONTROLLER, DEFAULT_PLANNER, load_components

    load_components()
    registries: tuple[tuple[str, Registry[Any], str | None], ...] = (
        ("planners (--planner)", PLANNERS, DEFAULT_PLANNER),
        ("controllers (--controller)", CONTROLLERS, DEFAULT_CONTROLLER),
        ("sub-goal selectors (--subgoal)", SUBGOALS, None),
        ("DWA critics (planner.dwa.critics)", CRITICS, None),
    )
    for title, reg, default in registries:
        table = Table(title=title, title_justify="left")
        table.add_column("name")
        table.add_column("description")
        for name in reg.names():
            table.add_row(name + (" (default)" if name == default else ""), reg.help(name))
        console.print(table)
    table = Table(title="built-in scenarios (hinav run NAME)", title_justify="left")
    table.add_column("name")
    table.add_column("description")
    from hinav.scenario.spec import DEFAULT_SCENARIO, load_scenario

    for name in builtin_scenarios():
        try:
            desc = load_scenario(name).spec.description
        except HinavError as exc:  # pragma: no cover - shipped files are tested
            desc = f"(invalid: {exc})"
        table.add_row(name + (" (default)" if name == DEFAULT_SCENARIO else ""), desc.strip())
    console.print(table)
    from hinav.bench.suites import suite_table

    table = Table(title="benchmark suites (hinav bench NAME)", title_justify="left")
    table.add_column("name")
    table.add_column("description")
    for name, desc in suite_table():
        table.add_row(name, desc)
    console.print(table)


@app.command()
def perf(
    repeats: Annotated[int, typer.Option(min=5, help="Repetitions per timing (medians).")] = 200,
    out: Annotated[FsPath | None, typer.Option(help="Write (merge into) DIR/perf.json.")] = None,
    only: Annotated[
        str | None, typer.Option(help="Comma-separated subset of: dwa, mpc, global.")
    ] = None,
) -> None:
    """Time the hot paths (medians) beside reference implementations, as ratios."""
    from hinav.bench.perf import run_perf, write_perf

    groups = None
    if only:
        groups = {g.strip() for g in only.split(",") if g.strip()}
        unknown = groups - {"dwa", "mpc", "global"}
        if unknown:
            _fail_input(InputError(f"unknown group(s) {sorted(unknown)}", field="--only"))
    records = run_perf(repeats, groups)
    table = Table(title="hinav perf (medians; ratio = reference / hinav)", title_justify="left")
    table.add_column("name", no_wrap=True)
    for col in ("median ms", "p99 ms", "reference ms", "ratio"):
        table.add_column(col, justify="right")
    table.add_column("note", overflow="fold")
    for r in records:
        note = ", ".join(
            f"{k}={v}"
            for k, v in r.items()
            if k in ("same_choice", "status", "backend", "np", "success_rate")
        )
        table.add_row(
            r["name"],
            _fmt(r["median_ms"]),
            _fmt(r["p99_ms"]),
            _fmt(r.get("reference_median_ms")),
            _fmt(r.get("ratio")),
            note,
        )
    # piped output is not cut to 80 columns: a file or a CI log has room for the notes
    (console if console.is_terminal else Console(width=200)).print(table)
    if out is not None:
        console.print(f"wrote {write_perf(records, out)}")


from hinav.bench.commands import bench as _bench  # noqa: E402
from hinav.bench.commands import report as _report  # noqa: E402

app.command("bench")(_bench)
app.command("report")(_report)


_ClickException: type[Exception] = next(
    c for c in typer.BadParameter.__mro__ if c.__name__ == "ClickException"
)  # click's base of usage errors (typer may vendor click, so found from typer's own)


def _usage_line(exc: Exception) -> str:
    """A click usage error (bad option value, unknown option or command) as one line."""
    message = " ".join(str(getattr(exc, "format_message", lambda: str(exc))()).split())
    hint = getattr(exc, "param_hint", None)
    param = getattr(exc, "param", None)
    if hint is None and param is not None:
        hint = "/".join(getattr(param, "opts", []) or [str(getattr(param, "name", ""))])
    if isinstance(hint, list | tuple):
        hint = "/".join(str(h) for h in hint)
    ctx = getattr(exc, "ctx", None)
    where = f" (see '{ctx.command_path} --help')" if ctx is not None else ""
    hint = str(hint).strip("'\"") if hint else ""
    if hint:
        message = message.removeprefix(f"Invalid value for '{hint}': ")
    return f"hinav: error: {hint + ': ' if hint else ''}{message}{where}"


def main() -> None:
    """Console entry point: run the app, turning usage errors and stray errors into one line.

    Exit codes: 0 success, 1 an episode or a benchmark trial did not succeed, 2 invalid
    input (one line naming the file or option and the field), 3 an internal error (a bug in
    hinav: please report it with the command and ``HINAV_DEBUG=1``'s traceback).
    """
    terminated = False

    def on_sigterm(signum: int, frame: object) -> None:
        # SIGTERM (timeout, CI, cluster schedulers) unwinds as Ctrl-C does: a sweep's
        # worker pool is shut down with it and the store keeps every finished trial
        nonlocal terminated
        terminated = True
        raise Terminated

    signal.signal(signal.SIGTERM, on_sigterm)
    try:
        code = app(standalone_mode=False, prog_name="hinav")
    except InputError as exc:  # pragma: no cover - commands handle their own
        error_line(f"hinav: error: {exc}")
        sys.exit(EXIT_INVALID)
    except _ClickException as exc:
        error_line(_usage_line(exc))
        sys.exit(EXIT_INVALID)
    except (KeyboardInterrupt, typer.Abort):  # click turns Ctrl-C into Abort or code 130
        code = EXIT_INTERRUPTED
    except Exception as exc:
        if os.environ.get("HINAV_DEBUG"):
            raise
        error_line(
            f"hinav: internal error: {type(exc).__name__}: {exc} -- this is a bug in hinav: "
            "please report it with the command line and the traceback HINAV_DEBUG=1 prints"
        )
        sys.exit(EXIT_INTERNAL)
    if terminated:
        error_line("hinav: terminated (SIGTERM); a sweep finishes with --resume")
        sys.exit(EXIT_TERMINATED)
    if code == EXIT_INTERRUPTED:
        error_line("hinav: interrupted; a sweep finishes with --resume")
    sys.exit(code if isinstance(code, int) else EXIT_OK)


if __name__ == "__main__":  # pragma: no cover
    main()
