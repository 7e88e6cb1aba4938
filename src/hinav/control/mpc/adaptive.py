"""Curvature-adaptive reference point and horizons (SPEC 3.2-3.3, paper section 3.2.2).

Pure functions, one per formula, plus :func:`adapt`, which chains them for one control
cycle. The PDF's equation labels were lost in extraction; the numbers below follow the
paper's order within SPEC's ranges (3.2: eqs. 24-30, 3.3: eqs. 31-33).

* (24) ``d_on = |P_curr - p_near|``: distance from the robot to its nearest path point.
* (25) ``d_out``: arc length along the path from ``p_near`` to the reference point ``p_r``.
* (26) ``d_f = d_on + d_out``: the forward-looking distance.
* (27) ``d_f(k+1) = d_f(k) + sgn(delta_c - kappa_1) max(delta_c, kappa_1)``.
* (28) ``delta_c = kappa_2 |c_r - c_{r+1}|``.
* (29) ``d_fmin <= d_f <= d_fmax`` and ``sgn(0) = 0``.
* (30) ``p_r`` = the path point whose ``d_out`` best matches ``d_f - d_on`` when
  ``d_f > d_fmin``; ``p_near`` when ``d_f = d_fmin``.
* (31) ``Np~ = d_f / (v_c T)``; (32) ``Np = min(max(Np~, Np_min), Np_max)``;
  (33) ``Nc = ceil(mu Np) >= 1``.

Readings and chosen constants (each a field of :class:`AdaptationConfig`; where a choice
was made between alternatives, it was by the closed-loop tracking error of the adaptive
MPC on a sinusoid and on S-bends, with an exact plant and with an actuation delay):

* ``c_r`` is the path curvature at ``p_r`` (the reference point of the previous cycle,
  re-anchored at this cycle's ``p_near``) and ``c_{r+1}`` the curvature at the **next
  reference stage**, one reference step ``max(v_r, v_floor) T`` further along the path
  (``v_r`` the desired speed at ``p_r``; 0.03 m at cruise). Path vertices would make
  ``delta_c`` depend on how the path happens to be sampled; one reference step makes it
  the change of curvature the reference point sweeps in one control period. A fixed
  step of 0.05 or 0.1 m (``kappa_2`` rescaled to the same gain per metre) was no better,
  so the definition stays the sampling- and tuning-independent one.
* The path is a polyline with a continuous arc length, so eq. 30's best match is exact:
  ``s_r = s_near + clip(d_f - d_on, 0, length - s_near)``. Note that eq. 30 jumps: just
  above ``d_fmin`` the reference point is already ``d_fmin - d_on`` ahead of ``p_near``.
* ``d_fmin = 0.15 m`` and ``d_fmax = 0.6 m``: at ``v_max = 0.3 m/s`` and ``T = 0.1 s``
  these are the path lengths that Np = 5 and Np = 20 cover (Table 1's horizon range).
* ``kappa_1 = 0.02 m``: both the threshold and the decay per cycle, so ``d_f`` returns
  from ``d_fmax`` to ``d_fmin`` in 23 cycles (2.3 s, about 0.7 m at cruise speed).
* ``kappa_2 = 0.4 m^2``: with the path's 0.2 m curvature window, entering a 1 m radius
  arc from a straight gives ``|c_r - c_{r+1}|`` up to 0.27 /m per reference step, so
  ``d_f`` grows by up to 0.11 m per cycle (a 2 m arc: 0.054 m); the threshold needs
  ``|c_r - c_{r+1}| > kappa_1 / kappa_2 = 0.05 /m``, which the sinusoid global path
  (at most 0.034 /m per step) never reaches, so, as Remark 3 wants, ``d_f`` stays at
  ``d_fmin`` on smooth global paths and grows on avoidance paths. Because ``p_r`` moves
  ahead as ``d_f`` grows, it sweeps a single curvature step in one or two cycles, so one
  corner raises ``d_f`` by about 0.1 m; a sequence of them (an S-bend) drives it to
  ``d_fmax``. Of 0.4, 0.5 and 0.7, 0.4 tracked best.
* ``v_c`` is floored at ``v_floor = 0.05 m/s`` (eq. 31 at rest would be infinite; a
  0.1 m/s floor tracked no better).
* Rounding: ``Np = ceil(Np~)`` (with a 1e-9 tolerance, so an exact integer is kept), so
  the horizon covers at least ``d_f``; then clamped to ``[Np_min, Np_max]`` (rounding to
  nearest tracked worse).
* **Horizon rule** (``horizon_rule``). ``paper`` is eqs. 27-28 as above: ``d_f`` grows
  with the curvature change at the reference point only. Two things an engineer expects
  of a horizon rule it misses: a bend anywhere in the window the horizon could cover is
  invisible until the reference point reaches it, and a robot off its path runs the
  shortest horizon (eq. 27 never reads the tracking error). ``window`` (the default,
  :func:`window_lookahead`) keeps eq. 27's shape, grow at once and decay by ``kappa_1`` per
  cycle, towards a target made of eq. 26's own parts: ``d_f* = d_on + d_fmin + kappa_w
  V``, with ``d_on`` the distance back to the path (eq. 24: a robot 0.3 m off needs a
  horizon that reaches the path and then some) and ``V`` the total variation of the path
  curvature over the window ``[s_near, s_near + d_fmax]`` (every change of curvature the
  longest horizon would see, sampled every ``window_step``; :func:`window_variation`).
  With ``kappa_w = 0.5 m^2`` entering a 1.5 m radius arc (``V = 0.67 /m``) asks for a
  0.33 m preview beyond ``d_fmin``, about Np = 16 at cruise speed. The default is
  ``kappa_w = 0``: with the horizon-invariant cost (:mod:`~hinav.control.mpc.terminal`)
  the longer horizons the curvature term asks for (mostly on the DWA's local paths, whose
  curvature varies all along) tracked worse on ``paper-tracking`` (0.1 and 0.5 m^2 tried,
  with the last input held and with its deviation held), while growing the horizon with
  the distance to the path tracked better; so the default horizon follows the tracking
  error, and the curvature term stays a parameter.
* Reset (Algorithm 1, line 9): when the reference switches (its ``version`` or ``kind``
  changes) ``d_f`` restarts from ``lookahead_reset``, default ``d_fmin`` (Remark 3 has
  ``d_f`` grow "progressively" on local paths; resetting to ``d_fmax`` or the midpoint
  tracked no better). ``reset_on: kind`` resets only on a switch between
  global and local paths, for planners that bump the version on every replan.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
from pydantic import Field, model_validator

from hinav._types import FloatArray
from hinav.config import Config, NonNegFloat, PosFloat, tune_range
from hinav.control.mpc.compiled import kernels
from hinav.core.path import Path

_ROUND_TOL = 1e-9  # tolerance of the ceil in eqs. 32-33 [steps]


def sgn(y: float) -> float:
    """The sign function of eq. 29: 1 for ``y > 0``, 0 for ``y = 0``, -1 for ``y < 0``."""
    return float((y > 0) - (y < 0))


def distance_to_path(position: FloatArray, nearest: FloatArray) -> float:
    """``d_on = |P_curr - p_near|`` [m] (eq. 24).

    Args:
        position: ``(2,)`` or ``(3,)`` robot position (a pose's yaw is ignored) [m].
        nearest: ``(2,)`` nearest path point ``p_near`` [m].
    """
    p = np.asarray(position, dtype=float)[:2]
    return float(np.linalg.norm(p - np.asarray(nearest, dtype=float)[:2]))


def distance_along_path(s_near: float, s_ref: float) -> float:
    """``d_out`` [m]: the arc length from ``p_near`` to ``p_r`` (eq. 25), at least 0."""
    return max(0.0, float(s_ref) - float(s_near))


def lookahead_distance(d_on: float, d_out: float) -> float:
    """``d_f = d_on + d_out`` [m] (eq. 26)."""
    return float(d_on) + float(d_out)


def curvature_variation(c_ref: float, c_next: float, kappa2: float) -> float:
    """``delta_c = kappa_2 |c_r - c_{r+1}|`` [m] (eq. 28).

    Args:
        c_ref: Curvature at the reference point [1/m].
        c_next: Curvature at the next reference stage [1/m].
        kappa2: Gain [m^2].
    """
    return float(kappa2) * abs(float(c_ref) - float(c_next))


def update_lookahead(
    d_f: float, delta_c: float, kappa1: float, d_fmin: float, d_fmax: float
) -> float:
    """One step of the forward-looking distance (eqs. 27 and 29).

    ``d_f + sgn(delta_c - kappa_1) max(delta_c, kappa_1)``, clamped to ``[d_fmin, d_fmax]``:
    it grows by ``delta_c`` while the curvature changes faster than the threshold
    ``kappa_1``, shrinks by ``kappa_1`` otherwise and stays put at exactly the threshold.

    Args:
        d_f: ``d_f(k)`` [m].
        delta_c: Curvature variation of eq. 28 [m].
        kappa1: Threshold and decay step [m].
        d_fmin: Lower clamp [m].
        d_fmax: Upper clamp [m].

    Returns:
        ``d_f(k+1)`` [m].
    """
    d = float(d_f) + sgn(float(delta_c) - float(kappa1)) * max(float(delta_c), float(kappa1))
    return float(min(max(d, d_fmin), d_fmax))


def reference_arclength(
    s_near: float, d_on: float, d_f: float, d_fmin: float, path_length: float
) -> float:
    """Arc length ``s_r`` [m] of the reference point ``p_r`` (eq. 30).

    ``p_near`` when ``d_f <= d_fmin``; otherwise the point whose distance along the path
    from ``p_near`` best matches ``d_f - d_on`` (exact on a polyline with continuous arc
    length), not beyond the path's end.

    Args:
        s_near: Arc length of ``p_near`` [m].
        d_on: Distance of the robot from the path [m] (eq. 24).
        d_f: Forward-looking distance [m].
        d_fmin: Its minimum [m].
        path_length: Length of the path [m].
    """
    if d_f <= d_fmin:
        return float(s_near)
    return float(s_near + min(max(d_f - d_on, 0.0), max(path_length - s_near, 0.0)))


def prediction_horizon(
    d_f: float,
    speed: float,
    period: float,
    np_min: int,
    np_max: int,
    speed_floor: float,
    rounding: Literal["ceil", "round"] = "ceil",
) -> int:
    """``Np`` from the forward-looking distance (eqs. 31-32).

    ``Np~ = d_f / (max(|v_c|, v_floor) T)``, rounded up (``"ceil"``, the horizon covers at
    least ``d_f``) or to the nearest integer (``"round"``, half up), then clamped.

    Args:
        d_f: Forward-looking distance [m].
        speed: Current speed ``v_c`` [m/s].
        period: Sampling period T [s].
        np_min: Shortest horizon [steps].
        np_max: Longest horizon [steps].
        speed_floor: ``v_floor`` [m/s], > 0.
        rounding: ``"ceil"`` or ``"round"``.

    Returns:
        Np in ``[np_min, np_max]``.
    """
    v = max(abs(float(speed)), float(speed_floor))
    raw = float(d_f) / (v * float(period))
    n = math.ceil(raw - _ROUND_TOL) if rounding == "ceil" else math.floor(raw + 0.5)
    return int(min(max(n, np_min), np_max))


def control_horizon(np_: int, mu: float) -> int:
    """``Nc = ceil(mu Np)``, at least 1 and at most Np (eq. 33)."""
    return int(min(max(math.ceil(mu * np_ - _ROUND_TOL), 1), np_))


class AdaptationConfig(Config):
    """Parameters of the curvature-adaptive reference point and horizons."""

    kappa1: PosFloat = Field(
        0.02,
        description="kappa_1: threshold and decay step of d_f [m].",
        json_schema_extra=tune_range(0.002, 0.2, log=True),
    )
    kappa2: PosFloat = Field(
        0.4,
        description="kappa_2: gain on the curvature change [m^2].",
        json_schema_extra=tune_range(0.04, 4.0, log=True),
    )
    lookahead_min: PosFloat = Field(
        0.15,
        description="d_fmin: minimum look-ahead [m].",
        json_schema_extra=tune_range(0.05, 0.4),
    )
    lookahead_max: PosFloat = Field(
        0.6, description="d_fmax: maximum look-ahead [m].", json_schema_extra=tune_range(0.4, 1.5)
    )
    lookahead_reset: PosFloat | None = Field(
        None, description="d_f after a reference switch [m]; None: lookahead_min."
    )
    speed_floor: PosFloat = Field(0.05, description="v_floor of eq. 31 [m/s].")
    rounding: Literal["ceil", "round"] = Field(
        "ceil", description="Rounding of Np~ to an integer horizon [-]."
    )
    reference_point: Literal["preview", "horizon_end", "speed"] = Field(
        "speed", description="How p_r enters the MPC reference (see tracker module) [-]."
    )
    horizon_rule: Literal["window", "paper"] = Field(
        "paper",
        description="How d_f is updated: window (curvature variation over the whole window "
        "and the distance to the path) or paper (eqs. 27-28 at the reference point) [-].",
    )
    window_gain: NonNegFloat = Field(
        0.0,
        description="kappa_w: look-ahead per unit curvature variation in the window (0: the "
        "horizon follows the distance to the path only) [m^2].",
    )
    window_step: PosFloat = Field(
        0.05, description="Sampling of the path curvature over the window [m]."
    )
    reset_on: Literal["version", "kind"] = Field(
        "version",
        description="Reset d_f when the reference version or kind changes (version) or only "
        "when it switches between global and local (kind) [-].",
    )

    @model_validator(mode="after")
    def _check_range(self) -> AdaptationConfig:
        if self.lookahead_max < self.lookahead_min:
            raise ValueError("lookahead_max must be >= lookahead_min")
        reset = self.lookahead_reset
        if reset is not None and not self.lookahead_min <= reset <= self.lookahead_max:
            raise ValueError("lookahead_reset must be within [lookahead_min, lookahead_max]")
        return self

    @property
    def reset_value(self) -> float:
        """``d_f`` after a reset [m]."""
        return float(self.lookahead_min if self.lookahead_reset is None else self.lookahead_reset)


@dataclass(frozen=True)
class AdaptiveStep:
    """One cycle of the adaptation (the values are logged by the tracker).

    Attributes:
        d_f: ``d_f(k+1)`` [m].
        d_on: Distance to the path [m] (eq. 24).
        d_out: Arc length from ``p_near`` to ``p_r`` [m] (eq. 25).
        s_near: Arc length of ``p_near`` [m].
        s_ref: Arc length of ``p_r`` [m].
        c_ref: Curvature at the previous reference point [1/m].
        c_next: Curvature one reference step further [1/m].
        delta_c: Curvature variation (eq. 28) [m].
        np: Prediction horizon (eq. 32) [steps].
        nc: Control horizon (eq. 33) [steps].
    """

    d_f: float
    d_on: float
    d_out: float
    s_near: float
    s_ref: float
    c_ref: float
    c_next: float
    delta_c: float
    np: int
    nc: int


def window_variation(curvatures: FloatArray) -> float:
    """``V`` [1/m]: total variation ``sum |c_{j+1} - c_j|`` of curvatures sampled along the
    window (``(n,)`` [1/m])."""
    c = np.asarray(curvatures, dtype=float)
    return float(np.sum(np.abs(np.diff(c)))) if c.size > 1 else 0.0


def window_lookahead(
    d_f: float,
    d_on: float,
    variation: float,
    kappa_w: float,
    kappa1: float,
    d_fmin: float,
    d_fmax: float,
) -> float:
    """One step of ``d_f`` under the window rule (module docstring; eq. 27's shape).

    ``d_f(k+1) = clip(max(d_f*, d_f(k) - kappa_1), d_fmin, d_fmax)`` with the target
    ``d_f* = d_on + d_fmin + kappa_w V`` (eq. 26: distance to the path plus the preview).

    Args:
        d_f: ``d_f(k)`` [m].
        d_on: Distance from the robot to the path [m] (eq. 24).
        variation: Curvature variation ``V`` over the window [1/m].
        kappa_w: Gain [m^2].
        kappa1: Decay per cycle [m].
        d_fmin: Lower clamp [m].
        d_fmax: Upper clamp [m].

    Returns:
        ``d_f(k+1)`` [m].
    """
    target = float(d_on) + float(d_fmin) + float(kappa_w) * float(variation)
    d = max(target, float(d_f) - float(kappa1))
    return float(min(max(d, d_fmin), d_fmax))


def _curvatures(path: Path, s: FloatArray) -> FloatArray:
    """Path curvature [1/m] at arc lengths ``s`` [m] (the compiled twin when loaded)."""
    k = kernels()
    if k is None:
        return np.asarray(path.curvature_at(s), dtype=float)
    segments, _, h = path.kernel_args()
    return np.asarray(k.curvature(*segments, h, s), dtype=float)


def adapt_window(
    path: Path,
    s_near: float,
    d_on: float,
    d_f: float,
    speed: float,
    period: float,
    config: AdaptationConfig,
    np_min: int,
    np_max: int,
    mu: float,
) -> AdaptiveStep:
    """One control cycle with the window rule (``horizon_rule: window``), then eqs. 30-33.

    Args:
        path: The reference path.
        s_near: Arc length of ``p_near`` [m].
        d_on: Distance from the robot to ``p_near`` [m] (eq. 24).
        d_f: ``d_f(k)`` [m].
        speed: Current speed ``v_c`` [m/s].
        period: T [s].
        config: Constants of the adaptation.
        np_min: Shortest prediction horizon [steps].
        np_max: Longest prediction horizon [steps].
        mu: Horizon ratio of eq. 33.

    Returns:
        The new look-ahead, reference point and horizons; ``c_ref`` and ``c_next`` are the
        curvatures at the window's ends and ``delta_c`` is ``kappa_w V`` [m].
    """
    d_min, d_max = config.lookahead_min, config.lookahead_max
    end = min(float(s_near) + d_max, path.length)
    n = max(math.ceil((end - s_near) / config.window_step - _ROUND_TOL), 1)
    c = _curvatures(path, np.linspace(float(s_near), end, n + 1))
    variation = window_variation(c)
    d_new = window_lookahead(d_f, d_on, variation, config.window_gain, config.kappa1, d_min, d_max)
    curvature = (float(c[0]), float(c[-1]), config.window_gain * variation)
    return _step(path, s_near, d_on, d_new, speed, period, config, (np_min, np_max, mu), curvature)


def adapt(
    path: Path,
    s_near: float,
    d_on: float,
    d_f: float,
    speed: float,
    ref_speed: float,
    period: float,
    config: AdaptationConfig,
    np_min: int,
    np_max: int,
    mu: float,
) -> AdaptiveStep:
    """One control cycle of eqs. 24-33 (Algorithm 1, lines 14-16).

    The curvature variation is read at the reference point that ``d_f(k)`` selects from
    this cycle's nearest point; ``d_f`` is updated; the new reference point and the
    horizons follow from ``d_f(k+1)``.

    Args:
        path: The reference path.
        s_near: Arc length of the nearest point ``p_near`` [m].
        d_on: Distance from the robot to ``p_near`` [m] (eq. 24).
        d_f: ``d_f(k)`` [m].
        speed: Current speed ``v_c`` [m/s].
        ref_speed: Desired speed at the reference point [m/s] (sets the reference step).
        period: T [s].
        config: Constants of the adaptation.
        np_min: Shortest prediction horizon [steps].
        np_max: Longest prediction horizon [steps].
        mu: Horizon ratio of eq. 33.

    Returns:
        The new look-ahead, reference point and horizons.
    """
    d_min, d_max = config.lookahead_min, config.lookahead_max
    s_prev = reference_arclength(s_near, d_on, d_f, d_min, path.length)
    step = max(float(ref_speed), config.speed_floor) * period
    s_pair = np.array([s_prev, min(s_prev + step, path.length)])
    c = _curvatures(path, s_pair)
    c_ref, c_next = float(c[0]), float(c[1])
    delta_c = curvature_variation(c_ref, c_next, config.kappa2)
    d_new = update_lookahead(d_f, delta_c, config.kappa1, d_min, d_max)
    curvature = (c_ref, c_next, delta_c)
    return _step(path, s_near, d_on, d_new, speed, period, config, (np_min, np_max, mu), curvature)


def _step(
    path: Path,
    s_near: float,
    d_on: float,
    d_new: float,
    speed: float,
    period: float,
    config: AdaptationConfig,
    horizons: tuple[int, int, float],
    curvature: tuple[float, float, float],
) -> AdaptiveStep:
    """Eqs. 30-33 from the new look-ahead ``d_new`` [m], whichever rule updated it: the
    reference point and the horizons (``horizons``: ``np_min``, ``np_max`` [steps] and
    ``mu``), with the rule's ``curvature`` reading (``c_ref``, ``c_next`` [1/m] and
    ``delta_c``) recorded. Other arguments as :func:`adapt`."""
    np_min, np_max, mu = horizons
    c_ref, c_next, delta_c = curvature
    s_ref = reference_arclength(s_near, d_on, d_new, config.lookahead_min, path.length)
    np_ = prediction_horizon(
        d_new, speed, period, np_min, np_max, config.speed_floor, config.rounding
    )
    return AdaptiveStep(
        d_f=d_new,
        d_on=float(d_on),
        d_out=distance_along_path(s_near, s_ref),
        s_near=float(s_near),
        s_ref=s_ref,
        c_ref=c_ref,
        c_next=c_next,
        delta_c=delta_c,
        np=np_,
        nc=control_horizon(np_, mu),
    )
