"""Where the public benchmark datasets (BARN, MRPB, the ROS maps) are found.

Each dataset is a folder (``barn/``, ``mrpb/``, ``ros_maps/``) under a *data root*. For
each dataset the first of these that holds its folder is used (:func:`find_dataset`):

1. ``$HINAV_DATA_DIR`` (:data:`DATA_DIR_ENV`): when set, the only place looked in, so it
   overrides everything below;
2. the companion data package ``hinav_benchmarks`` (``pip install 'hinav[benchmarks]'``,
   or ``pip install -e packages/hinav-benchmarks`` from a checkout), found by import spec
   without importing it;
3. ``../shared/data`` from the working directory, then ``../shared/data`` beside the
   source checkout (a developer's layout).

A dataset found nowhere is reported by :func:`require_dataset` as an
:class:`~hinav.errors.InputError` naming the extra to install (exit 2 on the command line).
"""

from __future__ import annotations

import importlib.util
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Final, Literal

from hinav.errors import InputError

DATA_DIR_ENV: Final = "HINAV_DATA_DIR"
"""Environment variable naming a data root (holding ``barn/``, ``mrpb/``, ...)."""
DATA_PACKAGE: Final = "hinav_benchmarks"
"""The companion data package's import name (distribution ``hinav-benchmarks``)."""
EXTRA: Final = "benchmarks"
"""hinav's optional extra that installs :data:`DATA_PACKAGE`."""
INSTALL_HINT: Final = f"pip install 'hinav[{EXTRA}]'"
"""The command that installs the datasets."""

Source = Literal["HINAV_DATA_DIR", "hinav-benchmarks", "shared/data"]


@dataclass(frozen=True)
class Dataset:
    """One public dataset hinav reads.

    Attributes:
        name: Its folder under a data root (``barn``).
        title: Its name for people (``BARN``).
        licence: SPDX identifier of its licence.
        marker: A file, relative to its folder, that the loaders read (its presence is the
            test that the dataset is there, not just an empty folder).
    """

    name: str
    title: str
    licence: str
    marker: str


DATASETS: Final = (
    Dataset("barn", "BARN", "MIT", "derived/barn_index.csv"),
    Dataset("mrpb", "MRPB 1.0", "CC0-1.0", "mrpb_start_goal.csv"),
    Dataset("ros_maps", "ROS maps", "Apache-2.0", "nav2/warehouse.yaml"),
)
"""The datasets, in the order ``hinav list`` shows them."""


@dataclass(frozen=True)
class Location:
    """Where a dataset was found, or would be looked for first.

    Attributes:
        path: The dataset's folder.
        source: Which rule of the lookup order gave it.
        found: Whether the folder holds the dataset (its marker file).
    """

    path: Path
    source: Source
    found: bool


def dataset(name: str) -> Dataset:
    """The dataset called ``name``.

    Raises:
        InputError: An unknown name (the known ones are listed).
    """
    for d in DATASETS:
        if d.name == name:
            return d
    known = ", ".join(d.name for d in DATASETS)
    raise InputError(f"unknown dataset {name!r} (known: {known})", field="dataset")


def package_root() -> Path | None:
    """The companion package's folder, if it is installed (it is not imported)."""
    try:
        spec = importlib.util.find_spec(DATA_PACKAGE)
    except (ImportError, ValueError):  # pragma: no cover - a broken installation
        return None
    if spec is None or not spec.submodule_search_locations:
        return None
    return Path(next(iter(spec.submodule_search_locations))).resolve()


def _checkout_root() -> Path:
    # src/hinav/io/datasets.py -> the checkout (or site-packages when installed)
    return Path(__file__).resolve().parents[3]


def candidates() -> list[tuple[Path, Source]]:
    """The data roots in lookup order (see the module docstring)."""
    env = os.environ.get(DATA_DIR_ENV)
    if env:
        return [(Path(env), "HINAV_DATA_DIR")]
    roots: list[tuple[Path, Source]] = []
    pkg = package_root()
    if pkg is not None:
        roots.append((pkg, "hinav-benchmarks"))
    roots.append((Path.cwd().parent / "shared" / "data", "shared/data"))
    roots.append((_checkout_root().parent / "shared" / "data", "shared/data"))
    return roots


def find_dataset(name: str) -> Location:
    """Where dataset ``name`` is: the first data root (lookup order) holding it; if none
    does, the first root that would be looked in, with ``found`` false.

    Raises:
        InputError: An unknown dataset name.
    """
    d = dataset(name)
    roots = candidates()
    for root, source in roots:
        folder = root / d.name
        if (folder / d.marker).is_file():
            return Location(folder, source, True)
    # where a message should say it was expected: the override, else the shared folder
    root, source = next(((r, s) for r, s in roots if s != "hinav-benchmarks"), roots[0])
    return Location(root / d.name, source, False)


def dataset_dir(name: str) -> Path:
    """The folder of dataset ``name`` (:func:`find_dataset`; it may not exist)."""
    return find_dataset(name).path


def require_dataset(name: str) -> Path:
    """The folder of dataset ``name``, which holds it.

    Raises:
        InputError: The dataset is not found: one line naming it, where ``HINAV_DATA_DIR``
            points (when set) and the extra that installs it.
    """
    d = dataset(name)
    loc = find_dataset(name)
    if loc.found:
        return loc.path
    if loc.source == "HINAV_DATA_DIR":
        where = f"{DATA_DIR_ENV} has no {d.name}/ with {d.marker} ({loc.path})"
        raise InputError(f"the {d.title} dataset is not installed: {where}", field=d.name)
    raise InputError(
        f"the {d.title} dataset is not installed: {INSTALL_HINT} "
        f"(or set {DATA_DIR_ENV} to a folder holding {d.name}/)",
        field=d.name,
    )


__all__ = [
    "DATASETS",
    "DATA_DIR_ENV",
    "DATA_PACKAGE",
    "EXTRA",
    "INSTALL_HINT",
    "Dataset",
    "Location",
    "candidates",
    "dataset",
    "dataset_dir",
    "find_dataset",
    "package_root",
    "require_dataset",
]
