"""The benchmark suites, one module each, registered in :data:`~hinav.bench.suite.SUITES`.

Each module owns its worlds (a seeded generator), its methods, its report section (the
paper's table beside our figures) and its figures, and ends with one
``SUITES.register(NAME)(Suite(...))``:

* ``paper-planning`` (:mod:`.paper_planning`; §4.1, Table 2, Fig. 12): standard vs
  improved DWA, both with the proposed MPC, on 20 random obstacle fields along a ~100 m
  warehouse route;
* ``paper-tracking`` (:mod:`.paper_tracking`; §4.2, Table 3, Figs. 13–15): the improved
  DWA with PID, MPC (Np = 10) and the curvature-adaptive MPC on the same kind of worlds;
* ``scene-1`` (:mod:`.scene_1`; §4.3.1, Fig. 19): two obstacles with a passable gap, then
  a third;
* ``scene-2`` (:mod:`.scene_2`; §4.3.2, Figs. 21–22): a person walking back and forth
  along and across the path; ``dwa+pid`` against the full stack;
* ``smoke`` (:mod:`.smoke`): a 6 m straight with one obstacle beside it, for tests and a
  quick check;
* ``barn`` (:mod:`.barn`) and ``mrpb`` (:mod:`.mrpb`): the public benchmarks, read from the
  shared data folder;
* ``soak`` (:mod:`.soak`): short random episodes with random faults;
* ``corners`` (:mod:`.corners`): the route worlds with bare right-angle corners (no
  rounding), for turning at kinks and ``standstill_s``;
* ``crossing`` (:mod:`.crossing`): people crossing an aisle back and forth at walking
  speeds, reactive and oblivious, for yielding (``yield_s``); ``scene-2-walking`` and
  ``aisle-walking`` (:mod:`.aisle_walking`): Scene II and the default aisle with their person
  at 1.0-1.4 m/s;
* ``tune-toy`` (:mod:`.tune_toy`): analytic episodes of two parameters with a known
  optimum, for checking ``hinav tune`` in seconds.

``hinav bench all`` runs the group ``all`` (:data:`PAPER_SUITES`). Adding a suite: a new
module here and one import line below.
"""

from __future__ import annotations

from hinav.bench.suite import (
    GROUPS,
    SUITES,
    Method,
    Suite,
    WorldGenerator,
    stack,
    trial_seed,
    world_rng,
)
from hinav.bench.suites import (  # the suites register themselves on import
    aisle_walking,
    barn,
    corners,
    crossing,
    mrpb,
    paper_planning,
    paper_tracking,
    scene_1,
    scene_2,
    smoke,
    soak,
    tune_toy,
)
from hinav.bench.suites.paper_planning import CorridorGrid, RandomRouteWorld, corridor_exists
from hinav.bench.suites.scene_1 import GapScene, through_gap
from hinav.bench.suites.scene_2 import PersonScene
from hinav.bench.suites.smoke import SmokeWorld
from hinav.bench.worlds import (
    OBSTACLE_RADIUS,
    PATH_SPACING,
    PERSON_RADIUS,
    ROBOT_RADIUS,
    ROBOT_SPEC,
    SAFETY_MARGIN,
    SENSOR_SPEC,
    V_MAX,
    global_path_of,
)
from hinav.errors import InputError

PAPER_SUITES = ("paper-planning", "paper-tracking", "scene-1", "scene-2")
"""The suites ``hinav bench all`` runs."""
GROUPS.register("all", help="the four paper suites")(PAPER_SUITES)


def resolve_suites(name: str) -> list[Suite]:
    """The suites ``name`` stands for: a group (``all``: :data:`PAPER_SUITES`), one
    registered name, or ``NAME[SELECTION]`` for a suite that takes a selection
    (:attr:`Suite.select`).

    Raises:
        InputError: An unknown name (the message lists the known ones), a selection for a
            suite that takes none, or a selection the suite refuses.
    """
    if name in GROUPS:
        return [SUITES.get(n) for n in GROUPS.get(name)]
    base, selection = name, None
    if name.endswith("]") and "[" in name:
        base, selection = name[:-1].split("[", 1)
    if base not in SUITES:
        grouped = [n for g in GROUPS.names() for n in GROUPS.get(g)]
        others = [n for n in SUITES.names() if n not in grouped]
        known = ", ".join([*GROUPS.names(), *grouped, *others])
        raise InputError(f"unknown suite {base!r} (known: {known})", field="SUITE")
    suite = SUITES.get(base)
    if selection is None:
        return [suite]
    if suite.select is None:
        raise InputError(f"suite {base!r} takes no selection [...]", field="SUITE")
    return [suite.select(suite, selection)]


def select_methods(suites: list[Suite], patterns: str) -> list[Suite]:
    """``suites`` restricted to the methods named by ``patterns``: comma-separated names
    or shell-style globs (``improved-dwa+*``) matched against each suite's method names.
    A suite none of whose methods match is left out.

    Raises:
        InputError: An empty list, or a pattern that matches no method of any of the
            suites (the message lists their methods).
    """
    import fnmatch
    from dataclasses import replace

    wanted = [p.strip() for p in patterns.split(",") if p.strip()]
    if not wanted:
        raise InputError("give at least one method name or glob", field="--methods")
    names = [m.name for s in suites for m in s.methods]
    for pattern in wanted:
        if not fnmatch.filter(names, pattern):
            known = ", ".join(dict.fromkeys(names))
            raise InputError(f"{pattern!r} matches no method (known: {known})", field="--methods")
    out = []
    for suite in suites:
        chosen = tuple(
            m for m in suite.methods if any(fnmatch.fnmatchcase(m.name, p) for p in wanted)
        )
        if chosen:
            out.append(replace(suite, methods=chosen))
    return out


def suite_table() -> list[tuple[str, str]]:
    """``(name, description)`` of every suite, plus the groups (``all``), for ``hinav list``."""
    rows = [(n, SUITES.get(n).description) for n in SUITES.names()]
    rows += [(g, f"{GROUPS.help(g)}: " + ", ".join(GROUPS.get(g))) for g in GROUPS.names()]
    return rows


__all__ = [
    "GROUPS",
    "OBSTACLE_RADIUS",
    "PAPER_SUITES",
    "PATH_SPACING",
    "PERSON_RADIUS",
    "ROBOT_RADIUS",
    "ROBOT_SPEC",
    "SAFETY_MARGIN",
    "SENSOR_SPEC",
    "SUITES",
    "V_MAX",
    "CorridorGrid",
    "GapScene",
    "Method",
    "PersonScene",
    "RandomRouteWorld",
    "SmokeWorld",
    "Suite",
    "WorldGenerator",
    "aisle_walking",
    "barn",
    "corners",
    "corridor_exists",
    "crossing",
    "global_path_of",
    "mrpb",
    "paper_planning",
    "paper_tracking",
    "resolve_suites",
    "scene_1",
    "scene_2",
    "select_methods",
    "smoke",
    "soak",
    "stack",
    "suite_table",
    "through_gap",
    "trial_seed",
    "tune_toy",
    "world_rng",
]
