"""The golden logs are reproduced bit for bit (``make goldens`` regenerates them).

The fresh replays of the bundled scenarios under the default stack (which they name by
naming none, tests/sim/test_episode.py) must also reach the goal with clearance: that is
asserted here on the same episode rather than on a second run.
"""

from __future__ import annotations

import json

import pytest

from goldens import CASES, Case, differences, load, record
from hinav.scenario.stack import DEFAULT_CONTROLLER, DEFAULT_PLANNER

pytestmark = pytest.mark.loop

MIN_CLEARANCE = 0.05
"""[m] the default stack keeps at least this from every obstacle on the bundled scenarios."""


def is_default_on_a_bundled_scenario(case: Case) -> bool:
    return not case.scenario.startswith("soak-") and (case.planner, case.controller) == (
        DEFAULT_PLANNER,
        DEFAULT_CONTROLLER,
    )


def test_every_bundled_scenario_is_replayed_under_the_default_stack() -> None:
    from hinav.scenario.spec import builtin_scenarios

    covered = {c.scenario for c in CASES if is_default_on_a_bundled_scenario(c)}
    assert covered == set(builtin_scenarios())


@pytest.mark.parametrize("case", CASES, ids=lambda c: c.stem)
def test_golden_log_is_reproduced_bit_for_bit(case: Case) -> None:
    assert case.file.exists(), f"no golden for {case.stem}: run `make goldens`"
    fresh = record(case)
    diff = differences(load(case), fresh)
    assert not diff, f"{case.stem} changed (run `make goldens` if deliberate):\n" + "\n".join(
        diff[:20]
    )
    if is_default_on_a_bundled_scenario(case):
        metrics = json.loads(str(fresh["__metrics__"]))
        assert str(fresh["__status__"]) == "succeeded", metrics
        assert metrics["min_clearance_m"] > MIN_CLEARANCE, metrics
