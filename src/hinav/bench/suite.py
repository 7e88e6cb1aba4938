"""What a benchmark suite is, and the registry the suites plug into (paper §4).

A :class:`Suite` names the methods it compares (a :class:`Method` is a planner, a
controller and their parameters), the number of trials it runs by default, the metrics it
is about, and a *seeded world generator*: ``suite.scenario(trial, seed)`` builds the same
world for the same ``(trial, seed)`` in any process, and every method of a trial is run on
that same world (common random numbers). Generators build a scenario *spec* (the dict a
scenario YAML holds) and validate it with :class:`~hinav.scenario.spec.ScenarioSpec`, so a
generated world obeys exactly the rules of a hand-written one.

A suite also owns its part of the report: ``report`` (its section of ``report.md``: the
paper's table beside our figures), ``comparisons`` (the relative changes the paper quotes,
judged against ours) and ``figures`` (the analogues of the paper's figures; by default the
driven paths of every method). :mod:`hinav.bench.report` and :mod:`hinav.bench.figures`
ask the suite and never branch on its name.

Adding a suite: one module in :mod:`hinav.bench.suites` that ends with
``SUITES.register("name")(Suite(...))``, and one import line in that package's
``__init__``. ``GROUPS`` names sets of suites run together (``all``).

Randomness: the world of trial ``k`` under seed ``S`` is drawn from
``np.random.default_rng(SeedSequence(entropy=S, spawn_key=(k, stream)))`` where ``stream``
is a constant of the generator (CRC-32 of its name), and the episode seed (simulator and
stack randomness) is :func:`trial_seed` ``(S, k)``. Both depend on nothing else.

Benchmarks and the safety layer: :func:`require_safety` refuses (an ``InputError``, exit 2
from ``hinav bench``) a suite whose method or generated scenario turns the safety layer
off.
"""

from __future__ import annotations

import hashlib
import json
import zlib
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path as FsPath
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np

from hinav import __version__ as HINAV_VERSION
from hinav.config import validate
from hinav.errors import InputError
from hinav.registry import Registry
from hinav.scenario.overlay import Overlay, merged_params
from hinav.scenario.spec import Scenario, ScenarioSpec, build_scenario

if TYPE_CHECKING:
    from hinav.bench.figures import Figure
    from hinav.bench.store import Store
    from hinav.bench.tables import Comparison
    from hinav.sim.episode import EpisodeResult

# ============================================================================ seeding


def trial_seed(seed: int, trial: int) -> int:
    """The episode seed of trial ``trial`` of a sweep with base seed ``seed``.

    ``SeedSequence(entropy=seed, spawn_key=(trial,))``'s first 32-bit word: independent
    streams per trial, the same in every process and on every machine.

    Args:
        seed: Base seed of the sweep, >= 0.
        trial: Trial index, >= 0.

    Returns:
        A seed in ``[0, 2**32)``.
    """
    ss = np.random.SeedSequence(entropy=int(seed), spawn_key=(int(trial),))
    return int(ss.generate_state(1, dtype=np.uint32)[0])


def world_rng(seed: int, trial: int, stream: str) -> np.random.Generator:
    """The generator that draws the world of ``trial`` under ``seed`` for generator ``stream``."""
    key = zlib.crc32(stream.encode("utf-8"))
    ss = np.random.SeedSequence(entropy=int(seed), spawn_key=(int(trial), key))
    return np.random.default_rng(ss)


# ============================================================================ methods


@dataclass(frozen=True, kw_only=True)
class Method:
    """One navigation stack compared in a suite.

    Attributes:
        name: Label in tables and the store (``"improved-dwa+adaptive-mpc"``).
        planner: Registered planning layer name (``hinav list``).
        controller: Registered controller name.
        planner_params: Overrides of the planner's parameters (default: its own defaults).
        controller_params: Overrides of the controller's parameters.
        scenario: Top-level sections of the scenario spec that this method replaces in every
            trial's world (e.g. ``{"robot": {...}, "sensor": {...}}`` for a robot profile);
            empty: the generator's spec as it is.
    """

    name: str
    planner: str
    controller: str
    planner_params: Mapping[str, Any] = field(default_factory=dict)
    controller_params: Mapping[str, Any] = field(default_factory=dict)
    scenario: Mapping[str, Any] = field(default_factory=dict)

    def with_overlay(self, overlay: Overlay, *, name: str | None = None) -> Method:
        """This method with ``overlay``'s sections for its planner and controller merged
        into its parameters (:func:`hinav.scenario.overlay.deep_merge`); a section for
        another component is left out. ``name``: the new method's name (default: the same).
        """
        from dataclasses import replace

        merged: dict[str, dict[str, Any]] = {}
        for section, own, params in (
            ("planner", self.planner, self.planner_params),
            ("controller", self.controller, self.controller_params),
        ):
            if overlay.name(section) in (None, own):
                merged[section] = merged_params(overlay, section, own, params)
            else:
                merged[section] = dict(params)
        return replace(
            self,
            name=self.name if name is None else name,
            planner_params=merged["planner"],
            controller_params=merged["controller"],
        )

    def takes(self, overlay: Overlay) -> bool:
        """Whether some section of ``overlay`` is for this method's planner or controller."""
        return any(
            overlay.params(section) and overlay.name(section) in (None, own)
            for section, own in (("planner", self.planner), ("controller", self.controller))
        )

    def config(self) -> dict[str, Any]:
        """The JSON-ready configuration (what the config hash covers)."""
        out = {
            "planner": self.planner,
            "controller": self.controller,
            "planner_params": dict(self.planner_params),
            "controller_params": dict(self.controller_params),
        }
        if self.scenario:  # only when set, so the hashes of existing methods stay the same
            out["scenario"] = dict(self.scenario)
        return out


def stack(planner: str, controller: str, **kw: Any) -> Method:
    """A :class:`Method` named ``planner+controller``."""
    return Method(name=f"{planner}+{controller}", planner=planner, controller=controller, **kw)


# ============================================================================ generators


class WorldGenerator(Protocol):
    """Draws the scenario spec of one trial."""

    @property
    def name(self) -> str:
        """Generator name (also its random stream key)."""
        ...

    @property
    def version(self) -> int:
        """Bumped whenever the worlds it draws change (part of the config hash)."""
        ...

    def spec(self, trial: int, seed: int) -> dict[str, Any]:
        """The scenario spec dict of ``trial`` under ``seed`` (deterministic)."""
        ...

    def params(self) -> dict[str, Any]:
        """The generator's parameters (JSON-ready; part of the config hash)."""
        ...


# ============================================================================ suites

ExtraMetrics = Callable[[Scenario, "EpisodeResult"], dict[str, Any]]
"""Suite-specific metrics of one episode, from its scenario and result."""
ReportSection = Callable[[dict[str, Any]], list[str]]
"""A suite's own report.md lines, from its ``summary.json`` entry."""
Comparisons = Callable[[dict[str, Any]], list["Comparison"]]
"""The relative changes the paper quotes for a suite, from its ``summary.json`` entry."""
FigureFn = Callable[["Store", FsPath], "Figure"]
"""Draws one report figure from the store into a directory."""
AnalyticFn = Callable[[Method, int, int], tuple[str, dict[str, Any]]]
"""An analytic stand-in for an episode: ``(method, trial, seed) -> (status, metrics)``."""
SplitFn = Callable[["Suite"], tuple["Suite", "Suite"]]
"""A suite's tuning and held-back parts: ``suite -> (tuning, held_back)``."""


@dataclass(frozen=True, kw_only=True)
class Suite:
    """A benchmark: methods x trials on seeded worlds.

    Attributes:
        name: Registry name (``hinav bench NAME``).
        description: One line for ``hinav list``.
        default_trials: Trials run when ``--trials`` is not given.
        methods: The compared methods (unique names).
        generator: The seeded world generator.
        metrics: Metric keys of interest (report tables, the CLI summary).
        extra_metrics: Suite-specific metrics computed from the scenario and the episode
            (deterministic; stored with the episode's metrics), or ``None``.
        estimated_s: Projected wall time of one trial with the full stack [s] (longest
            trials are scheduled first).
        select: Builds the suite restricted to a selection (``hinav bench NAME[SEL]``, e.g.
            ``barn[0:300:6]``), or ``None`` when the suite takes none.
        report: The suite's own report.md section (after the table of the methods) from
            its ``summary.json`` entry, or ``None``.
        comparisons: The relative changes the paper quotes, judged against ours (stored in
            ``summary.json`` and tabulated after the section), or ``None``.
        figures: The suite's report figures, in order; empty: the driven paths of every
            stored method (:func:`~hinav.bench.figures.suite_paths`).
        datasets: The public datasets it reads (:data:`hinav.io.datasets.DATASETS` names);
            ``hinav bench`` refuses to start (exit 2, naming the extra to install) while
            one is not found.
        split: Its tuning and held-back parts for ``hinav tune`` (BARN: the challenge's 50
            test worlds are held back), or ``None``: the held-back worlds are drawn under
            another seed (:mod:`hinav.tune.split`).
        analytic: Computes an episode's status and metrics from the method's parameters
            instead of simulating it (a toy suite that checks the tuner and the harness in
            milliseconds), or ``None``: the closed loop.
    """

    name: str
    description: str
    default_trials: int
    methods: tuple[Method, ...]
    generator: WorldGenerator
    metrics: tuple[str, ...] = ("success", "path_length_m")
    extra_metrics: ExtraMetrics | None = None
    estimated_s: float = 1.0
    select: Callable[[Suite, str], Suite] | None = None
    report: ReportSection | None = None
    comparisons: Comparisons | None = None
    figures: tuple[FigureFn, ...] = ()
    datasets: tuple[str, ...] = ()
    split: SplitFn | None = None
    analytic: AnalyticFn | None = None

    def __post_init__(self) -> None:
        names = [m.name for m in self.methods]
        if len(set(names)) != len(names):
            raise ValueError(f"suite {self.name!r}: duplicate method names {names}")
        if self.default_trials < 1:
            raise ValueError(f"suite {self.name!r}: default_trials must be >= 1")

    def method(self, name: str) -> Method:
        """The method called ``name``."""
        for m in self.methods:
            if m.name == name:
                return m
        raise KeyError(name)

    def spec(self, trial: int, seed: int, method: Method | None = None) -> dict[str, Any]:
        """The scenario spec dict of ``trial`` under ``seed`` (with ``method.scenario``'s
        sections in place of the generator's)."""
        spec = self.generator.spec(int(trial), int(seed))
        if method is not None and method.scenario:
            spec = {**spec, **method.scenario}
        return spec

    def scenario(self, trial: int, seed: int, method: Method | None = None) -> Scenario:
        """The validated, built scenario of ``trial`` under ``seed`` (the same world for
        every method; a method with ``scenario`` sections changes only those)."""
        spec = validate(
            ScenarioSpec, self.spec(trial, seed, method), source=f"{self.name}[{trial}]"
        )
        return build_scenario(spec)

    def config_hash(self, method: Method) -> str:
        """Hash of the method's config, the generator (name, version, parameters) and hinav's
        version: a store holding trials with another hash is refused on resume."""
        payload = {
            "method": method.config(),
            "generator": {
                "name": self.generator.name,
                "version": self.generator.version,
                "params": self.generator.params(),
            },
            "hinav": HINAV_VERSION,
        }
        blob = json.dumps(payload, sort_keys=True, default=str).encode("utf-8")
        return hashlib.sha256(blob).hexdigest()[:16]


SUITES: Registry[Suite] = Registry("suite")
"""Every benchmark suite by name (``hinav bench NAME``; :mod:`hinav.bench.suites` fills it)."""
GROUPS: Registry[tuple[str, ...]] = Registry("suite group")
"""Names that stand for several suites (``hinav bench all``)."""


def apply_overlay(suites: Sequence[Suite], overlay: Overlay) -> tuple[list[Suite], list[str]]:
    """``suites`` with ``overlay`` merged into each method it is for
    (:meth:`Method.with_overlay`), and the ``suite/method`` names that took it.

    Raises:
        InputError: No method of any of the suites takes a section of the overlay.
    """
    from dataclasses import replace

    out: list[Suite] = []
    took: list[str] = []
    for suite in suites:
        methods = []
        for m in suite.methods:
            if m.takes(overlay):
                methods.append(m.with_overlay(overlay))
                took.append(f"{suite.name}/{m.name}")
            else:
                methods.append(m)
        out.append(replace(suite, methods=tuple(methods)))
    if not took:
        wanted = " + ".join(n or "any" for n in (overlay.planner_name, overlay.controller_name))
        raise InputError(
            f"no method of {', '.join(s.name for s in suites)} uses its components ({wanted})",
            source=overlay.source,
            field="--params",
        )
    return out, took


def require_safety(suites: Sequence[Suite], seed: int = 0) -> None:
    """Refuse a benchmark that would run a method without the safety layer.

    Checks each method's scenario sections and the generated scenario of trial 0 for each
    method: a ``safety:`` section with ``enabled: false`` is refused.

    Raises:
        InputError: Naming the suite, the method and the field.
    """
    for suite in suites:
        for method in suite.methods:
            sections = dict(getattr(method, "scenario", None) or {})
            try:
                spec = suite.spec(0, seed, method)
            except TypeError:  # a suite without method sections
                spec = suite.spec(0, seed)
            for where, data in (("method scenario", sections), ("generated scenario", spec)):
                safety = data.get("safety") if isinstance(data, dict) else None
                if isinstance(safety, dict) and safety.get("enabled") is False:
                    raise InputError(
                        f"a benchmark cannot turn the safety layer off ({where} of method "
                        f"{method.name!r})",
                        source=suite.name,
                        field="safety.enabled",
                    )


def require_datasets(suites: Sequence[Suite]) -> None:
    """Refuse a benchmark whose public dataset (:attr:`Suite.datasets`) is not found.

    Raises:
        InputError: One line naming the suite, the dataset and the extra that installs it
            (:func:`hinav.io.datasets.require_dataset`).
    """
    from hinav.io.datasets import require_dataset

    for suite in suites:
        for name in suite.datasets:
            try:
                require_dataset(name)
            except InputError as exc:
                raise InputError(exc.reason, source=suite.name) from None


__all__ = [
    "GROUPS",
    "SUITES",
    "AnalyticFn",
    "Comparisons",
    "ExtraMetrics",
    "FigureFn",
    "Method",
    "ReportSection",
    "SplitFn",
    "Suite",
    "WorldGenerator",
    "apply_overlay",
    "require_datasets",
    "require_safety",
    "stack",
    "trial_seed",
    "world_rng",
]
