"""ROS map_server maps (a YAML file plus an image) read and written with nav2's semantics.

The conversion follows ``nav2_map_server``'s ``map_io`` (``loadMapYaml``, ``loadMapFromFile``
and ``saveMapToFile``) as it is in the Humble and Jazzy releases:

* a pixel's *shade* is the mean of its R, G, B channels over ``maxval`` (``value / 255``
  for 8-bit grey images); its occupancy is ``occ = 1 - shade``, or ``occ = shade`` with
  ``negate``;
* ``trinary`` (the default): ``occupied_thresh < occ`` -> 100, ``occ < free_thresh`` -> 0,
  anything else -> -1. Both comparisons are strict, so a pixel exactly on a threshold is
  unknown. An alpha channel (PNG only) is averaged in as a fourth channel;
* ``scale``: any transparency -> -1, then the same two strict comparisons, and in between
  ``rint((occ - free_thresh) / (occupied_thresh - free_thresh) * 100)`` (round half to
  even, as ``std::rint``), which lies in 0..100;
* ``raw``: the pixel value, scaled to 0..255 for images whose ``maxval`` is not 255, kept
  unchanged; ``negate`` and the thresholds play no part. This follows hinav's
  :class:`~hinav.core.world.OccupancyGrid` contract; nav2 itself turns raw values above
  100 into -1 because its message is ``int8``, so :func:`load_map` warns when there are
  any;
* the first image row is the *top* of the map (maximum y), so rows are flipped to make
  row 0 of the grid the lowest y.

Newer nav2 (Kilted and Rolling, since PR #5071 moved ``map_io`` to Eigen) differs in
details that this module does not follow: it converts the image to 8-bit grey with
GraphicsMagick (weighted, not a plain channel mean), compares with ``>=``/``<=`` in float32
and marks transparent pixels unknown in trinary mode as well. For the usual 8-bit grey
maps the only difference is a pixel whose occupancy is on a threshold (within float32
rounding).

Two things often go wrong with real maps, so :func:`load_map` warns about them. The gray
205 that map_saver writes for unknown cells has ``occ = 1 - 205/255 = 0.19608``, so any
``free_thresh`` above that (nav2's own ``depot.yaml`` has 0.25) loads unknown space as
free, and ``scale`` mode loads it as free too because only transparency is unknown there.
A nonzero origin yaw is kept in :attr:`MapFile.origin_yaw` but not applied, as nav2's
costmaps ignore it.

PGM images (binary ``P5`` with 8- or 16-bit samples, ASCII ``P2``) are read with numpy
alone. Other formats (PNG, BMP, ...) are read with Pillow when it can be imported.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Final, Literal

import numpy as np
import yaml

from hinav.core.world import OccupancyGrid
from hinav.errors import InputError
from hinav.io.images import _Raster, _read_image, _write_pgm
from hinav.io.yamlio import excerpt, load_yaml

MapMode = Literal["trinary", "scale", "raw"]

MAP_MODES: Final = ("trinary", "scale", "raw")
DEFAULT_OCCUPIED_THRESH: Final = 0.65
"""map_server's default occupied threshold (occupancy probability, 0..1)."""
DEFAULT_FREE_THRESH: Final = 0.196
"""map_server's default free threshold; it keeps the 205 gray (occ 0.19608) unknown."""

# map_saver's trinary pixel values.
PIXEL_OCCUPIED: Final = 0
PIXEL_FREE: Final = 254
PIXEL_UNKNOWN: Final = 205

_KNOWN_KEYS: Final = frozenset(
    {"image", "resolution", "origin", "negate", "occupied_thresh", "free_thresh", "mode"}
)
# Optional here but read without a default by nav2's loadMapYaml, which fails without them.
_NAV2_REQUIRED: Final = (
    ("negate", 0),
    ("occupied_thresh", DEFAULT_OCCUPIED_THRESH),
    ("free_thresh", DEFAULT_FREE_THRESH),
)
MIN_RESOLUTION: Final = 1e-4
"""[m/cell] Finest map resolution accepted (0.1 mm)."""
MAX_RESOLUTION: Final = 100.0
"""[m/cell] Coarsest map resolution accepted."""
MAX_ORIGIN: Final = 1e6
"""[m] Largest |x|, |y| of a map's origin."""
_UNKNOWN_OCC: Final = 1.0 - PIXEL_UNKNOWN / 255.0


@dataclass(frozen=True)
class MapFile:
    """A map loaded from a map_server YAML file.

    Attributes:
        grid: The occupancy grid; row 0 is the lowest y. Values are 0..100 and -1 in the
            ``trinary`` and ``scale`` modes, the pixel values 0..255 in ``raw`` mode.
        yaml_path: The YAML file, as given.
        image_path: The image file: the YAML's ``image`` joined to the YAML's folder unless
            it is absolute.
        mode: ``trinary``, ``scale`` or ``raw`` (lower case).
        origin_yaw: The origin's yaw [rad]; stored but not applied to :attr:`grid`.
        warnings: Everything questionable found while loading, one line each.
        negate: Whether the ``negate`` flag was set.
        occupied_thresh: The occupied threshold used (occupancy probability, 0..1).
        free_thresh: The free threshold used (occupancy probability, 0..1).
    """

    grid: OccupancyGrid
    yaml_path: Path
    image_path: Path
    mode: str
    origin_yaw: float
    warnings: tuple[str, ...]
    negate: bool
    occupied_thresh: float
    free_thresh: float


# --- YAML ---------------------------------------------------------------------------------


def _describe(value: object) -> str:
    return f"{type(value).__name__} {excerpt(value)}"


def _number(value: object, *, source: Path, field: str) -> float:
    """A finite float from a YAML scalar; booleans and strings are wrong types."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise InputError(f"must be a number, got {_describe(value)}", source=source, field=field)
    number = float(value)
    if not math.isfinite(number):
        raise InputError(f"must be finite, got {value!r}", source=source, field=field)
    return number


def _threshold(doc: Mapping[str, Any], key: str, default: float, source: Path) -> float:
    value = _number(doc.get(key, default), source=source, field=key)
    if not 0.0 <= value <= 1.0:
        raise InputError(f"must be in [0, 1], got {value!r}", source=source, field=key)
    return value


def _negate(doc: Mapping[str, Any], source: Path) -> bool:
    # nav2 reads negate as an int, falling back to a bool; only 0 and 1 are meaningful.
    value = doc.get("negate", 0)
    if isinstance(value, bool):
        return value
    if isinstance(value, int) and value in (0, 1):
        return bool(value)
    raise InputError(
        f"must be 0, 1, true or false, got {_describe(value)}", source=source, field="negate"
    )


def _mode(doc: Mapping[str, Any], source: Path | None) -> MapMode:
    value = doc.get("mode", "trinary")
    # nav2's map_mode_from_string lower-cases the name first.
    if isinstance(value, str):
        for mode in MAP_MODES:
            if value.lower() == mode:
                return mode
    raise InputError(
        f"must be one of {', '.join(MAP_MODES)}, got {_describe(value)}",
        source=source,
        field="mode",
    )


def _origin(doc: Mapping[str, Any], source: Path) -> tuple[float, float, float]:
    value = doc["origin"]
    if not isinstance(value, list | tuple) or len(value) != 3:
        raise InputError(
            f"must be a list [x, y, yaw] of 3 numbers, got {_describe(value)}",
            source=source,
            field="origin",
        )
    x, y, yaw = (_number(v, source=source, field="origin") for v in value)
    if max(abs(x), abs(y)) > MAX_ORIGIN:
        raise InputError(
            f"x and y must be within +-{MAX_ORIGIN:g} [m], got [{x!r}, {y!r}]",
            source=source,
            field="origin",
        )
    return x, y, yaw


def _read_yaml(yaml_path: Path) -> dict[str, Any]:
    try:
        text = yaml_path.read_text(encoding="utf-8")
    except OSError as exc:
        raise InputError(
            f"cannot read the map YAML: {exc.strerror or exc}", source=yaml_path
        ) from None
    except UnicodeDecodeError:
        raise InputError("the map YAML is not UTF-8 text", source=yaml_path) from None
    try:
        doc = load_yaml(text)
    except yaml.YAMLError as exc:
        reason = " ".join(str(exc).split())
        raise InputError(f"invalid YAML: {reason}", source=yaml_path) from None
    if not isinstance(doc, dict):
        raise InputError(f"must be a mapping of keys, got {_describe(doc)}", source=yaml_path)
    return doc


# --- pixels to cells ----------------------------------------------------------------------


def _cells_from_raster(
    raster: _Raster, mode: MapMode, negate: bool, occupied_thresh: float, free_thresh: float
) -> np.ndarray:
    """``(H, W)`` int16 cell values in image row order (first row = top)."""
    maxval = float(raster.maxval)
    if mode == "raw":
        # std::round(shade * 255): the pixel value itself for 8-bit images.
        return np.floor(raster.color * (255.0 / maxval) + 0.5).astype(np.int16)
    if mode == "trinary" and raster.alpha is not None:
        # nav2 averages the opacity in as a fourth channel in trinary mode.
        shade = (3.0 * raster.color + raster.alpha) / 4.0 / maxval
    else:
        shade = raster.color / maxval
    occ = shade if negate else 1.0 - shade
    cells = np.full(occ.shape, -1, dtype=np.int16)
    if mode == "scale":
        between = (occ >= free_thresh) & (occ <= occupied_thresh)
        if np.any(between):
            ratio = (occ[between] - free_thresh) / (occupied_thresh - free_thresh) * 100.0
            cells[between] = np.rint(ratio).astype(np.int16)
    cells[occupied_thresh < occ] = 100
    cells[occ < free_thresh] = 0
    if mode == "scale" and raster.alpha is not None:
        cells[raster.alpha < maxval] = -1
    return cells


def _floor5(x: float) -> float:
    return math.floor(x * 1e5) / 1e5


def _ceil5(x: float) -> float:
    return math.ceil(x * 1e5) / 1e5


def _unknown_gray_warning(
    raster: _Raster,
    cells: np.ndarray,
    mode: MapMode,
    negate: bool,
    occupied_thresh: float,
    free_thresh: float,
) -> str | None:
    """A warning if map_saver's unknown gray (205) does not load as unknown, else ``None``."""
    if mode == "raw" or raster.maxval != 255:
        return None
    gray = raster.color == PIXEL_UNKNOWN
    if not np.any(gray):
        return None
    loaded = cells[gray]
    wrong = loaded != -1
    if not np.any(wrong):
        return None
    values, counts = np.unique(loaded[wrong], return_counts=True)
    names = {0: "free (0)", 100: "occupied (100)"}
    labels = [names.get(int(v), str(int(v))) for v in values]
    outcome = (
        labels[0]
        if len(labels) == 1
        else ", ".join(f"{label} x{int(n)}" for label, n in zip(labels, counts, strict=True))
    )
    occ = PIXEL_UNKNOWN / 255.0 if negate else _UNKNOWN_OCC
    if mode == "scale":
        hint = "scale mode marks only transparent pixels unknown; use mode: trinary"
    elif occ < free_thresh:
        hint = (
            f"their occupancy {occ:.5f} is below free_thresh={free_thresh:g}; "
            f"set free_thresh to at most {_floor5(occ):.5f} to keep them unknown"
        )
    else:
        hint = (
            f"their occupancy {occ:.5f} is above occupied_thresh={occupied_thresh:g}; "
            f"set occupied_thresh to at least {_ceil5(occ):.5f}"
            + (" or negate: 0" if negate else "")
            + " to keep them unknown"
        )
    return (
        f"{int(wrong.sum())} pixel(s) of value 205 (map_saver's unknown gray) load as "
        f"{outcome} instead of unknown (-1) in {mode} mode with negate={int(negate)}, "
        f"free_thresh={free_thresh:g}, occupied_thresh={occupied_thresh:g}: {hint}"
    )


# --- public API ---------------------------------------------------------------------------


def load_map(yaml_path: str | Path, *, warn: Callable[[str], None] | None = None) -> MapFile:
    """Load a map_server map (YAML + image) as nav2's ``map_io`` does.

    YAML keys: ``image`` (required; relative to the YAML's folder unless absolute),
    ``resolution`` (required, :data:`MIN_RESOLUTION` to :data:`MAX_RESOLUTION` [m/cell]),
    ``origin`` (required, ``[x, y, yaw]``: [m, m, rad], within :data:`MAX_ORIGIN`; the
    lower-left corner of the lower-left cell), ``negate`` (0/1 or a bool, default 0),
    ``occupied_thresh`` (default 0.65), ``free_thresh`` (default 0.196), ``mode`` (``trinary``
    default, ``scale``, ``raw``; any case). The pixel rules are in the module
    docstring.

    Unknown keys are ignored, as nav2 does, with a warning naming them. Defaulted
    ``negate``/``occupied_thresh``/``free_thresh`` also get a warning, since nav2 requires
    them.

    Args:
        yaml_path: The map's YAML file.
        warn: Called with each warning, in order; they are also in :attr:`MapFile.warnings`.

    Returns:
        The map.

    Raises:
        InputError: A missing required key, a wrong type, a non-finite number, a threshold
            outside [0, 1], ``free_thresh > occupied_thresh`` (or equal thresholds in scale
            mode), an unknown mode (source: the YAML, field: the key); a missing, unreadable,
            malformed or unsupported image (source: the image file, field: ``image``).
    """
    yaml_path = Path(yaml_path)
    doc = _read_yaml(yaml_path)
    warnings: list[str] = []

    unknown = sorted(str(k) for k in doc if k not in _KNOWN_KEYS)
    if unknown:
        warnings.append(f"unknown key(s) ignored, as nav2 does: {', '.join(unknown)}")
    for key in ("image", "resolution", "origin"):
        if key not in doc:
            raise InputError("required key is missing", source=yaml_path, field=key)
    defaulted = [f"{key}: {value}" for key, value in _NAV2_REQUIRED if key not in doc]
    if defaulted:
        warnings.append(
            f"missing key(s) that nav2's map_server requires, defaulted to {', '.join(defaulted)}"
        )

    image = doc["image"]
    if not isinstance(image, str) or not image:
        raise InputError(
            f"must be a non-empty file name, got {_describe(image)}",
            source=yaml_path,
            field="image",
        )
    resolution = _number(doc["resolution"], source=yaml_path, field="resolution")
    if not MIN_RESOLUTION <= resolution <= MAX_RESOLUTION:
        raise InputError(
            f"must be between {MIN_RESOLUTION:g} and {MAX_RESOLUTION:g} [m/cell], "
            f"got {resolution!r}",
            source=yaml_path,
            field="resolution",
        )
    x, y, yaw = _origin(doc, yaml_path)
    negate = _negate(doc, yaml_path)
    occupied_thresh = _threshold(doc, "occupied_thresh", DEFAULT_OCCUPIED_THRESH, yaml_path)
    free_thresh = _threshold(doc, "free_thresh", DEFAULT_FREE_THRESH, yaml_path)
    mode = _mode(doc, yaml_path)
    if free_thresh > occupied_thresh:
        raise InputError(
            f"must not exceed occupied_thresh={occupied_thresh!r}, got {free_thresh!r}",
            source=yaml_path,
            field="free_thresh",
        )
    if mode == "scale" and free_thresh == occupied_thresh:
        # The scale formula divides by occupied_thresh - free_thresh.
        raise InputError(
            f"must be below occupied_thresh={occupied_thresh!r} in scale mode",
            source=yaml_path,
            field="free_thresh",
        )

    image_path = Path(image)
    if not image_path.is_absolute():
        image_path = yaml_path.parent / image_path
    if not image_path.is_file():
        what = "is not a file" if image_path.exists() else "not found"
        raise InputError(
            f"image file {what} (named by {yaml_path})", source=image_path, field="image"
        )
    raster = _read_image(image_path)
    cells = _cells_from_raster(raster, mode, negate, occupied_thresh, free_thresh)

    gray_warning = _unknown_gray_warning(raster, cells, mode, negate, occupied_thresh, free_thresh)
    if gray_warning is not None:
        warnings.append(gray_warning)
    if mode == "raw":
        above = int(np.count_nonzero(cells > 100))
        if above:
            warnings.append(
                f"{above} raw pixel(s) are above 100: nav2 loads them as unknown (-1), hinav "
                "keeps the value, so OccupancyGrid.occupied counts them as obstacles"
            )
    if yaw != 0.0:
        warnings.append(
            f"origin yaw {yaw!r} rad is ignored, as nav2's costmaps do: the grid is "
            f"axis-aligned with its lower-left corner at ({x!r}, {y!r})"
        )

    grid = OccupancyGrid(
        data=np.ascontiguousarray(cells[::-1]), resolution=resolution, origin=(x, y)
    )
    if warn is not None:
        for message in warnings:
            warn(message)
    return MapFile(
        grid=grid,
        yaml_path=yaml_path,
        image_path=image_path,
        mode=mode,
        origin_yaw=yaw,
        warnings=tuple(warnings),
        negate=negate,
        occupied_thresh=occupied_thresh,
        free_thresh=free_thresh,
    )


def _pixels_from_grid(data: np.ndarray, mode: MapMode, occupied: float, free: float) -> np.ndarray:
    """``(H, W)`` uint8 pixels (first row = top) for grid ``data`` (row 0 = lowest y)."""
    cells = np.asarray(data)[::-1].astype(np.int64)
    if mode == "trinary":
        # map_saver compares integer cell values with the thresholds in percent.
        free_percent = int(np.rint(free * 100.0))
        occupied_percent = int(np.rint(occupied * 100.0))
        known = (cells >= 0) & (cells <= 100)
        pixels = np.full(cells.shape, PIXEL_UNKNOWN, dtype=np.uint8)
        pixels[known & (cells >= occupied_percent)] = PIXEL_OCCUPIED
        pixels[known & (cells <= free_percent)] = PIXEL_FREE
        return pixels
    if mode == "scale":
        # ColorGray((100 - cell) / 100) at 8 bits.
        return np.asarray(np.floor((100 - cells) * 2.55 + 0.5), dtype=np.uint8)
    # raw: unknown (negative) cells become white, as map_saver writes them.
    return np.asarray(np.where(cells < 0, 255, cells), dtype=np.uint8)


def save_map(
    yaml_path: str | Path,
    grid: OccupancyGrid,
    *,
    image_name: str | None = None,
    mode: str = "trinary",
    occupied_thresh: float = DEFAULT_OCCUPIED_THRESH,
    free_thresh: float = DEFAULT_FREE_THRESH,
) -> Path:
    """Write ``grid`` as a binary PGM and a YAML file, as nav2's map_saver does.

    Pixels (first image row = maximum y):

    * ``trinary``: cells outside 0..100 (unknown) -> 205; ``cell <= rint(100 *
      free_thresh)`` -> 254 (free); ``cell >= rint(100 * occupied_thresh)`` -> 0
      (occupied); in between -> 205. The YAML always gets ``occupied_thresh: 0.65`` and
      ``free_thresh: 0.196`` (the thresholds here only classify the cells), because the
      pixels are these three constants and only thresholds that separate them load them
      back (nav2 PR #5278, as ROS 1's map_saver does). So a grid of -1, 0 and 100 loads
      back exactly.
    * ``scale``: ``round(255 * (100 - cell) / 100)``; the YAML gets the given thresholds.
      PGM has no transparency, so unknown cells are refused (map_saver would need a PNG).
    * ``raw``: the cell value 0..255 itself; unknown (negative) cells -> 255.

    The origin yaw is written as 0: :class:`OccupancyGrid` is axis-aligned.

    Args:
        yaml_path: The YAML file to write; the image goes into the same folder.
        grid: The grid; row 0 is the lowest y.
        image_name: The image's file name, relative to the YAML's folder; default: the
            YAML's name with ``.pgm``.
        mode: ``trinary``, ``scale`` or ``raw``.
        occupied_thresh: Occupied threshold (occupancy probability, 0..1).
        free_thresh: Free threshold (occupancy probability, 0..1), below ``occupied_thresh``.

    Returns:
        The YAML file's path.

    Raises:
        InputError: Bad mode or thresholds; unknown cells in scale mode; values that the
            mode cannot store.
    """
    yaml_path = Path(yaml_path)
    map_mode = _mode({"mode": mode}, None)
    for key, value in (("occupied_thresh", occupied_thresh), ("free_thresh", free_thresh)):
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise InputError(f"must be a number, got {value!r}", field=key)
        if not 0.0 <= float(value) <= 1.0:
            raise InputError(f"must be in [0, 1], got {value!r}", field=key)
    if not free_thresh < occupied_thresh:
        raise InputError(
            f"must be below occupied_thresh={occupied_thresh!r}, got {free_thresh!r}",
            field="free_thresh",
        )
    data = np.asarray(grid.data)
    if map_mode == "scale" and np.any((data < 0) | (data > 100)):
        raise InputError(
            "scale mode needs transparency for unknown cells, which PGM cannot store; "
            "use trinary or raw",
            field="mode",
        )
    if map_mode == "raw" and np.any(data > 255):
        raise InputError(f"raw cells must be -1..255, got {int(data.max())}", field="mode")

    image_file = image_name if image_name is not None else f"{yaml_path.stem}.pgm"
    image_path = yaml_path.parent / image_file
    pixels = _pixels_from_grid(data, map_mode, occupied_thresh, free_thresh)
    _write_pgm(image_path, pixels, grid.resolution)

    written_occ, written_free = (
        (DEFAULT_OCCUPIED_THRESH, DEFAULT_FREE_THRESH)
        if map_mode == "trinary"
        else (float(occupied_thresh), float(free_thresh))
    )
    meta = {
        "image": image_file,
        "mode": map_mode,
        "resolution": float(grid.resolution),
        "origin": [float(grid.origin[0]), float(grid.origin[1]), 0.0],
        "negate": 0,
        "occupied_thresh": written_occ,
        "free_thresh": written_free,
    }
    # PyYAML writes floats with repr(), so resolution and origin load back bit for bit.
    yaml_path.write_text(
        yaml.safe_dump(meta, sort_keys=False, default_flow_style=None), encoding="utf-8"
    )
    return yaml_path
