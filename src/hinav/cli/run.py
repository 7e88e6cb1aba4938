"""``hinav run``: one episode and its files."""

from __future__ import annotations

import json
from collections.abc import Callable, Iterator
from contextlib import ExitStack, contextmanager
from pathlib import Path as FsPath
from typing import TYPE_CHECKING, Annotated, Any

import typer

from hinav.cli.common import (
    SUMMARY_KEYS,
    _clear_run_outputs,
    _fail_input,
    _require,
    app,
    console,
    err_console,
    print_metrics,
)
from hinav.config import MAX_SEED
from hinav.errors import (
    EXIT_FAILED,
    EXIT_OK,
    InputError,
)
from hinav.io.outputs import writable_dir, writable_file

if TYPE_CHECKING:
    from hinav.sim.observe import CycleObserver
    from hinav.viz.live import LiveStream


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
    live: Annotated[
        bool,
        typer.Option(
            help="Stream the episode to Foxglove as it runs (open the connection "
            "ws://127.0.0.1:8765 there; needs the live extra)."
        ),
    ] = False,
    live_address: Annotated[
        str | None,
        typer.Option(
            metavar="HOST:PORT",
            help="Where --live listens (default 127.0.0.1:8765, the loopback; port 0: any "
            "free one).",
        ),
    ] = None,
    speed: Annotated[
        float | None,
        typer.Option(
            min=0.0,
            help="With --live: simulated seconds per wall-clock second (default 1, real "
            "time; 0: as fast as possible).",
        ),
    ] = None,
    live_wait: Annotated[
        float | None,
        typer.Option(
            min=0.0,
            metavar="SECONDS",
            help="With --live: wait up to this long for a viewer to subscribe before the "
            "episode starts (default 0).",
        ),
    ] = None,
    params: Annotated[
        FsPath | None,
        typer.Option(
            help="Merge a parameter overlay (planner:/controller: sections, e.g. the "
            "best.yaml of `hinav tune`) onto the scenario's stack parameters."
        ),
    ] = None,
) -> None:
    """Run one episode; write metrics.json, log.npz/log.csv, timing.npz and trajectory.png."""
    from hinav.scenario.spec import load_scenario
    from hinav.sim.episode import run_episode

    trace = trace or animate
    if bag is not None:
        _require("rosbags", "bag", "--bag")
    if animate:
        _require("imageio", "animate", "--animate")
    if live:
        _require("foxglove", "live", "--live")
        _require("rosbags", "live", "--live")
    try:
        _check_live_options(live, live_address=live_address, speed=speed, live_wait=live_wait)
        if nav2_params is not None:
            from hinav.scenario.nav2 import load_scenario_with_nav2

            scn, warnings = load_scenario_with_nav2(scenario, nav2_params, planner=planner)
            for w in warnings:
                err_console.print(f"warning: {w}", markup=False, highlight=False, soft_wrap=True)
        else:
            scn = load_scenario(scenario)
        out_dir = out if out is not None else FsPath("out") / scn.name
        writable_dir(out_dir, "--out")
        if bag is not None:
            writable_file(bag, "--bag")
        planner_params: dict[str, Any] | None = None
        controller_params: dict[str, Any] | None = None
        if params is not None:
            from hinav.scenario.overlay import load_overlay, stack_params

            planner, controller, planner_params, controller_params = stack_params(
                scn, load_overlay(params), planner=planner, controller=controller
            )
        if subgoal is not None:
            from hinav.planning.subgoal import SUBGOALS

            if subgoal not in SUBGOALS:
                known = " or ".join(SUBGOALS.names())
                raise InputError(f"must be {known}, not {subgoal!r}", field="--subgoal")
            planner_params = {**(planner_params or {}), "subgoal": subgoal}
        with ExitStack() as stack:
            observers = []
            if live:
                observers = _live_observers(
                    stack, address=live_address, speed=speed, wait=live_wait, quiet=quiet
                )
            on_cycle = stack.enter_context(
                _episode_progress(scn.spec.sim.max_time, enabled=not quiet)
            )
            result = run_episode(
                scn,
                planner=planner,
                controller=controller,
                seed=seed,
                trace=trace,
                planner_params=planner_params,
                controller_params=controller_params,
                on_cycle=on_cycle,
                observers=observers,
            )
    except InputError as exc:
        _fail_input(_as_option(exc, planner=planner, controller=controller, subgoal=subgoal))
        return
    # where the scenario came from, so that `hinav export` can load it again
    if scn.source is not None:
        result.log.meta["scenario_source"] = str(FsPath(scn.source).resolve())
    if nav2_params is not None:
        result.log.meta["nav2_params"] = str(nav2_params.resolve())
    if params is not None:
        result.log.meta["params"] = str(params.resolve())
    _clear_run_outputs(out_dir)  # a run's directory holds exactly one run
    from hinav import __version__

    record = {**result.metrics, "hinav_version": __version__}  # one place: the package's
    (out_dir / "metrics.json").write_text(json.dumps(record, indent=2, sort_keys=True))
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
        console.print("wrote " + ", ".join(str(p) for p in written), soft_wrap=True)
    m = result.metrics
    if not quiet and m.get("control_ms_mean") is not None:
        period_ms = 1e3 * scn.spec.sim.control_period
        console.print(
            f"cycle time: mean {m['control_ms_mean']:.1f} ms, p99 {m['control_ms_p99']:.1f} ms, "
            f"max {m['control_ms_max']:.1f} ms; {m['control_ms_overruns']} of {m['cycles']} "
            f"cycles over the {period_ms:.0f} ms control period, {m['deadline_overruns']} over "
            "the cycle's budget (wall clock)",
            soft_wrap=True,
        )
    style = "green" if result.success else "red"
    console.print(f"[{style}]{result.status}[/] in {result.metrics['time_s']:.1f} s")
    raise typer.Exit(EXIT_OK if result.success else EXIT_FAILED)


def _check_live_options(
    live: bool, *, live_address: str | None, speed: float | None, live_wait: float | None
) -> None:
    """The options that only ``--live`` reads are an error without it."""
    given = {"--live-address": live_address, "--speed": speed, "--live-wait": live_wait}
    for option, value in given.items():
        if value is not None and not live:
            raise InputError("applies with --live only", field=option)


def _live_observers(
    stack: ExitStack, *, address: str | None, speed: float | None, wait: float | None, quiet: bool
) -> list[CycleObserver]:
    """The observers of ``--live``: the pacer (unless ``--speed 0``), then the stream,
    whose server ``stack`` stops on the way out (Ctrl-C included)."""
    from hinav.sim.observe import RealTimePacer
    from hinav.viz.live import LiveStream
    from hinav.viz.live_server import DEFAULT_HOST, DEFAULT_PORT, parse_address

    host, port = (DEFAULT_HOST, DEFAULT_PORT) if address is None else parse_address(address)
    stream = stack.enter_context(LiveStream(host, port, wait_for_viewer=wait or 0.0))
    if not quiet:
        stack.callback(_print_live_summary, stream)
    pace = 1.0 if speed is None else speed
    err_console.print(
        f"live: serving {stream.summary.url} (in Foxglove: Open connection, Foxglove "
        f"WebSocket); {'as fast as possible' if pace == 0 else f'{pace:g} x real time'}",
        markup=False,
        highlight=False,
        soft_wrap=True,
    )
    return [RealTimePacer(pace), stream] if pace > 0 else [stream]


def _print_live_summary(stream: LiveStream) -> None:
    s = stream.summary
    err_console.print(
        f"live: {s.cycles} cycles streamed to {s.url}, {s.publish_ms_mean:.2f} ms per cycle",
        markup=False,
        highlight=False,
    )


def _as_option(
    exc: InputError, *, planner: str | None, controller: str | None, subgoal: str | None
) -> InputError:
    """An error in a value the user gave as an option names the option, not the field of
    the scenario it was put in (``--planner``, not ``planner.name``)."""
    given = {"planner.name": planner, "controller.name": controller, "planner.subgoal": subgoal}
    option = {"planner.name": "--planner", "controller.name": "--controller"}
    option["planner.subgoal"] = "--subgoal"
    if exc.source is None and exc.field in given and given[exc.field] is not None:
        reason = exc.reason
        if exc.field == "planner.subgoal" and reason == "unknown key":
            reason = f"planner {planner or 'of the scenario'!r} takes no sub-goal rule"
        return InputError(reason, field=option[exc.field])
    return exc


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
