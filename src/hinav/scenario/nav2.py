"""A scenario with a nav2 params file overlaid (``hinav run --nav2-params``).

:mod:`hinav.io.nav2params` reads the file and maps its keys; this module applies the
mapping to a scenario and plans the global path on the mapped costmap.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path as FsPath
from typing import Any

from hinav.errors import InputError
from hinav.io.nav2params import load_nav2_params, overlay
from hinav.io.yamlio import read_yaml
from hinav.scenario.spec import (
    PlannerSpec,
    Scenario,
    ScenarioSpec,
    build_scenario,
    resolve_scenario,
)


def load_scenario_with_nav2(
    scenario: str | FsPath | None, nav2_file: str | FsPath, *, planner: str | None = None
) -> tuple[Scenario, list[str]]:
    """Load a scenario with a nav2 params file overlaid.

    When the scenario plans its global path on a map and the file sets the global
    costmap's inflation, the path is planned on that costmap.

    Returns:
        ``(scenario, warnings)``: the warnings are the unmapped keys (``key.path: why``)
        followed by the overlay's adjustments.

    Raises:
        InputError: A bad file or a mapped value hinav refuses (naming its path).
    """
    from hinav.config import validate

    mapped, unmapped = load_nav2_params(nav2_file)
    path = resolve_scenario(scenario)
    raw = read_yaml(path)
    if not isinstance(raw, dict):
        raise InputError("a scenario file must be a YAML mapping", source=path)
    data, adjust = overlay(raw, mapped, planner=planner, planner_keys=PlannerSpec.parameters_of)
    if mapped.get("costmap") and isinstance(data.get("replanning", {}), dict):
        section = dict(data.get("replanning", {}))  # its rolling costmap inflates alike
        section["costmap"] = {**dict(section.get("costmap") or {}), **mapped["costmap"]}
        data["replanning"] = section
    src = f"{path} + {nav2_file}"
    spec = validate(ScenarioSpec, data, source=src)
    scn = build_scenario(spec, source=path)
    costmap = mapped.get("costmap")
    if costmap:
        if scn.global_path is None:
            scn = _plan_with_inflation(scn, costmap, src)
        else:
            adjust.append(
                "costmap: the scenario gives its global path, so no costmap is planned on"
            )
    return scn, [*unmapped, *adjust]


def _plan_with_inflation(scn: Scenario, costmap: dict[str, Any], src: str) -> Scenario:
    from hinav.config import validate
    from hinav.planning.costmap import InflationConfig
    from hinav.scenario.stack import plan_scenario_path

    inflation = validate(InflationConfig, costmap, source=src, prefix="costmap")
    if scn.prior_grid is None and scn.world.grid is None:  # pragma: no cover
        return scn  # build_scenario gives a straight path then
    return dataclasses.replace(scn, global_path=plan_scenario_path(scn, inflation, src))
