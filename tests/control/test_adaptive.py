"""Curvature-adaptive reference point and horizons (eqs. 24-33) as pure functions."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hinav.config import validate
from hinav.control.mpc.adaptive import (
    AdaptationConfig,
    adapt,
    adapt_window,
    control_horizon,
    curvature_variation,
    distance_along_path,
    distance_to_path,
    lookahead_distance,
    prediction_horizon,
    reference_arclength,
    sgn,
    update_lookahead,
    window_lookahead,
    window_variation,
)
from hinav.core.path import Path
from hinav.errors import InputError

D_MIN, D_MAX, K1 = 0.15, 0.6, 0.02


def test_sgn_has_a_zero() -> None:
    assert sgn(0.3) == 1.0
    assert sgn(-1e-12) == -1.0
    assert sgn(0.0) == 0.0


def test_distances_of_eqs_24_to_26() -> None:
    d_on = distance_to_path(np.array([1.0, 2.0, 0.7]), np.array([1.0, 1.7]))
    assert d_on == pytest.approx(0.3)
    assert distance_along_path(2.0, 2.45) == pytest.approx(0.45)
    assert distance_along_path(2.0, 1.0) == 0.0
    assert lookahead_distance(0.3, 0.45) == pytest.approx(0.75)


def test_curvature_variation_is_scaled_absolute_difference() -> None:
    assert curvature_variation(0.5, -0.25, 0.4) == pytest.approx(0.3)
    assert curvature_variation(-0.25, 0.5, 0.4) == pytest.approx(0.3)


def test_lookahead_grows_by_delta_c_above_threshold() -> None:
    assert update_lookahead(0.2, 0.05, K1, D_MIN, D_MAX) == pytest.approx(0.25)


def test_lookahead_decays_by_kappa1_below_threshold() -> None:
    assert update_lookahead(0.3, 0.001, K1, D_MIN, D_MAX) == pytest.approx(0.3 - K1)


def test_lookahead_holds_at_exactly_the_threshold() -> None:
    # sgn(0) = 0: no change when delta_c equals kappa_1
    assert update_lookahead(0.3, K1, K1, D_MIN, D_MAX) == pytest.approx(0.3)


def test_lookahead_is_clamped() -> None:
    assert update_lookahead(0.58, 0.5, K1, D_MIN, D_MAX) == D_MAX
    assert update_lookahead(0.16, 0.0, K1, D_MIN, D_MAX) == D_MIN


def test_reference_point_is_nearest_point_at_minimum_lookahead() -> None:
    assert reference_arclength(3.0, 0.05, D_MIN, D_MIN, 10.0) == 3.0


def test_reference_point_matches_remaining_lookahead() -> None:
    # d_out = d_f - d_on above the minimum (eq. 30)
    assert reference_arclength(3.0, 0.05, 0.4, D_MIN, 10.0) == pytest.approx(3.35)
    # robot further from the path than d_f: p_near
    assert reference_arclength(3.0, 0.5, 0.4, D_MIN, 10.0) == 3.0
    # not beyond the end of the path
    assert reference_arclength(9.9, 0.0, 0.6, D_MIN, 10.0) == pytest.approx(10.0)


@pytest.mark.parametrize(
    ("d_f", "speed", "expected"),
    [
        (0.15, 0.3, 5),  # exactly 5.0 steps stays 5 (no spurious round-up)
        (0.6, 0.3, 20),  # exactly 20.0
        (0.31, 0.3, 11),  # 10.33 rounds up: the horizon covers at least d_f
        (0.3, 0.3, 10),
        (0.05, 0.3, 5),  # 1.67 clamped up to Np_min
        (0.6, 0.1, 20),  # 60 clamped down to Np_max
        (0.15, 0.0, 20),  # at rest v_floor = 0.05 m/s: 30 -> 20
        (0.15, -0.2, 8),  # |v_c|: 7.5 -> 8
    ],
)
def test_prediction_horizon_ceil(d_f: float, speed: float, expected: int) -> None:
    assert prediction_horizon(d_f, speed, 0.1, 5, 20, 0.05, "ceil") == expected


def test_prediction_horizon_round_half_up() -> None:
    assert prediction_horizon(0.31, 0.3, 0.1, 5, 20, 0.05, "round") == 10
    assert prediction_horizon(0.315, 0.3, 0.1, 5, 20, 0.05, "round") == 11  # 10.5
    assert prediction_horizon(0.01, 0.3, 0.1, 5, 20, 0.05, "round") == 5


@pytest.mark.parametrize(("np_", "expected"), [(5, 2), (10, 4), (12, 5), (20, 8), (1, 1)])
def test_control_horizon_ceil_of_mu_np(np_: int, expected: int) -> None:
    assert control_horizon(np_, 0.4) == expected


def test_control_horizon_is_at_least_one_and_at_most_np() -> None:
    assert control_horizon(5, 1e-6) == 1
    assert control_horizon(10, 1.0) == 10


def _corner_path() -> Path:
    """A straight 3 m, a 90 degree left arc of radius 0.5 m, then a straight 3 m."""
    straight = np.column_stack([np.linspace(0.0, 3.0, 151), np.zeros(151)])
    a = np.linspace(-np.pi / 2, 0.0, 40)[1:]
    arc = np.column_stack([3.0 + 0.5 * np.cos(a), 0.5 + 0.5 * np.sin(a)])
    out = np.column_stack([np.full(150, 3.5), np.linspace(0.5, 3.5, 151)[1:]])
    return Path(np.vstack([straight, arc, out]))


def _drive(path: Path, config: AdaptationConfig, s_from: float, s_to: float) -> list[float]:
    """Move p_near along the path at 0.03 m per cycle and record d_f."""
    d_f = config.reset_value
    out = []
    for s in np.arange(s_from, s_to, 0.03):
        step = adapt(path, float(s), 0.0, d_f, 0.3, 0.3, 0.1, config, 5, 20, 0.4)
        d_f = step.d_f
        out.append(d_f)
    return out


def test_lookahead_grows_on_a_curvature_jump_and_decays_on_the_straight() -> None:
    path = _corner_path()
    cfg = AdaptationConfig()
    d_f = _drive(path, cfg, 1.0, 7.0)
    s = np.arange(1.0, 7.0, 0.03)
    before = np.asarray(d_f)[s < 2.7]
    assert np.all(before == cfg.lookahead_min)  # a straight never grows d_f
    peak = int(np.argmax(d_f))
    assert d_f[peak] > cfg.lookahead_min + 0.05  # the corner's curvature jump grows it
    assert s[peak] < 3.0 + 0.25 * np.pi  # while near the arc (it starts at s = 3 m)
    # decays by kappa_1 per cycle afterwards and settles at d_fmin on the straight
    tail = np.asarray(d_f)[peak:]
    drops = -np.diff(tail)
    assert np.all(drops <= cfg.kappa1 + 1e-12)
    assert d_f[-1] == cfg.lookahead_min


def test_adapt_reports_consistent_horizons_and_reference_point() -> None:
    path = _corner_path()
    cfg = AdaptationConfig()
    step = adapt(path, 2.8, 0.02, 0.5, 0.25, 0.3, 0.1, cfg, 5, 20, 0.4)
    assert step.s_ref == pytest.approx(step.s_near + step.d_f - step.d_on)
    assert step.d_out == pytest.approx(step.s_ref - step.s_near)
    assert step.np == prediction_horizon(step.d_f, 0.25, 0.1, 5, 20, cfg.speed_floor)
    assert step.nc == math.ceil(0.4 * step.np)


def test_config_rejects_inconsistent_lookahead_range() -> None:
    with pytest.raises(InputError):
        validate(AdaptationConfig, {"lookahead_min": 0.5, "lookahead_max": 0.2})
    with pytest.raises(InputError):
        validate(AdaptationConfig, {"lookahead_reset": 0.9})
    with pytest.raises(InputError, match="unknown key"):
        validate(AdaptationConfig, {"kapa1": 0.1})
    assert AdaptationConfig(lookahead_reset=0.6).reset_value == 0.6


def test_window_variation_is_the_total_variation_of_the_curvature() -> None:
    assert window_variation(np.array([0.0, 0.0, 2.0, 2.0, 0.5])) == pytest.approx(3.5)
    assert window_variation(np.array([1.0])) == 0.0


def test_window_lookahead_by_hand() -> None:
    """Target d_on + d_fmin + kappa_w V; grows to it at once, decays by kappa_1, clamped."""
    assert window_lookahead(0.15, 0.1, 0.4, 0.5, K1, D_MIN, D_MAX) == pytest.approx(0.45)
    assert window_lookahead(0.45, 0.0, 0.0, 0.5, K1, D_MIN, D_MAX) == pytest.approx(0.43)
    assert window_lookahead(0.16, 0.0, 0.0, 0.5, K1, D_MIN, D_MAX) == pytest.approx(D_MIN)
    assert window_lookahead(0.15, 0.5, 2.0, 0.5, K1, D_MIN, D_MAX) == pytest.approx(D_MAX)


def test_window_rule_sees_the_corner_before_the_reference_point_does() -> None:
    """On the straight leading to the arc (s = 3 m), the window rule's horizon grows as soon
    as the arc enters the longest horizon's window (0.6 m ahead); the paper's rule waits
    until the reference point itself meets the curvature change."""
    path = _corner_path()
    cfg = AdaptationConfig(horizon_rule="window", window_gain=0.5)
    step = adapt_window(path, 2.7, 0.0, cfg.lookahead_min, 0.3, 0.1, cfg, 5, 20, 0.4)
    assert step.d_f > cfg.lookahead_min + 0.1
    assert step.np > 5
    far = adapt_window(path, 1.0, 0.0, cfg.lookahead_min, 0.3, 0.1, cfg, 5, 20, 0.4)
    assert far.d_f == cfg.lookahead_min and far.np == 5
    paper = adapt(path, 2.7, 0.0, cfg.lookahead_min, 0.3, 0.3, 0.1, cfg, 5, 20, 0.4)
    assert paper.d_f == cfg.lookahead_min


def test_window_rule_gives_a_robot_off_its_path_a_longer_horizon() -> None:
    """0.3 m off a straight: eq. 26's d_f = d_on + d_out, so the horizon reaches the path
    and the minimum preview beyond it (the paper's rule keeps Np = Np_min)."""
    path = _corner_path()
    cfg = AdaptationConfig()
    step = adapt_window(path, 1.0, 0.3, cfg.lookahead_min, 0.3, 0.1, cfg, 5, 20, 0.4)
    assert step.d_f == pytest.approx(0.3 + cfg.lookahead_min)
    assert step.np == 15  # 0.45 m at 0.3 m/s and 0.1 s
    assert adapt(path, 1.0, 0.3, cfg.lookahead_min, 0.3, 0.3, 0.1, cfg, 5, 20, 0.4).np == 5
