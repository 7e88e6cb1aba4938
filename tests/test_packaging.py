"""The distributions agree: hinav and its data package hinav-benchmarks share one version,
which hinav's `benchmarks` extra pins, and every dataset ships with its licence."""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Any

from hinav.io.datasets import DATASETS

ROOT = Path(__file__).resolve().parents[1]
DATA_PKG = ROOT / "packages" / "hinav-benchmarks"


def _project(path: Path) -> dict[str, Any]:
    project: dict[str, Any] = tomllib.loads(path.read_text(encoding="utf-8"))["project"]
    return project


def test_the_data_package_has_hinavs_version_and_the_extra_pins_it() -> None:
    hinav = _project(ROOT / "pyproject.toml")
    data = _project(DATA_PKG / "pyproject.toml")
    assert data["version"] == hinav["version"]
    assert hinav["optional-dependencies"]["benchmarks"] == [f"hinav-benchmarks=={hinav['version']}"]


def test_every_dataset_ships_with_its_licence_readme_and_marker_file() -> None:
    data = _project(DATA_PKG / "pyproject.toml")
    pkg = DATA_PKG / "src" / "hinav_benchmarks"
    assert (pkg / "PROVENANCE.md").is_file()
    for d in DATASETS:
        folder = pkg / d.name
        assert (folder / "README.md").is_file(), d.name
        assert (folder / d.marker).is_file(), d.name
        licences = sorted(folder.glob("LICENSE*"))
        assert licences, d.name
        for lic in licences:  # in the wheel's dist-info too
            assert str(lic.relative_to(DATA_PKG)) in data["license-files"], lic
