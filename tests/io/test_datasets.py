"""Where the public datasets are found: HINAV_DATA_DIR, then the companion package
``hinav_benchmarks``, then ``../shared/data``; a missing one is exit 2 naming the extra."""

from __future__ import annotations

import importlib
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

from hinav.cli import app
from hinav.errors import InputError
from hinav.io import barn, datasets, mrpb

MARKERS = {d.name: d.marker for d in datasets.DATASETS}


def _data_root(root: Path, *names: str) -> Path:
    """A data root holding the marker file of each dataset in ``names``."""
    for name in names:
        marker = root / name / MARKERS[name]
        marker.parent.mkdir(parents=True, exist_ok=True)
        marker.write_text("x\n")
    return root


@pytest.fixture
def clean(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """No HINAV_DATA_DIR, no shared/data above the working directory or the checkout.
    Returns a scratch folder: the working directory is its ``cwd/``, the checkout its
    ``checkout/``."""
    monkeypatch.delenv(datasets.DATA_DIR_ENV, raising=False)
    monkeypatch.setattr(datasets, "_checkout_root", lambda: tmp_path / "checkout")
    (tmp_path / "cwd").mkdir()
    monkeypatch.chdir(tmp_path / "cwd")
    return tmp_path


@pytest.fixture
def nowhere(clean: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """No data anywhere: nor a companion package."""
    monkeypatch.setattr(datasets, "package_root", lambda: None)
    return clean


@pytest.fixture
def companion(clean: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """A ``hinav_benchmarks`` package on sys.path holding barn/ and mrpb/ (not ros_maps/),
    found by the real import-spec lookup. Returns its folder."""
    site = clean / "site"
    pkg = _data_root(site / datasets.DATA_PACKAGE, "barn", "mrpb")
    (pkg / "__init__.py").write_text("")
    monkeypatch.syspath_prepend(str(site))
    monkeypatch.delitem(sys.modules, datasets.DATA_PACKAGE, raising=False)
    importlib.invalidate_caches()
    return pkg.resolve()


def test_the_companion_package_is_found_without_any_variable(companion: Path) -> None:
    loc = datasets.find_dataset("barn")
    assert (loc.path, loc.source, loc.found) == (companion / "barn", "hinav-benchmarks", True)
    assert barn.barn_dir() == companion / "barn"
    assert mrpb.mrpb_dir() == companion / "mrpb"
    assert datasets.require_dataset("mrpb") == companion / "mrpb"
    assert datasets.DATA_PACKAGE not in sys.modules  # found, not imported


def test_hinav_data_dir_overrides_the_companion_package(
    companion: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    root = _data_root(tmp_path / "mine", "barn")
    monkeypatch.setenv(datasets.DATA_DIR_ENV, str(root))
    loc = datasets.find_dataset("barn")
    assert (loc.path, loc.source, loc.found) == (root / "barn", "HINAV_DATA_DIR", True)
    assert barn.barn_dir() == root / "barn"
    # the override is the only place looked in: mrpb is not taken from the package
    assert not datasets.find_dataset("mrpb").found
    with pytest.raises(InputError, match=r"HINAV_DATA_DIR has no mrpb/ with mrpb_start_goal"):
        datasets.require_dataset("mrpb")


def test_the_developer_layout_comes_after_the_package(
    companion: Path, clean: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    shared = _data_root(clean / "shared" / "data", "barn", "ros_maps")
    # the package has barn: it wins; it has no ros_maps: ../shared/data from the cwd gives it
    assert datasets.find_dataset("barn").source == "hinav-benchmarks"
    loc = datasets.find_dataset("ros_maps")
    assert (loc.path, loc.source) == (shared / "ros_maps", "shared/data")
    monkeypatch.chdir(clean)  # now only beside the checkout (clean/checkout)
    assert datasets.find_dataset("ros_maps").path == shared / "ros_maps"


def test_a_folder_without_the_data_is_not_the_dataset(nowhere: Path) -> None:
    (nowhere / "shared" / "data" / "barn").mkdir(parents=True)  # empty
    loc = datasets.find_dataset("barn")
    assert not loc.found and loc.path == nowhere / "shared" / "data" / "barn"
    with pytest.raises(InputError, match=r"^barn: the BARN dataset is not installed: pip install"):
        datasets.require_dataset("barn")


def test_unknown_dataset_names_the_known_ones() -> None:
    with pytest.raises(InputError, match=r"unknown dataset 'nope' \(known: barn, mrpb, ros_maps\)"):
        datasets.find_dataset("nope")


@pytest.mark.parametrize(("suite", "worlds"), [("barn", "0"), ("mrpb", "maze")])
def test_bench_without_the_dataset_is_exit_2_naming_the_extra(
    nowhere: Path, suite: str, worlds: str
) -> None:
    out = nowhere / "out"
    result = CliRunner().invoke(app, ["bench", suite, "--worlds", worlds, "--out", str(out)])
    assert result.exit_code == 2, result.output
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, lines
    assert lines[0].startswith(f"hinav: error: {suite}: the ")
    assert "dataset is not installed: pip install 'hinav[benchmarks]'" in lines[0]
    assert not out.exists()  # refused before the sweep started


def test_list_says_which_datasets_are_installed_and_where(companion: Path) -> None:
    result = CliRunner().invoke(app, ["list"])
    assert result.exit_code == 0, result.output
    table = result.output[result.output.index("benchmark datasets") :]
    assert "pip install 'hinav[benchmarks]'" in table
    rows = {line.split()[1]: line for line in table.splitlines() if line.startswith("│ ")}
    assert "installed (hinav-benchmarks" in rows["barn"] and str(companion / "barn") in rows["barn"]
    assert "not installed" in rows["ros_maps"]
