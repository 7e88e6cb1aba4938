"""The fast curvature stencil agrees bit for bit with the straightforward numpy one."""

from __future__ import annotations

import numpy as np
import pytest

from hinav._types import FloatArray
from hinav.core.path import Path


def _points_at(path: Path, s: FloatArray) -> FloatArray:
    i = np.clip(np.searchsorted(path.s, s, side="right") - 1, 0, len(path.points) - 2)
    seg = np.diff(path.points, axis=0)
    seg_len = np.linalg.norm(seg, axis=1)
    t = (s - path.s[i]) / np.maximum(seg_len[i], 1e-12)
    return np.asarray(path.points[i] + t[:, None] * seg[i])


def _reference_curvature(path: Path, s: FloatArray) -> FloatArray:
    """The stencil as first written: clip, three point look-ups, numpy norms."""
    s = np.clip(np.asarray(s, dtype=float), 0.0, path.length)
    h = min(0.5 * path.curvature_window, path.length / 3.0)
    centre = np.clip(s, h, path.length - h).reshape(-1)
    pa, pm, pb = (_points_at(path, centre + d) for d in (-h, 0.0, h))
    a, b, c = pm - pa, pb - pm, pb - pa
    cross = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
    denom = np.linalg.norm(a, axis=1) * np.linalg.norm(b, axis=1) * np.linalg.norm(c, axis=1)
    k = np.where(denom > 1e-12, 2.0 * cross / np.maximum(denom, 1e-12), 0.0)
    return np.asarray(k.reshape(s.shape))


@pytest.mark.parametrize("seed", range(6))
def test_curvature_matches_the_reference_exactly(seed: int) -> None:
    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 60))
    pts = np.cumsum(rng.normal(0.0, rng.uniform(0.01, 0.5), (n, 2)), axis=0)
    path = Path(pts, curvature_window=float(rng.uniform(0.05, 0.5)))
    s = rng.uniform(-0.5, path.length + 0.5, int(rng.integers(1, 200)))
    s[: len(s) // 4] = rng.choice(path.s, len(s) // 4)  # exactly at vertices too
    np.testing.assert_array_equal(path.curvature_at(s), _reference_curvature(path, s))
    s2 = s[: (len(s) // 2) * 2].reshape(-1, 2)  # any shape
    np.testing.assert_array_equal(path.curvature_at(s2), _reference_curvature(path, s2))
    np.testing.assert_array_equal(
        path.curvature_at(float(s[0])), _reference_curvature(path, np.asarray(s[0]))
    )
    np.testing.assert_array_equal(path.vertex_curvature, _reference_curvature(path, path.s))


def test_curvature_of_a_circle() -> None:
    a = np.linspace(0.0, np.pi, 400)
    path = Path(2.0 * np.column_stack([np.cos(a), np.sin(a)]))
    np.testing.assert_allclose(path.curvature_at(np.linspace(0.3, 2.8, 9)), 0.5, rtol=1e-2)


def test_points_and_headings_at_equal_point_at_and_heading_at() -> None:
    rng = np.random.default_rng(5)
    for _ in range(50):
        path = Path(np.cumsum(rng.normal(0.0, 0.3, (int(rng.integers(2, 40)), 2)), axis=0))
        s = rng.uniform(-0.5, path.length + 0.5, int(rng.integers(1, 70)))
        p, h = path.points_and_headings_at(s)
        assert np.array_equal(p, path.point_at(s))
        assert np.array_equal(h, path.heading_at(s))
