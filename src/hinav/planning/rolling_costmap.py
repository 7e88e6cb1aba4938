"""A costmap that learns from the scan: nav2's obstacle layer on the prior map (beyond the paper).

The paper plans its global path once on the prior map. A :class:`RollingCostmap` keeps
three ``(H, W)`` ``uint8`` grids on the prior map's cells, as nav2's layered costmap with a
static layer, an obstacle layer and an inflation layer would:

1. the static layer: the prior map's costs (:func:`~hinav.planning.costmap.static_costs`);
2. the obstacle layer's own grid, ``NO_INFORMATION`` (255) until a beam reaches a cell. Each
   update (:meth:`RollingCostmap.update`), for every beam of the scan at once:

   * **clearing**: the cells the beam crosses from the sensor's cell towards its return
     (not the return's own cell), out to ``raytrace_max_range`` and from
     ``raytrace_min_range`` on, become ``FREE_SPACE`` (0). A beam without a return
     (``inf``: nothing within range) clears out to ``raytrace_max_range`` as well
     (nav2's ``inf_is_valid``), and marks nothing;
   * **marking**: then the cell of each return between ``obstacle_min_range`` and
     ``obstacle_max_range`` becomes ``LETHAL_OBSTACLE`` (254). Marking after clearing is
     nav2's order: a cell one beam hits stays marked when another beam passes through it.

   The cells a beam crosses are those its segment passes through (an exact grid
   traversal, where nav2 draws a Bresenham line from cell to cell): at a grazing angle
   along a wall, Bresenham's line from the sensor's cell to the return's cell steps into
   the wall's cells before the return's and clears them, and the wall gets holes the
   planner would go through; the exact traversal clears only cells the beam really
   crossed. No beam is traced farther than a cell past the map's edge. All beams at once
   with numpy, or, with the compiled kernels on, the loop
   :func:`hinav.planning.grid_kernels.trace_rays` (the same cells);
3. the master grid: the static costs combined with the obstacle layer by nav2's default
   ``combination_method`` (maximum): an obstacle-layer cell overrides the static one
   where it is higher or where the static one is unknown, and ``NO_INFORMATION`` in the
   obstacle layer leaves it as it is. So clearing removes obstacles the scan marked (a
   person who walked on) and turns unknown cells free, but never erases a wall of the
   prior map. Then the inflation of :func:`~hinav.planning.costmap.inflate`.

Only a window is re-inflated: the bounding box of the master cells that changed, widened
by the inflation radius (the cells whose cost can change), with the distance transform
run on that box widened once more (every lethal cell within the inflation radius of a
cell in the box). The costs are then exactly those of inflating the whole master grid;
the :attr:`~hinav.planning.costmap.Costmap.distance` of a cell is exact up to the
inflation radius plus a cell, and beyond that at least that large.

A return's point lies on the obstacle's surface, on the boundary of its cell; it is moved
:data:`HIT_NUDGE` further along the beam so that it falls into the obstacle's cell and
not the free one in front of it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from pydantic import Field, model_validator
from scipy.ndimage import distance_transform_edt

from hinav._types import BoolArray, FloatArray, IntArray
from hinav.config import Bool, Config, NonNegFloat, PosFloat
from hinav.core.compiled import load_kernels
from hinav.core.lidar import Scan
from hinav.core.models import Footprint
from hinav.core.world import OccupancyGrid
from hinav.planning.costmap import (
    FREE,
    INSCRIBED,
    LETHAL,
    NO_INFORMATION,
    Costmap,
    InflationConfig,
    UInt8Array,
    inflate,
    inflation_cost,
    static_costs,
)
from hinav.planning.smoothing import grid_crossings

HIT_NUDGE = 1e-3
"""[m] A return's point is moved this far along its beam, into the obstacle's cell."""


class ObstacleLayerConfig(Config):
    """The obstacle layer's parameters (nav2 ``ObstacleLayer`` observation-source names and
    defaults)."""

    marking: Bool = Field(True, description="Mark the cells of the returns lethal [-].")
    clearing: Bool = Field(True, description="Clear the cells the beams cross [-].")
    obstacle_max_range: PosFloat = Field(
        2.5, description="Returns farther from the sensor than this mark nothing [m]."
    )
    obstacle_min_range: NonNegFloat = Field(
        0.0, description="Returns nearer to the sensor than this mark nothing [m]."
    )
    raytrace_max_range: PosFloat = Field(
        3.0, description="Beams clear cells out to this distance from the sensor [m]."
    )
    raytrace_min_range: NonNegFloat = Field(
        0.0, description="Beams clear cells from this distance from the sensor on [m]."
    )
    inf_is_valid: Bool = Field(
        True,
        description="A beam without a return (inf) clears out to raytrace_max_range; if "
        "false it is ignored [-].",
    )

    @model_validator(mode="after")
    def _ranges(self) -> ObstacleLayerConfig:
        if self.obstacle_min_range >= self.obstacle_max_range:
            raise ValueError("obstacle_min_range must be below obstacle_max_range [m]")
        if self.raytrace_min_range >= self.raytrace_max_range:
            raise ValueError("raytrace_min_range must be below raytrace_max_range [m]")
        return self


@dataclass(frozen=True)
class ScanCells:
    """The cells one scan clears and marks (each array ``(N,)``, in-map cells only).

    Attributes:
        clear_rows, clear_cols: Cells crossed by the beams (may repeat).
        mark_rows, mark_cols: Cells of the returns that mark.
    """

    clear_rows: IntArray
    clear_cols: IntArray
    mark_rows: IntArray
    mark_cols: IntArray


def trace_scan(
    scan: Scan,
    resolution: float,
    origin: tuple[float, float],
    shape: tuple[int, int],
    config: ObstacleLayerConfig,
) -> ScanCells:
    """The cells ``scan`` clears and marks on a grid (module docstring, step 2).

    Args:
        scan: The scan; its beams start at ``scan.sensor_pose`` (x [m], y [m], yaw [rad]).
        resolution: Cell size [m].
        origin: World position (x, y) [m] of the lower-left corner of cell (0, 0).
        shape: ``(H, W)`` cells.
        config: Ranges and switches.

    Returns:
        The :class:`ScanCells`; cells outside the grid are left out.
    """
    h, w = shape
    sx, sy, syaw = (float(v) for v in scan.sensor_pose)
    ranges = np.asarray(scan.ranges, dtype=float)
    theta = syaw + np.asarray(scan.angles, dtype=float)
    cos, sin = np.cos(theta), np.sin(theta)
    hit = np.isfinite(ranges) & (ranges < scan.range_max)
    none = np.isposinf(ranges) | (np.isfinite(ranges) & (ranges >= scan.range_max))

    def cell(x: FloatArray, y: FloatArray) -> tuple[IntArray, IntArray]:
        col = np.floor((x - origin[0]) / resolution).astype(np.int64)
        row = np.floor((y - origin[1]) / resolution).astype(np.int64)
        return row, col

    empty = np.zeros(0, dtype=np.int64)
    clear_r, clear_c = empty, empty
    if config.clearing:
        rays = hit | (none & config.inf_is_valid)
        length = np.minimum(np.where(hit, ranges, scan.range_max)[rays], config.raytrace_max_range)
        reach = length + np.where(hit[rays] & (length == ranges[rays]), HIT_NUDGE, 0.0)
        u0, v0 = (sx - origin[0]) / resolution, (sy - origin[1]) / resolution
        if 0.0 <= u0 <= w and 0.0 <= v0 <= h:  # trace no farther than a cell past the map
            edge = _to_edge(u0, v0, cos[rays], sin[rays], w, h) * resolution
            reach = np.minimum(reach, edge + resolution)
        u1 = u0 + reach * cos[rays] / resolution
        v1 = v0 + reach * sin[rays] / resolution
        kernels = load_kernels("hinav.planning.grid_kernels")
        if kernels is not None:
            clear_r, clear_c = kernels.trace_rays(
                u0, v0, u1, v1, reach, h, w, float(config.raytrace_min_range)
            )
        else:
            beam, tm = _pieces(u0, v0, u1, v1)
            rows = np.floor(v0 + tm * (v1[beam] - v0)).astype(np.int64)
            cols = np.floor(u0 + tm * (u1[beam] - u0)).astype(np.int64)
            keep = (rows >= 0) & (rows < h) & (cols >= 0) & (cols < w)
            keep &= tm * reach[beam] >= config.raytrace_min_range
            clear_r, clear_c = rows[keep], cols[keep]
    mark_r, mark_c = empty, empty
    if config.marking:
        marks = hit & (ranges >= config.obstacle_min_range) & (ranges <= config.obstacle_max_range)
        reach = ranges[marks] + HIT_NUDGE
        rows, cols = cell(sx + reach * cos[marks], sy + reach * sin[marks])
        keep = (rows >= 0) & (rows < h) & (cols >= 0) & (cols < w)
        mark_r, mark_c = rows[keep], cols[keep]
    return ScanCells(clear_r, clear_c, mark_r, mark_c)


def _to_edge(u0: float, v0: float, c: FloatArray, s: FloatArray, w: int, h: int) -> FloatArray:
    """Distance [cells] from ``(u0, v0)`` inside ``[0, w] x [0, h]`` (grid units) along
    the directions ``(c, s)`` ``(B,)`` to the box's edge."""
    with np.errstate(divide="ignore", invalid="ignore"):
        tx = np.where(c > 0, (w - u0) / c, np.where(c < 0, -u0 / c, np.inf))
        ty = np.where(s > 0, (h - v0) / s, np.where(s < 0, -v0 / s, np.inf))
    return np.asarray(np.minimum(tx, ty))


def _pieces(u0: float, v0: float, u1: FloatArray, v1: FloatArray) -> tuple[IntArray, FloatArray]:
    """The pieces of the segments ``(u0, v0) -> (u1[i], v1[i])`` (grid units, ``(B,)``)
    between the grid lines they cross, but the last (the end point's cell) and those of no
    length (a touched corner): each piece's segment index and mid parameter ``t`` in (0, 1)."""
    m = len(u1)
    if m == 0:
        return np.zeros(0, dtype=np.int64), np.zeros(0)
    ua, va = np.full(m, u0), np.full(m, v0)
    seg_x, t_x = grid_crossings(ua, np.asarray(u1, dtype=float))
    seg_y, t_y = grid_crossings(va, np.asarray(v1, dtype=float))
    ids = np.arange(m)
    seg = np.concatenate([ids, ids, seg_x, seg_y])
    t = np.concatenate([np.zeros(m), np.ones(m), t_x, t_y])
    order = np.lexsort((t, seg))  # by segment, then along it (ties: start, end, x, y)
    seg, t = seg[order], t[order]
    same = seg[:-1] == seg[1:]
    p_seg, t0, t1 = seg[:-1][same], t[:-1][same], t[1:][same]
    keep = (t1 - t0 > 1e-12) & (t1 < 1.0)
    return p_seg[keep], 0.5 * (t0[keep] + t1[keep])


def combine_max(static: UInt8Array, layer: UInt8Array) -> UInt8Array:
    """nav2's maximum combination of a layer onto the master grid (same shapes)."""
    take = (layer != NO_INFORMATION) & ((static == NO_INFORMATION) | (static < layer))
    return np.asarray(np.where(take, layer, static).astype(np.uint8))


class RollingCostmap:
    """The prior map's static layer, an obstacle layer fed by the scan, and the inflation.

    Args:
        grid: The prior map (nav_msgs conventions).
        footprint: The robot's outline (its inscribed and circumscribed radii).
        inflation: Static and inflation layer parameters; nav2's defaults if ``None``.
        layer: The obstacle layer's parameters; nav2's defaults if ``None``.

    Attributes:
        updates: Scans applied so far.
    """

    def __init__(
        self,
        grid: OccupancyGrid,
        footprint: Footprint,
        inflation: InflationConfig | None = None,
        layer: ObstacleLayerConfig | None = None,
    ) -> None:
        self.inflation = inflation if inflation is not None else InflationConfig()
        self.layer = layer if layer is not None else ObstacleLayerConfig()
        self.resolution = float(grid.resolution)
        self.origin = (float(grid.origin[0]), float(grid.origin[1]))
        base = inflate(grid, footprint, self.inflation)
        self._template = base
        self.static = static_costs(grid, self.inflation)
        self.obstacles = np.full(self.static.shape, NO_INFORMATION, dtype=np.uint8)
        self.master = self.static.copy()
        self.costs = np.array(base.costs, dtype=np.uint8)
        self.distance = np.array(base.distance, dtype=float)
        self._pad = math.ceil(self.inflation.inflation_radius / self.resolution) + 1
        self.updates = 0

    @property
    def shape(self) -> tuple[int, int]:
        """``(H, W)`` cells."""
        return (int(self.static.shape[0]), int(self.static.shape[1]))

    def update(self, scan: Scan) -> int:
        """Clear and mark the cells of ``scan``, then re-inflate where the master changed.

        Returns:
            How many master cells changed.
        """
        self.updates += 1
        cells = trace_scan(scan, self.resolution, self.origin, self.shape, self.layer)
        rows = np.concatenate([cells.clear_rows, cells.mark_rows])
        cols = np.concatenate([cells.clear_cols, cells.mark_cols])
        if not len(rows):
            return 0
        self.obstacles[cells.clear_rows, cells.clear_cols] = FREE
        self.obstacles[cells.mark_rows, cells.mark_cols] = LETHAL
        r0, r1 = int(rows.min()), int(rows.max()) + 1
        c0, c1 = int(cols.min()), int(cols.max()) + 1
        window = (slice(r0, r1), slice(c0, c1))
        merged = combine_max(self.static[window], self.obstacles[window])
        changed = merged != self.master[window]
        count = int(np.count_nonzero(changed))
        if count == 0:
            return 0
        self.master[window] = merged
        cr, cc = np.nonzero(changed)
        self._reinflate(
            r0 + int(cr.min()), r0 + int(cr.max()) + 1, c0 + int(cc.min()), c0 + int(cc.max()) + 1
        )
        return count

    def _reinflate(self, r0: int, r1: int, c0: int, c1: int) -> None:
        """Recompute the inflated costs of the cells within the inflation radius of the
        box ``[r0, r1) x [c0, c1)`` of changed master cells."""
        h, w = self.shape
        p = self._pad
        ir0, ir1, ic0, ic1 = max(r0 - p, 0), min(r1 + p, h), max(c0 - p, 0), min(c1 + p, w)
        or0, or1, oc0, oc1 = max(ir0 - p, 0), min(ir1 + p, h), max(ic0 - p, 0), min(ic1 + p, w)
        outer = self.master[or0:or1, oc0:oc1]
        sources: BoolArray = outer == LETHAL
        if self.inflation.inflate_around_unknown:
            sources |= outer == NO_INFORMATION
        inner = (slice(ir0 - or0, ir1 - or0), slice(ic0 - oc0, ic1 - oc0))
        if sources.any():
            dist = np.asarray(distance_transform_edt(~sources), dtype=float) * self.resolution
            distance = dist[inner]
        else:
            distance = np.full((ir1 - ir0, ic1 - ic0), np.inf)
        t = self._template
        inflated = inflation_cost(
            distance, t.inscribed_radius, t.inflation_radius, t.cost_scaling_factor
        )
        master = outer[inner]
        costs = np.maximum(master, inflated)
        unknown = master == NO_INFORMATION
        cfg = self.inflation
        takes = inflated > FREE if cfg.inflate_unknown else inflated >= INSCRIBED
        costs[unknown] = np.where(takes[unknown], inflated[unknown], NO_INFORMATION)
        self.costs[ir0:ir1, ic0:ic1] = costs
        self.distance[ir0:ir1, ic0:ic1] = distance

    def costmap(self) -> Costmap:
        """A snapshot of the inflated costs as a :class:`~hinav.planning.costmap.Costmap`."""
        t = self._template
        return Costmap(
            costs=self.costs.copy(),
            distance=self.distance.copy(),
            resolution=self.resolution,
            origin=self.origin,
            inscribed_radius=t.inscribed_radius,
            circumscribed_radius=t.circumscribed_radius,
            inflation_radius=t.inflation_radius,
            cost_scaling_factor=t.cost_scaling_factor,
        )

    def cost_at(self, points: FloatArray) -> UInt8Array:
        """Costs ``(...)`` of the cells under points ``(..., 2)`` [m] (outside: unknown)."""
        p = np.asarray(points, dtype=float)
        col = np.floor((p[..., 0] - self.origin[0]) / self.resolution).astype(np.int64)
        row = np.floor((p[..., 1] - self.origin[1]) / self.resolution).astype(np.int64)
        h, w = self.shape
        inside = (row >= 0) & (row < h) & (col >= 0) & (col < w)
        out = np.full(row.shape, NO_INFORMATION, dtype=np.uint8)
        out[inside] = self.costs[row[inside], col[inside]]
        return out


__all__ = [
    "HIT_NUDGE",
    "ObstacleLayerConfig",
    "RollingCostmap",
    "ScanCells",
    "combine_max",
    "trace_scan",
]
