"""Every registered critic, on random trajectories: shape (K,), finite, non-negative,
deterministic, and its inputs left untouched (hypothesis)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from hinav.planning.critics import CRITICS, CriticInput, CriticParams

FINITE = st.floats(min_value=-1e3, max_value=1e3, allow_nan=False, allow_infinity=False)
POSITIVE = st.floats(min_value=0.0, max_value=1e3, allow_nan=False, allow_infinity=False)


@st.composite
def critic_inputs(draw: st.DrawFn) -> CriticInput:
    k = draw(st.integers(1, 12))
    t = draw(st.integers(1, 25))
    return CriticInput(
        trajectories=draw(hnp.arrays(np.float64, (k, t + 1, 3), elements=FINITE)),
        controls=draw(hnp.arrays(np.float64, (k, 2), elements=FINITE)),
        target=draw(hnp.arrays(np.float64, (2,), elements=FINITE)),
        clearance=draw(hnp.arrays(np.float64, (k,), elements=POSITIVE)),
        arc_free=draw(hnp.arrays(np.float64, (k,), elements=POSITIVE)),
        last_command=draw(hnp.arrays(np.float64, (2,), elements=FINITE)),
        params=CriticParams(
            obstacle_mode=draw(st.sampled_from(["arc", "clearance"])),
            goal_epsilon=draw(st.floats(1e-3, 1.0)),
        ),
        curvature_epsilon=draw(st.floats(1e-3, 10.0)),
    )


@pytest.mark.parametrize("name", CRITICS.names())
@settings(max_examples=150, deadline=None, database=None)
@given(data=critic_inputs())
def test_critics_are_finite_and_leave_their_inputs_alone(name: str, data: CriticInput) -> None:
    critic = CRITICS.get(name)()
    fields = ("trajectories", "controls", "target", "clearance", "arc_free", "last_command")
    before = {f: np.copy(getattr(data, f)) for f in fields}
    # no overflow, no division by zero, no invalid value (underflow to 0 is harmless)
    with np.errstate(over="raise", divide="raise", invalid="raise", under="ignore"):
        out = np.asarray(critic.score(data))
    assert out.shape == (len(data.controls),)
    assert np.all(np.isfinite(out)) and np.all(out >= 0.0)
    np.testing.assert_array_equal(out, critic.score(data))
    for f, v in before.items():
        np.testing.assert_array_equal(getattr(data, f), v, err_msg=f)
