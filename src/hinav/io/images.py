"""Raster images of map_server maps: PGM (``P5`` 8/16-bit, ``P2``) with numpy alone, other
formats (PNG, BMP, ...) with Pillow when it can be imported.

:mod:`hinav.io.mapio` gives the samples their occupancy meaning.
"""

from __future__ import annotations

import importlib
import re
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType
from typing import Final

import numpy as np

from hinav._types import FloatArray
from hinav.errors import InputError

MAX_MAP_CELLS: Final = 25_000_000
"""Largest map image hinav loads [cells] (5000 x 5000; about 200 MB per float64 layer).
Larger images are refused before their samples are read, so memory stays bounded."""
_MAX_PGM_BYTES: Final = 8 * MAX_MAP_CELLS + 65536  # an ASCII P2 of MAX_MAP_CELLS samples

_PGM_WHITESPACE: Final = frozenset(b" \t\n\v\f\r")
_PGM_DIGITS: Final = frozenset(b"0123456789")


@dataclass(frozen=True)
class _Raster:
    """Decoded image samples, first row at the top of the image.

    Attributes:
        color: ``(H, W)`` mean of the R, G, B channels (the grey value for grey images),
            0..maxval.
        alpha: ``(H, W)`` opacity 0..maxval (maxval = opaque), or ``None`` without alpha.
        maxval: The sample value of white.
    """

    color: FloatArray
    alpha: FloatArray | None
    maxval: int


def _pgm_error(path: Path, message: str) -> InputError:
    return InputError(f"malformed PGM: {message}", source=path, field="image")


def _skip_space(raw: bytes, pos: int) -> int:
    """Skip whitespace and ``#`` comments (to the end of the line) in a PGM header."""
    while pos < len(raw):
        if raw[pos] in _PGM_WHITESPACE:
            pos += 1
        elif raw[pos] == ord("#"):
            end = raw.find(b"\n", pos)
            pos = len(raw) if end < 0 else end + 1
        else:
            break
    return pos


def _parse_pgm(raw: bytes, path: Path) -> tuple[np.ndarray, int]:
    magic = raw[:2]
    if magic not in (b"P2", b"P5"):
        raise _pgm_error(path, f"the file starts with {magic!r}, not P2 or P5")
    pos = 2
    header: list[int] = []
    for name in ("width", "height", "maxval"):
        start = _skip_space(raw, pos)
        if start == pos:
            raise _pgm_error(path, f"expected whitespace before the {name}")
        pos = start
        while pos < len(raw) and raw[pos] in _PGM_DIGITS:
            pos += 1
        if pos == start:
            raise _pgm_error(path, f"the header has no {name}")
        header.append(int(raw[start:pos]))
    width, height, maxval = header
    if width < 1 or height < 1:
        raise _pgm_error(path, f"the image size is {width} x {height}")
    _check_cells(width, height, path)
    if not 1 <= maxval <= 65535:
        raise _pgm_error(path, f"maxval is {maxval}, not in 1..65535")
    # Exactly one whitespace character separates maxval from the samples.
    if pos >= len(raw) or raw[pos] not in _PGM_WHITESPACE:
        raise _pgm_error(path, "expected whitespace after maxval")
    pos += 1
    dtype = np.uint8 if maxval < 256 else np.uint16
    count = width * height
    if magic == b"P5":
        sample_bytes = 1 if maxval < 256 else 2
        need = count * sample_bytes
        body = raw[pos : pos + need]
        if len(body) < need:
            raise _pgm_error(path, f"truncated: {len(body)} of {need} pixel bytes")
        # Bytes after the raster (a trailing newline, another image) are ignored, as
        # netpbm readers do.
        samples = np.frombuffer(body, dtype=">u1" if sample_bytes == 1 else ">u2")
        image = samples.reshape(height, width).astype(dtype)
    else:
        text = re.sub(rb"#[^\n]*", b" ", raw[pos:])
        if len(text) > 16 * count + 4096:  # bound the split below by what the header allows
            raise _pgm_error(path, f"more text than {count} samples hold")
        tokens = text.split()
        if len(tokens) != count:
            raise _pgm_error(path, f"{len(tokens)} samples for a {width} x {height} image")
        bad = next((t for t in tokens if not t.isdigit()), None)
        if bad is not None:
            raise _pgm_error(path, f"sample {bad[:20]!r} is not a non-negative integer")
        longest = max(tokens, key=len)
        if len(longest) > 5:  # more digits than 65535 has; also keeps int64 from overflowing
            raise _pgm_error(path, f"sample {longest[:20]!r} exceeds maxval {maxval}")
        values = np.array(tokens).astype(np.int64)
        if values.max() > maxval:
            raise _pgm_error(path, f"sample {int(values.max())} exceeds maxval {maxval}")
        image = values.reshape(height, width).astype(dtype)
    if int(image.max()) > maxval:
        raise _pgm_error(path, f"sample {int(image.max())} exceeds maxval {maxval}")
    return image, maxval


def read_pgm(path: str | Path) -> tuple[np.ndarray, int]:
    """Read a binary (P5) or ASCII (P2) PGM image with numpy.

    ``#`` comments are allowed anywhere in the header (and, for P2, between samples).
    Samples of images with ``maxval`` above 255 are 16-bit big-endian, as netpbm defines.

    Args:
        path: The image file.

    Returns:
        ``(image, maxval)``: ``image`` is ``(H, W)`` uint8 (``maxval <= 255``) or uint16,
        with its first row the first row of the file (the top of a map); ``maxval`` is the
        value of white.

    Raises:
        InputError: The file cannot be read or is not a well-formed P2/P5 PGM (source: the
            image file, field: ``image``).
    """
    path = Path(path)
    try:
        size = path.stat().st_size
        if size > _MAX_PGM_BYTES:
            raise InputError(
                f"the image file is {size} bytes, larger than any map of at most "
                f"{MAX_MAP_CELLS} cells",
                source=path,
                field="image",
            )
        raw = path.read_bytes()
    except OSError as exc:
        raise InputError(
            f"cannot read the image: {exc.strerror or exc}", source=path, field="image"
        ) from None
    return _parse_pgm(raw, path)


def _import_pillow() -> ModuleType | None:
    """Pillow's ``PIL.Image`` if it can be imported; it is optional."""
    try:
        return importlib.import_module("PIL.Image")
    except ImportError:
        return None


def _read_with_pillow(path: Path) -> _Raster:
    pil = _import_pillow()
    if pil is None:
        raise InputError(
            "unsupported image format: only PGM (P2/P5) can be read without Pillow",
            source=path,
            field="image",
        )
    try:
        with pil.open(path) as img:
            width, height = img.size
            _check_cells(width, height, path)
            img.load()
            mode = str(img.mode)
            if mode in ("I;16", "I;16B", "I;16L", "I"):
                data = np.asarray(img, dtype=np.float64)
                if data.min() < 0 or data.max() > 65535:
                    raise InputError(
                        f"unsupported {mode} image: samples outside 0..65535",
                        source=path,
                        field="image",
                    )
                return _Raster(color=data, alpha=None, maxval=65535)
            has_alpha = mode in ("LA", "RGBA", "PA", "La", "RGBa") or (
                mode == "P" and "transparency" in img.info
            )
            converted = img.convert("RGBA" if has_alpha else "RGB")
            pixels = np.asarray(converted, dtype=np.float64)
    except (OSError, ValueError, SyntaxError, pil.DecompressionBombError) as exc:
        # Pillow raises UnidentifiedImageError (an OSError) for formats it does not know.
        raise InputError(
            f"unsupported or unreadable image: {exc}", source=path, field="image"
        ) from None
    color = np.asarray(pixels[..., :3].sum(axis=-1) / 3.0, dtype=np.float64)
    alpha = np.asarray(pixels[..., 3], dtype=np.float64) if has_alpha else None
    return _Raster(color=color, alpha=alpha, maxval=255)


def _check_cells(width: int, height: int, path: Path) -> None:
    """Refuse an image of more than :data:`MAX_MAP_CELLS` cells, before decoding it."""
    if width * height > MAX_MAP_CELLS:
        raise InputError(
            f"the image is {width} x {height} = {width * height} cells, more than hinav's "
            f"limit of {MAX_MAP_CELLS} cells",
            source=path,
            field="image",
        )


def _read_image(path: Path) -> _Raster:
    try:
        with path.open("rb") as f:
            magic = f.read(2)
    except OSError as exc:
        raise InputError(
            f"cannot read the image: {exc.strerror or exc}", source=path, field="image"
        ) from None
    if magic in (b"P2", b"P5"):
        image, maxval = read_pgm(path)
        return _Raster(color=image.astype(np.float64), alpha=None, maxval=maxval)
    return _read_with_pillow(path)


def _write_pgm(path: Path, pixels: np.ndarray, resolution: float) -> None:
    height, width = pixels.shape
    header = f"P5\n# CREATOR: hinav.io.mapio {resolution:.3f} m/pix\n{width} {height}\n255\n"
    path.write_bytes(header.encode("ascii") + np.ascontiguousarray(pixels, np.uint8).tobytes())
