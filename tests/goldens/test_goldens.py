"""The golden logs are reproduced bit for bit (``make goldens`` regenerates them)."""

from __future__ import annotations

import pytest

from goldens import CASES, Case, differences, load, record

pytestmark = pytest.mark.loop


@pytest.mark.parametrize("case", CASES, ids=lambda c: c.stem)
def test_golden_log_is_reproduced_bit_for_bit(case: Case) -> None:
    assert case.file.exists(), f"no golden for {case.stem}: run `make goldens`"
    diff = differences(load(case), record(case))
    assert not diff, f"{case.stem} changed (run `make goldens` if deliberate):\n" + "\n".join(
        diff[:20]
    )
