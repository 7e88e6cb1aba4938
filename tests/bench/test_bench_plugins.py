"""A suite is a plugin: registering one is all the report, the figures and the CLI need.

Also the measured figures: ``hinav report DIR --measurements FILE`` merges the store's
suites into a generated markdown file and keeps the other suites' sections.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Any

import pytest

from hinav.bench.figures import Figure, paths_figure
from hinav.bench.measurements import merge
from hinav.bench.report import build_report
from hinav.bench.runner import run_suite
from hinav.bench.store import Store
from hinav.bench.suite import GROUPS, SUITES, Method, Suite
from hinav.bench.suites import resolve_suites, suite_table
from hinav.bench.suites.smoke import SmokeWorld
from hinav.bench.tables import Comparison, compare, mean_of


def toy_section(summary: dict[str, Any]) -> list[str]:
    """The toy suite's report section."""
    return ["### Toy section", "", f"{len(summary['methods'])} methods."]


def toy_comparisons(summary: dict[str, Any]) -> list[Comparison]:
    """One comparison with a made-up paper value."""
    return [compare("toy", "path length", mean_of(summary, "slow", "path_length_m"), 5.0, "m")]


def toy_figure(store: Store, out: Path) -> Figure:
    """The toy's driven paths."""
    return paths_figure(store, out, key="toy_paths", title="Toy", suite="toy", methods=["slow"])


TOY = Suite(
    name="toy",
    description="a toy suite registered by a test",
    default_trials=1,
    methods=(Method(name="slow", planner="none", controller="pid", planner_params={"speed": 0.2}),),
    generator=SmokeWorld(),
    metrics=("success", "time_s"),
    report=toy_section,
    comparisons=toy_comparisons,
    figures=(toy_figure,),
)


@pytest.fixture
def toy(monkeypatch: pytest.MonkeyPatch) -> Suite:
    for reg in (SUITES, GROUPS):  # registrations made here vanish after the test
        monkeypatch.setattr(reg, "_items", dict(reg._items))
        monkeypatch.setattr(reg, "_help", dict(reg._help))
    SUITES.register("toy")(TOY)
    GROUPS.register("toys", help="the toy suites")(("toy",))
    return TOY


def test_a_registered_suite_is_run_reported_and_drawn(toy: Suite, tmp_path: Path) -> None:
    assert resolve_suites("toy") == [toy]
    assert resolve_suites("toys") == [toy]
    assert ("toy", toy.description) in suite_table()
    assert ("toys", "the toy suites: toy") in suite_table()
    assert run_suite("toy", jobs=1, out_dir=tmp_path, progress=False, keep_logs=1).complete
    summary, path = build_report(tmp_path)
    text = path.read_text()
    assert "### Toy section\n\n1 methods." in text
    (c,) = summary["suites"]["toy"]["comparisons"]
    assert c["quantity"] == "path length" and c["paper"] == 5.0 and c["ours"] is not None
    assert "| path length |" in text
    assert [f["key"] for f in summary["figures"]] == ["toy_paths"]
    assert (tmp_path / "figures" / "toy_paths.png").is_file()


def test_a_failing_suite_figure_is_a_note(toy: Suite, tmp_path: Path) -> None:
    def broken(store: Store, out: Path) -> Figure:
        """Broken figure."""
        raise RuntimeError("no ink")

    SUITES._items["toy"] = replace(toy, figures=(broken,))
    assert run_suite("toy", jobs=1, out_dir=tmp_path, progress=False, keep_logs=1).complete
    summary, _ = build_report(tmp_path)
    (fig,) = summary["figures"]
    assert fig["path"] is None and "no ink" in fig["note"]


def test_measurements_are_written_and_merged(tmp_path: Path) -> None:
    from hinav.bench.suites import SUITES as ALL

    out = tmp_path / "sweep"
    assert run_suite(ALL.get("smoke"), trials=1, jobs=1, out_dir=out, progress=False).complete
    (out / "perf.json").write_text('[{"name": "dwa_cycle", "median_ms": 1.5, "ratio": 3.0}]')
    target = tmp_path / "docs" / "measurements.md"
    target.parent.mkdir()
    target.write_text(merge("", {"other": ["## other", "", "kept"]}))
    build_report(out, figures=False, measurements=target)
    text = target.read_text()
    assert text.startswith("# Measured figures\n")
    assert "<!-- begin: smoke -->\n## smoke\n" in text and "<!-- end: smoke -->" in text
    assert "kept" in text  # another suite's section survives
    assert text.index("begin: other") < text.index("begin: smoke") < text.index("begin: perf")
    assert "| `none+pid` | 1 | 100 % (1/1)" in text
    assert "| `dwa_cycle` | 1.5 | – | – | 3 |" in text
    # the same through the CLI: idempotent, and the file is named in the output
    import typer
    from typer.testing import CliRunner

    from hinav.bench.commands import report

    app = typer.Typer(add_completion=False)
    app.command("report")(report)
    app.command("other")(lambda: None)  # two commands: `report` stays a subcommand
    res = CliRunner().invoke(
        app, ["report", str(out), "--no-figures", "--measurements", str(target)]
    )
    assert res.exit_code == 0, res.output
    assert "measurements.md" in res.output.replace("\n", "")  # rich wraps long paths
    assert target.read_text() == text


def test_a_complete_sweep_exits_0_even_when_episodes_fail_and_1_when_trials_cannot_run(
    toy: Suite, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The documented exit codes of ``hinav bench``: an episode that does not succeed is
    a result (exit 0); a trial that could not run (an unknown component) is exit 1."""
    import sys

    from hinav.cli import main

    stuck = replace(
        TOY,
        name="toy-stuck",
        methods=(  # it creeps: the progress checker ends it stuck
            Method(name="blind", planner="none", controller="pid", planner_params={"speed": 0.001}),
        ),
    )
    broken = replace(
        TOY, name="toy-broken", methods=(Method(name="x", planner="no-such", controller="pid"),)
    )
    SUITES.register("toy-stuck")(stuck)
    SUITES.register("toy-broken")(broken)
    codes = {}
    for name in ("toy-stuck", "toy-broken"):
        argv = ["hinav", "bench", name, "--jobs", "1", "--no-progress", "--no-report"]
        monkeypatch.setattr(sys, "argv", [*argv, "--out", str(tmp_path / name)])
        with pytest.raises(SystemExit) as exit_:
            main()
        codes[name] = exit_.value.code
    with Store(tmp_path / "toy-stuck" / "results.sqlite") as store:
        (record,) = store.records()
    assert record.status not in ("succeeded", "error")
    assert codes == {"toy-stuck": 0, "toy-broken": 1}
