"""map_server maps: nav2's pixel rules, row order, origin, warnings, errors, round trips."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

from hinav.core.world import OccupancyGrid
from hinav.errors import InputError
from hinav.io import images
from hinav.io.images import MAX_MAP_CELLS, read_pgm
from hinav.io.mapio import load_map, save_map

DATA = Path("/work/shared/data")
BASE_YAML = "resolution: 0.5\norigin: [0.0, 0.0, 0.0]\nnegate: 0\n"
THRESHOLDS = "occupied_thresh: 0.65\nfree_thresh: 0.196\n"


def p5_bytes(pixels: list[list[int]], maxval: int = 255, header: str | None = None) -> bytes:
    """A binary PGM of ``pixels`` (first row = first row of the file)."""
    arr = np.asarray(pixels)
    h, w = arr.shape
    head = header if header is not None else f"P5\n{w} {h}\n{maxval}\n"
    body = arr.astype(">u1" if maxval < 256 else ">u2").tobytes()
    return head.encode("ascii") + body


def p2_bytes(pixels: list[list[int]], maxval: int = 255) -> bytes:
    arr = np.asarray(pixels)
    h, w = arr.shape
    rows = "\n".join(" ".join(str(v) for v in row) for row in arr)
    return f"P2\n# an ASCII map\n{w} {h}\n# comment before maxval\n{maxval}\n{rows}\n".encode()


def write_map(
    folder: Path,
    pixels: list[list[int]] | bytes,
    extra_yaml: str = "",
    *,
    base: str = BASE_YAML,
    image: str = "map.pgm",
    fill_thresholds: bool = True,
) -> Path:
    """Write ``map.yaml`` (base keys + ``extra_yaml``) and its image into ``folder``.

    The default thresholds are written unless the text sets them (or ``fill_thresholds`` is
    false), so that nav2's required keys are present.
    """
    folder.mkdir(parents=True, exist_ok=True)
    raw = pixels if isinstance(pixels, bytes) else p5_bytes(pixels)
    image_path = folder / image
    image_path.parent.mkdir(parents=True, exist_ok=True)
    image_path.write_bytes(raw)
    text = base + extra_yaml
    if fill_thresholds:
        for key, value in (("occupied_thresh", 0.65), ("free_thresh", 0.196)):
            if key not in text:
                text += f"{key}: {value}\n"
    yaml_path = folder / "map.yaml"
    yaml_path.write_text(f"image: {image}\n{text}")
    return yaml_path


def load_row(tmp_path: Path, row: list[int], extra_yaml: str = "") -> list[int]:
    """Cell values of a one-row image."""
    m = load_map(write_map(tmp_path, [row], extra_yaml))
    assert m.grid.data.shape == (1, len(row))
    return [int(v) for v in m.grid.data[0]]


# --- pixel rules ---------------------------------------------------------------------------


def test_trinary_default_thresholds(tmp_path: Path) -> None:
    # occ = 1 - p/255: 89 -> 0.65098 > 0.65 occupied; 90 -> 0.64706 unknown;
    # 205 -> 0.196078 >= 0.196 unknown; 206 -> 0.192157 < 0.196 free.
    row = [0, 89, 90, 100, 204, 205, 206, 254, 255]
    assert load_row(tmp_path, row) == [100, 100, -1, -1, -1, -1, 0, 0, 0]


def test_trinary_negate(tmp_path: Path) -> None:
    # occ = p/255: 49 -> 0.19216 free; 50 -> 0.19608 unknown; 165 -> 0.64706 unknown;
    # 166 -> 0.65098 occupied.
    row = [0, 49, 50, 165, 166, 255]
    m = load_map(write_map(tmp_path, [row], base=BASE_YAML.replace("negate: 0", "negate: 1")))
    assert m.negate is True
    assert [int(v) for v in m.grid.data[0]] == [0, 0, -1, -1, 100, 100]


def test_negate_accepts_bool(tmp_path: Path) -> None:
    base = BASE_YAML.replace("negate: 0", "negate: true")
    m = load_map(write_map(tmp_path, [[0, 255]], base=base))
    assert [int(v) for v in m.grid.data[0]] == [0, 100]


def test_thresholds_are_strict(tmp_path: Path) -> None:
    # Thresholds equal to the occupancy of pixels 100 and 200 (same float arithmetic as the
    # loader): a pixel exactly on a threshold is unknown.
    occ_t = 1.0 - 100 / 255.0
    free_t = 1.0 - 200 / 255.0
    extra = f"occupied_thresh: {occ_t!r}\nfree_thresh: {free_t!r}\n"
    row = [99, 100, 101, 199, 200, 201]
    assert load_row(tmp_path, row, extra) == [100, -1, -1, -1, -1, 0]


def test_scale_default_thresholds(tmp_path: Path) -> None:
    # Between thresholds: rint((occ - 0.196) / 0.454 * 100).
    # 90: occ 0.647059 -> 99.35 -> 99;  128: occ 0.498039 -> 66.53 -> 67;
    # 205: occ 0.196078 -> 0.017 -> 0 (scale has no gray unknown).
    row = [0, 89, 90, 128, 205, 206, 254]
    assert load_row(tmp_path, row, "mode: scale\n") == [100, 100, 99, 67, 0, 0, 0]


def test_scale_at_thresholds_and_exact_ratios(tmp_path: Path) -> None:
    occ_t = 1.0 - 100 / 255.0  # 155/255
    free_t = 1.0 - 200 / 255.0  # 55/255
    extra = f"mode: scale\noccupied_thresh: {occ_t!r}\nfree_thresh: {free_t!r}\n"
    # occ - free = (200 - p)/255 over a span of 100/255: 175 -> 25, 150 -> 50, 125 -> 75;
    # pixel 100 sits on occupied_thresh (not above it) -> 100, pixel 200 on free_thresh -> 0.
    row = [99, 100, 125, 150, 175, 200, 201]
    assert load_row(tmp_path, row, extra) == [100, 100, 75, 50, 25, 0, 0]


def test_scale_negate(tmp_path: Path) -> None:
    base = BASE_YAML.replace("negate: 0", "negate: 1")
    extra = "mode: scale\noccupied_thresh: 0.8\nfree_thresh: 0.2\n"
    # occ = p/255: 50 -> 0.196 free; 51 -> 0.2 -> 0; 102 -> 0.4 -> 33.3 -> 33;
    # 153 -> 0.6 -> 66.7 -> 67; 204 -> 0.8 -> 100; 205 -> 0.804 occupied.
    row = [50, 51, 102, 153, 204, 205]
    m = load_map(write_map(tmp_path, [row], extra, base=base))
    assert [int(v) for v in m.grid.data[0]] == [0, 0, 33, 67, 100, 100]
    assert m.mode == "scale"


@pytest.mark.parametrize("negate", [0, 1])
def test_raw_keeps_pixel_values(tmp_path: Path, negate: int) -> None:
    base = BASE_YAML.replace("negate: 0", f"negate: {negate}")
    row = [0, 1, 100, 101, 205, 254, 255]
    m = load_map(write_map(tmp_path, [row], "mode: raw\n", base=base))
    assert [int(v) for v in m.grid.data[0]] == row
    assert m.grid.data.dtype == np.int16
    # No 205 warning in raw mode, but values above 100 differ from nav2 (-1 there).
    assert m.warnings == (
        "4 raw pixel(s) are above 100: nav2 loads them as unknown (-1), hinav keeps the "
        "value, so OccupancyGrid.occupied counts them as obstacles",
    )
    low = load_map(write_map(tmp_path / "low", [[0, 37, 100]], "mode: raw\n", base=base))
    assert [int(v) for v in low.grid.data[0]] == [0, 37, 100]
    assert low.warnings == ()


def test_mode_is_case_insensitive(tmp_path: Path) -> None:
    m = load_map(write_map(tmp_path, [[128]], "mode: Scale\n"))
    assert m.mode == "scale"
    assert int(m.grid.data[0, 0]) == 67


def test_sixteen_bit_pgm(tmp_path: Path) -> None:
    pixels = [[0, 65535, 52685], [258, 32768, 65534]]  # 52685 = 205 * 257
    raw = p5_bytes(pixels, maxval=65535)
    assert raw[-6:-4] == b"\x01\x02"  # 258, big-endian (most significant byte first)
    image, maxval = read_pgm(write_map(tmp_path, raw).parent / "map.pgm")
    assert maxval == 65535
    assert image.dtype == np.uint16
    np.testing.assert_array_equal(image, pixels)
    m = load_map(tmp_path / "map.yaml")
    # Bottom image row first: 258 -> occ 0.996 occupied, 32768 -> 0.49999 unknown,
    # 65534 -> 1.5e-5 free; 52685 -> occ 1 - 205/255 unknown.
    np.testing.assert_array_equal(m.grid.data, [[100, -1, 0], [100, 0, -1]])
    raw_map = load_map(write_map(tmp_path / "raw", raw, "mode: raw\n"))
    # round(v * 255 / 65535): 258 -> 1, 32768 -> 128, 65534 -> 255.
    np.testing.assert_array_equal(raw_map.grid.data, [[1, 128, 255], [0, 255, 205]])


def test_ascii_p2_equals_binary_p5(tmp_path: Path) -> None:
    pixels = [[0, 254, 205], [100, 255, 17]]
    p5 = load_map(write_map(tmp_path / "p5", p5_bytes(pixels)))
    p2 = load_map(write_map(tmp_path / "p2", p2_bytes(pixels)))
    np.testing.assert_array_equal(p2.grid.data, p5.grid.data)
    image, maxval = read_pgm(tmp_path / "p2" / "map.pgm")
    assert maxval == 255
    np.testing.assert_array_equal(image, pixels)


def test_header_comments_anywhere(tmp_path: Path) -> None:
    head = "P5\n# creator\n3 # width\n# the height:\n1\n# maxval next\n255\n"
    m = load_map(write_map(tmp_path, p5_bytes([[0, 205, 254]], header=head)))
    np.testing.assert_array_equal(m.grid.data, [[100, -1, 0]])


def test_trailing_bytes_after_raster_are_ignored(tmp_path: Path) -> None:
    m = load_map(write_map(tmp_path, p5_bytes([[0, 254]]) + b"\n"))
    np.testing.assert_array_equal(m.grid.data, [[100, 0]])


# --- geometry ------------------------------------------------------------------------------


def test_rows_flip_and_origin(tmp_path: Path) -> None:
    pixels = [
        [0, 254],  # first image row = top = maximum y
        [254, 254],
        [254, 205],  # last image row = grid row 0
    ]
    base = "resolution: 0.5\norigin: [1.5, -2.0, 0.0]\nnegate: 0\n"
    m = load_map(write_map(tmp_path, pixels, base=base))
    grid = m.grid
    np.testing.assert_array_equal(grid.data, [[0, -1], [0, 0], [100, 0]])
    assert grid.origin == (1.5, -2.0)
    assert grid.resolution == 0.5
    assert grid.extent == (1.5, -2.0, 2.5, -0.5)
    # The black pixel (image row 0, col 0) is the cell whose centre is (1.75, -0.75).
    np.testing.assert_allclose(grid.cell_centers(np.array(2), np.array(0)), [1.75, -0.75])
    assert grid.is_occupied(np.array([[1.75, -0.75], [1.51, -0.51], [1.99, -0.99]])).all()
    assert not grid.is_occupied(np.array([[2.25, -0.75], [1.75, -1.25]])).any()
    # The 205 pixel (image row 2, col 1) is unknown at (2.25, -1.75).
    r, c = grid.world_to_cell(np.array([2.25, -1.75]))
    assert (int(r), int(c)) == (0, 1)
    assert grid.unknown[0, 1]


def test_image_relative_to_yaml_folder(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    folder = tmp_path / "maps" / "sub"
    yaml_path = write_map(folder, [[0, 254]], image="img/floor.pgm")
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    m = load_map(yaml_path)
    assert m.image_path == folder / "img" / "floor.pgm"
    assert m.yaml_path == yaml_path
    np.testing.assert_array_equal(m.grid.data, [[100, 0]])


def test_absolute_image_path(tmp_path: Path) -> None:
    image = tmp_path / "images" / "abs.pgm"
    image.parent.mkdir()
    image.write_bytes(p5_bytes([[254, 0]]))
    yaml_path = tmp_path / "yamls" / "map.yaml"
    yaml_path.parent.mkdir()
    yaml_path.write_text(f"image: {image}\n{BASE_YAML}{THRESHOLDS}")
    m = load_map(yaml_path)
    assert m.image_path == image
    np.testing.assert_array_equal(m.grid.data, [[0, 100]])


# --- warnings ------------------------------------------------------------------------------


def test_unknown_gray_stays_unknown_with_default_free_thresh(tmp_path: Path) -> None:
    m = load_map(write_map(tmp_path, [[205, 0, 254]], "free_thresh: 0.196\n"))
    assert int(m.grid.data[0, 0]) == -1
    assert m.warnings == ()


@pytest.mark.parametrize("free_thresh", ["0.25", "0.1961"])
def test_unknown_gray_loading_as_free_warns(tmp_path: Path, free_thresh: str) -> None:
    seen: list[str] = []
    yaml_path = write_map(tmp_path, [[205, 205, 0]], f"free_thresh: {free_thresh}\n")
    m = load_map(yaml_path, warn=seen.append)
    assert [int(v) for v in m.grid.data[0]] == [0, 0, 100]
    assert len(m.warnings) == 1
    assert seen == list(m.warnings)
    text = m.warnings[0]
    assert "2 pixel(s) of value 205" in text
    assert "free (0)" in text
    assert f"free_thresh={float(free_thresh):g}" in text
    assert "at most 0.19607" in text


def test_no_gray_warning_without_gray_pixels(tmp_path: Path) -> None:
    m = load_map(write_map(tmp_path, [[0, 254, 255]], "free_thresh: 0.25\n"))
    assert m.warnings == ()


def test_unknown_gray_in_scale_mode_warns(tmp_path: Path) -> None:
    m = load_map(write_map(tmp_path, [[205]], "mode: scale\n"))
    assert int(m.grid.data[0, 0]) == 0
    assert len(m.warnings) == 1
    assert "scale mode marks only transparent pixels unknown" in m.warnings[0]


def test_unknown_gray_with_negate_warns_occupied(tmp_path: Path) -> None:
    base = BASE_YAML.replace("negate: 0", "negate: 1")
    m = load_map(write_map(tmp_path, [[205]], base=base))
    assert int(m.grid.data[0, 0]) == 100
    assert len(m.warnings) == 1
    assert "occupied (100)" in m.warnings[0]
    assert "negate: 0" in m.warnings[0]


def test_origin_yaw_is_kept_and_warned(tmp_path: Path) -> None:
    base = "resolution: 0.5\norigin: [1.0, 2.0, 0.5]\nnegate: 0\n"
    m = load_map(write_map(tmp_path, [[0]], base=base))
    assert m.origin_yaw == 0.5
    assert m.grid.origin == (1.0, 2.0)
    assert len(m.warnings) == 1
    assert "origin yaw 0.5 rad is ignored, as nav2's costmaps do" in m.warnings[0]


def test_unknown_keys_are_ignored_with_a_warning(tmp_path: Path) -> None:
    m = load_map(write_map(tmp_path, [[0, 254]], "cost_scaling: 3\nfoo: bar\n"))
    np.testing.assert_array_equal(m.grid.data, [[100, 0]])
    assert m.warnings == ("unknown key(s) ignored, as nav2 does: cost_scaling, foo",)


def test_defaults_for_keys_nav2_requires_are_warned(tmp_path: Path) -> None:
    base = "resolution: 0.5\norigin: [0, 0, 0]\n"
    yaml_path = write_map(tmp_path, [[0, 205, 254]], base=base, fill_thresholds=False)
    m = load_map(yaml_path)
    np.testing.assert_array_equal(m.grid.data, [[100, -1, 0]])
    assert (m.negate, m.occupied_thresh, m.free_thresh, m.mode) == (False, 0.65, 0.196, "trinary")
    assert len(m.warnings) == 1
    assert "negate: 0, occupied_thresh: 0.65, free_thresh: 0.196" in m.warnings[0]


# --- errors --------------------------------------------------------------------------------


def assert_input_error(
    exc: pytest.ExceptionInfo[InputError], source: Path, field: str | None
) -> None:
    err = exc.value
    assert type(err) is InputError
    assert err.source == str(source)
    assert err.field == field
    prefix = f"{source}: {field}: " if field else f"{source}: "
    assert str(err).startswith(prefix)
    assert "\n" not in str(err)


YAML_ERRORS = [
    # (YAML text after the image line, bad field)
    ("origin: [0, 0, 0]\n", "resolution"),
    ("resolution: 0.1\n", "origin"),
    ("resolution: 0\norigin: [0, 0, 0]\n", "resolution"),
    ("resolution: -0.05\norigin: [0, 0, 0]\n", "resolution"),
    ("resolution: '0.05'\norigin: [0, 0, 0]\n", "resolution"),
    ("resolution: true\norigin: [0, 0, 0]\n", "resolution"),
    ("resolution: .nan\norigin: [0, 0, 0]\n", "resolution"),
    ("resolution: .inf\norigin: [0, 0, 0]\n", "resolution"),
    ("resolution: 0.1\norigin: [0, 0]\n", "origin"),
    ("resolution: 0.1\norigin: '[0, 0, 0]'\n", "origin"),
    ("resolution: 0.1\norigin: [0, abc, 0]\n", "origin"),
    ("resolution: 0.1\norigin: [0, .inf, 0]\n", "origin"),
    ("resolution: 0.1\norigin: 5\n", "origin"),
    ("resolution: 0.1\norigin: [0, 0, 0]\nnegate: 2\n", "negate"),
    ("resolution: 0.1\norigin: [0, 0, 0]\nnegate: 0.5\n", "negate"),
    ("resolution: 0.1\norigin: [0, 0, 0]\nnegate: maybe\n", "negate"),
    ("resolution: 0.1\norigin: [0, 0, 0]\noccupied_thresh: 1.5\n", "occupied_thresh"),
    ("resolution: 0.1\norigin: [0, 0, 0]\noccupied_thresh: -0.1\n", "occupied_thresh"),
    ("resolution: 0.1\norigin: [0, 0, 0]\noccupied_thresh: high\n", "occupied_thresh"),
    ("resolution: 0.1\norigin: [0, 0, 0]\noccupied_thresh: .nan\n", "occupied_thresh"),
    ("resolution: 0.1\norigin: [0, 0, 0]\nfree_thresh: 0.7\n", "free_thresh"),
    ("resolution: 0.1\norigin: [0, 0, 0]\nfree_thresh: -0.01\n", "free_thresh"),
    (
        "resolution: 0.1\norigin: [0, 0, 0]\nmode: scale\noccupied_thresh: 0.5\nfree_thresh: 0.5\n",
        "free_thresh",
    ),
    ("resolution: 0.1\norigin: [0, 0, 0]\nmode: binary\n", "mode"),
    ("resolution: 0.1\norigin: [0, 0, 0]\nmode: 3\n", "mode"),
]


@pytest.mark.parametrize(("text", "field"), YAML_ERRORS)
def test_yaml_errors_name_file_and_field(tmp_path: Path, text: str, field: str) -> None:
    yaml_path = write_map(tmp_path, [[0]], base=text)
    with pytest.raises(InputError) as exc:
        load_map(yaml_path)
    assert_input_error(exc, yaml_path, field)


@pytest.mark.parametrize("image_line", ["", "image: ''\n", "image: 5\n", "image: [a.pgm]\n"])
def test_bad_image_key(tmp_path: Path, image_line: str) -> None:
    yaml_path = tmp_path / "map.yaml"
    yaml_path.write_text(image_line + BASE_YAML + THRESHOLDS)
    with pytest.raises(InputError) as exc:
        load_map(yaml_path)
    assert_input_error(exc, yaml_path, "image")


@pytest.mark.parametrize(
    "text", ["image: [unclosed\n", "- a\n- b\n", "", "just text\n"], ids=str.strip
)
def test_unparsable_yaml(tmp_path: Path, text: str) -> None:
    yaml_path = tmp_path / "map.yaml"
    yaml_path.write_text(text)
    with pytest.raises(InputError) as exc:
        load_map(yaml_path)
    assert_input_error(exc, yaml_path, None)


def test_missing_yaml_file(tmp_path: Path) -> None:
    with pytest.raises(InputError) as exc:
        load_map(tmp_path / "nope.yaml")
    assert_input_error(exc, tmp_path / "nope.yaml", None)


def test_missing_image_file(tmp_path: Path) -> None:
    yaml_path = tmp_path / "map.yaml"
    yaml_path.write_text("image: gone.pgm\n" + BASE_YAML + THRESHOLDS)
    with pytest.raises(InputError) as exc:
        load_map(yaml_path)
    assert_input_error(exc, tmp_path / "gone.pgm", "image")
    assert "not found" in str(exc.value)


def test_image_is_a_directory(tmp_path: Path) -> None:
    (tmp_path / "dir.pgm").mkdir()
    yaml_path = tmp_path / "map.yaml"
    yaml_path.write_text("image: dir.pgm\n" + BASE_YAML + THRESHOLDS)
    with pytest.raises(InputError) as exc:
        load_map(yaml_path)
    assert_input_error(exc, tmp_path / "dir.pgm", "image")


BAD_PGMS = {
    "truncated": b"P5\n2 2\n255\n\x00\x00\x00",
    "no maxval": b"P5\n2 2\n",
    "maxval 0": b"P5\n1 1\n0\n\x00",
    "maxval too big": b"P5\n1 1\n70000\n\x00\x00",
    "zero width": b"P5\n0 1\n255\n",
    "sample above maxval": b"P5\n2 1\n100\n\x00\xc8",
    "no space after magic": b"P52 1 255\n\x00\x00",
    "no space after maxval": b"P5\n1 1\n255",
    "garbage width": b"P5\nab 1\n255\n\x00",
    "p2 not a number": b"P2\n2 1\n255\n0 x\n",
    "p2 too few": b"P2\n2 2\n255\n0 1 2\n",
    "p2 above maxval": b"P2\n2 1\n10\n0 11\n",
    "p2 negative": b"P2\n2 1\n10\n0 -1\n",
    "p2 huge sample": b"P2\n2 1\n255\n0 99999999999999999999999\n",
    "sixteen-bit above maxval": b"P5\n1 1\n1000\n\x03\xe9",
}


@pytest.mark.parametrize("raw", BAD_PGMS.values(), ids=BAD_PGMS.keys())
def test_malformed_pgm(tmp_path: Path, raw: bytes) -> None:
    write_map(tmp_path, raw)
    with pytest.raises(InputError) as exc:
        load_map(tmp_path / "map.yaml")
    assert_input_error(exc, tmp_path / "map.pgm", "image")
    assert "malformed PGM" in str(exc.value)
    with pytest.raises(InputError) as direct:
        read_pgm(tmp_path / "map.pgm")
    assert_input_error(direct, tmp_path / "map.pgm", "image")


def test_unsupported_image_format(tmp_path: Path) -> None:
    yaml_path = write_map(tmp_path, b"this is not an image at all", image="map.png")
    with pytest.raises(InputError) as exc:
        load_map(yaml_path)
    assert_input_error(exc, tmp_path / "map.png", "image")


def test_non_pgm_without_pillow(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(images, "_import_pillow", lambda: None)
    yaml_path = write_map(tmp_path, b"\x89PNG\r\n\x1a\n....", image="map.png")
    with pytest.raises(InputError) as exc:
        load_map(yaml_path)
    assert_input_error(exc, tmp_path / "map.png", "image")
    assert "Pillow" in str(exc.value)


# --- Pillow formats (optional dependency) --------------------------------------------------


def test_png_rgb_channels_are_averaged(tmp_path: Path) -> None:
    image_mod = pytest.importorskip("PIL.Image")
    rgb = np.array([[[255, 0, 0], [0, 255, 255], [254, 254, 254], [0, 0, 0]]], dtype=np.uint8)
    folder = tmp_path
    image_mod.fromarray(rgb, mode="RGB").save(folder / "map.png")
    (folder / "map.yaml").write_text("image: map.png\n" + BASE_YAML + THRESHOLDS)
    m = load_map(folder / "map.yaml")
    # mean 85 -> occ 0.667 occupied; mean 170 -> occ 0.333 unknown; 254 free; 0 occupied.
    np.testing.assert_array_equal(m.grid.data, [[100, -1, 0, 100]])


def test_png_alpha_trinary_and_scale(tmp_path: Path) -> None:
    image_mod = pytest.importorskip("PIL.Image")
    rgba = np.array(
        [[[0, 0, 0, 255], [255, 255, 255, 255], [255, 255, 255, 0], [128, 128, 128, 255]]],
        dtype=np.uint8,
    )
    image_mod.fromarray(rgba, mode="RGBA").save(tmp_path / "map.png")
    (tmp_path / "map.yaml").write_text("image: map.png\n" + BASE_YAML + THRESHOLDS)
    (tmp_path / "scale.yaml").write_text("image: map.png\nmode: scale\n" + BASE_YAML + THRESHOLDS)
    # Trinary averages alpha in as a 4th channel: opaque black -> shade 0.25, occ 0.75;
    # transparent white -> shade 0.75, occ 0.25 unknown; opaque 128 -> shade (384+255)/1020.
    trinary = load_map(tmp_path / "map.yaml")
    np.testing.assert_array_equal(trinary.grid.data, [[100, 0, -1, -1]])
    # Scale: any transparency is unknown; opaque pixels use the colour only.
    scale = load_map(tmp_path / "scale.yaml")
    np.testing.assert_array_equal(scale.grid.data, [[100, 0, -1, 67]])


# --- saving --------------------------------------------------------------------------------


def test_save_load_round_trip_trinary(tmp_path: Path) -> None:
    rng = np.random.default_rng(3)
    data = rng.choice(np.array([-1, 0, 100], dtype=np.int16), size=(7, 11))
    grid = OccupancyGrid(data=data, resolution=0.05, origin=(-1.25, 3.1))
    yaml_path = save_map(tmp_path / "saved.yaml", grid)
    assert yaml_path == tmp_path / "saved.yaml"
    meta = yaml.safe_load(yaml_path.read_text())
    assert meta == {
        "image": "saved.pgm",
        "mode": "trinary",
        "resolution": 0.05,
        "origin": [-1.25, 3.1, 0.0],
        "negate": 0,
        "occupied_thresh": 0.65,
        "free_thresh": 0.196,
    }
    image, maxval = read_pgm(tmp_path / "saved.pgm")
    assert maxval == 255
    # First image row = top = last grid row; map_saver's 0 / 254 / 205.
    expected_top = np.select([data[-1] == 100, data[-1] == 0], [0, 254], 205)
    np.testing.assert_array_equal(image[0], expected_top)
    loaded = load_map(yaml_path)
    np.testing.assert_array_equal(loaded.grid.data, data)
    assert loaded.grid.resolution == 0.05
    assert loaded.grid.origin == (-1.25, 3.1)
    assert loaded.warnings == ()


def test_save_trinary_classifies_with_given_thresholds(tmp_path: Path) -> None:
    data = np.array([[-1, 0, 10, 25, 26, 50, 65, 70, 100, 120]], dtype=np.int16)
    grid = OccupancyGrid(data=data, resolution=0.1)
    yaml_path = save_map(tmp_path / "m.yaml", grid, free_thresh=0.25, image_name="img.pgm")
    image, _ = read_pgm(tmp_path / "img.pgm")
    # <= rint(25) free, >= rint(65) occupied, in between and outside 0..100 unknown.
    np.testing.assert_array_equal(image, [[205, 254, 254, 254, 205, 205, 0, 0, 0, 205]])
    meta = yaml.safe_load(yaml_path.read_text())
    # The YAML keeps the thresholds that separate the three pixel values (nav2 #5278).
    assert (meta["occupied_thresh"], meta["free_thresh"]) == (0.65, 0.196)
    np.testing.assert_array_equal(
        load_map(yaml_path).grid.data, [[-1, 0, 0, 0, -1, -1, 100, 100, 100, -1]]
    )


def test_save_load_round_trip_scale(tmp_path: Path) -> None:
    data = np.arange(101, dtype=np.int16).reshape(1, 101)
    grid = OccupancyGrid(data=data, resolution=0.2, origin=(0.5, -0.5))
    path = save_map(tmp_path / "s.yaml", grid, mode="scale", occupied_thresh=1.0, free_thresh=0.0)
    loaded = load_map(path)
    assert loaded.mode == "scale"
    np.testing.assert_array_equal(loaded.grid.data, data)


def test_save_scale_refuses_unknown_cells(tmp_path: Path) -> None:
    grid = OccupancyGrid(data=np.array([[0, -1]], dtype=np.int16), resolution=0.1)
    with pytest.raises(InputError) as exc:
        save_map(tmp_path / "s.yaml", grid, mode="scale")
    assert exc.value.field == "mode"
    assert not (tmp_path / "s.yaml").exists()


def test_save_load_round_trip_raw(tmp_path: Path) -> None:
    data = np.arange(256, dtype=np.int16).reshape(16, 16)
    grid = OccupancyGrid(data=data, resolution=0.1)
    loaded = load_map(save_map(tmp_path / "r.yaml", grid, mode="raw"))
    np.testing.assert_array_equal(loaded.grid.data, data)
    unknown = OccupancyGrid(data=np.array([[-1, 7]], dtype=np.int16), resolution=0.1)
    loaded = load_map(save_map(tmp_path / "u.yaml", unknown, mode="raw"))
    np.testing.assert_array_equal(loaded.grid.data, [[255, 7]])  # map_saver writes -1 as 255


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"mode": "binary"}, "mode"),
        ({"occupied_thresh": 1.5}, "occupied_thresh"),
        ({"free_thresh": -0.1}, "free_thresh"),
        ({"free_thresh": 0.65}, "free_thresh"),
        ({"occupied_thresh": float("nan")}, "occupied_thresh"),
    ],
)
def test_save_rejects_bad_parameters(tmp_path: Path, kwargs: dict[str, object], field: str) -> None:
    grid = OccupancyGrid(data=np.zeros((2, 2), dtype=np.int16), resolution=0.1)
    with pytest.raises(InputError) as exc:
        save_map(tmp_path / "m.yaml", grid, **kwargs)  # type: ignore[arg-type]
    assert exc.value.field == field


# --- real maps -----------------------------------------------------------------------------


def _real_yamls() -> list[Path]:
    if not DATA.exists():
        return []
    return sorted(
        [
            *DATA.glob("ros_maps/nav2/*.yaml"),
            *DATA.glob("mrpb/maps/*/map.yaml"),
            *DATA.glob("barn/derived/map_files/map_0.yaml"),
        ]
    )


@pytest.mark.skipif(not DATA.exists(), reason="shared data set not available")
@pytest.mark.parametrize("yaml_path", _real_yamls(), ids=lambda p: p.parent.name + "/" + p.name)
def test_real_maps_load_as_their_pixels_say(yaml_path: Path) -> None:
    m = load_map(yaml_path)
    meta = yaml.safe_load(yaml_path.read_text())
    image, maxval = read_pgm(m.image_path)
    assert maxval == 255
    grid = m.grid
    assert grid.data.shape == image.shape
    assert grid.data.dtype == np.int16
    assert grid.resolution == meta["resolution"]
    assert grid.origin == (meta["origin"][0], meta["origin"][1])
    assert set(np.unique(grid.data).tolist()) <= {-1, 0, 100}
    flipped = image[::-1]
    np.testing.assert_array_equal(grid.data == 100, flipped == 0)
    gray_is_free = meta["free_thresh"] > 1.0 - 205 / 255.0
    np.testing.assert_array_equal(grid.data == -1, (flipped == 205) & (not gray_is_free))
    has_gray = bool((image == 205).any())
    assert any("value 205" in w for w in m.warnings) == (has_gray and gray_is_free)


@pytest.mark.skipif(not DATA.exists(), reason="shared data set not available")
def test_nav2_depot_and_warehouse() -> None:
    depot = load_map(DATA / "ros_maps/nav2/depot.yaml")
    assert depot.grid.shape == (307, 604)
    assert not depot.grid.unknown.any()  # free_thresh 0.25: the 205 gray loads as free
    assert "8894 pixel(s) of value 205" in depot.warnings[0]
    warehouse = load_map(DATA / "ros_maps/nav2/warehouse.yaml")
    image, _ = read_pgm(warehouse.image_path)
    free = warehouse.grid.data[::-1] == 0
    np.testing.assert_array_equal(free, (image == 254) | (image == 255))
    assert warehouse.warnings == ()


@pytest.mark.skipif(
    not (DATA / "barn/derived/grid_files/grid_0.npy").exists(), reason="BARN data not available"
)
def test_barn_map_matches_grid_and_cylinders() -> None:
    barn = DATA / "barn/derived"
    grid = load_map(barn / "map_files/map_0.yaml").grid
    cells = np.load(barn / "grid_files/grid_0.npy")
    r, c = np.nonzero(cells)
    # BARN README: grid cell (r, c) has its centre at x = -4.425 + 0.15 r, y = 5.175 + 0.15 c.
    obstacles = np.stack([-4.425 + 0.15 * r, 5.175 + 0.15 * c], axis=-1)
    assert len(obstacles) > 0
    assert grid.is_occupied(obstacles).all()
    fr, fc = np.nonzero(cells == 0)
    free = np.stack([-4.425 + 0.15 * fr, 5.175 + 0.15 * fc], axis=-1)
    assert not grid.is_occupied(free).any()
    cylinders = np.load(barn / "cylinders/cylinders_0.npy")
    assert grid.is_occupied(cylinders).all()
    assert int(grid.occupied.sum()) == len(cylinders)  # one pixel per cylinder site


# --- bounded inputs ------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("base", "field", "unit"),
    [
        ("resolution: 1.0e-300\norigin: [0, 0, 0]\n", "resolution", "[m/cell]"),
        ("resolution: 1.0e+9\norigin: [0, 0, 0]\n", "resolution", "[m/cell]"),
        ("resolution: 0.05\norigin: [1.0e+300, 0, 0]\n", "origin", "[m]"),
    ],
)
def test_absurd_values_are_refused_with_their_unit(
    tmp_path: Path, base: str, field: str, unit: str
) -> None:
    with pytest.raises(InputError) as err:
        load_map(write_map(tmp_path, [[0, 255]], base=base))
    assert err.value.field == field
    assert unit in err.value.reason


def test_a_huge_image_is_refused_before_its_samples_are_read(tmp_path: Path) -> None:
    # a header announcing 20000 x 20000 cells and almost no samples: the size decides
    header = b"P5\n20000 20000\n255\n" + bytes(100)
    with pytest.raises(InputError) as err:
        load_map(write_map(tmp_path, header))
    assert err.value.field == "image"
    assert "400000000 cells" in str(err.value) and str(MAX_MAP_CELLS) in str(err.value)


def test_duplicate_keys_are_refused(tmp_path: Path) -> None:
    yaml_path = write_map(tmp_path, [[0, 255]], "resolution: 0.25\n")
    with pytest.raises(InputError, match="duplicate key 'resolution'"):
        load_map(yaml_path)


def test_a_text_file_as_the_map_yaml_is_quoted_short(tmp_path: Path) -> None:
    text = "word " * 5000  # parses as one long YAML string
    (tmp_path / "long.yaml").write_text(text)
    with pytest.raises(InputError) as err:
        load_map(tmp_path / "long.yaml")
    assert len(str(err.value)) < 200 and "\n" not in str(err.value)
