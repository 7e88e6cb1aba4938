"""YAML reading: one parse, duplicate keys refused, short one-line errors."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from hinav.errors import InputError
from hinav.io.yamlio import excerpt, parse_yaml, read_yaml


@pytest.mark.parametrize(
    ("text", "where", "key"),
    [
        ("a: 1\na: 2\n", "line 2, column 1", "'a'"),
        ("top:\n  b: 1\n  c: 2\n  b: 3\n", "line 4, column 3", "'b'"),
        ("- {x: 1, x: 2}\n", "line 1, column 10", "'x'"),
        ("1: a\n1: b\n", "line 2, column 1", "1"),
    ],
)
def test_duplicate_keys_are_refused_with_their_line(text: str, where: str, key: str) -> None:
    with pytest.raises(InputError) as err:
        parse_yaml(text, source="f.yaml")
    assert err.value.source == "f.yaml"
    assert err.value.field == where
    assert err.value.reason == f"duplicate key {key}"


def test_merge_keys_may_be_overridden() -> None:
    doc = parse_yaml("base: &b {x: 1, y: 2}\nd:\n  <<: *b\n  x: 3\n")
    assert doc["d"] == {"x": 3, "y": 2}


def test_same_data_as_the_safe_loader() -> None:
    text = "a: [1, 2.5, -3.0e-2, .inf, true, null, '7']\nb: {c: 2020-01-01, d: 0x1f}\n"
    assert parse_yaml(text) == yaml.safe_load(text)


def test_exponents_without_a_dot_or_a_sign_are_numbers() -> None:
    doc = parse_yaml("a: [1e308, -2E-3, 1.5e2, .5e1, 1.0e+3, 12, 1e, e5, 3e-, '1e3']\n")
    assert doc["a"] == [1e308, -2e-3, 150.0, 5.0, 1000.0, 12, "1e", "e5", "3e-", "1e3"]
    assert isinstance(doc["a"][5], int)


def test_unsafe_tags_are_refused() -> None:
    with pytest.raises(InputError, match="could not determine a constructor"):
        parse_yaml("a: !!python/object/apply:os.system ['true']\n")


def test_uses_the_c_parser_when_available() -> None:
    from hinav.io import yamlio

    if hasattr(yaml, "CSafeLoader"):
        assert issubclass(yamlio._Loader, yaml.CSafeLoader)


def test_excerpt_is_short_and_one_line() -> None:
    text = excerpt("line\n" * 1000)
    assert len(text) <= 40 and "\n" not in text and text.endswith("...")
    assert excerpt(1.5) == "1.5"


def test_read_yaml_names_the_file(tmp_path: Path) -> None:
    (tmp_path / "s.yaml").write_text("a: 1\na: 1\n")
    with pytest.raises(InputError) as err:
        read_yaml(tmp_path / "s.yaml")
    assert str(err.value).startswith(str(tmp_path / "s.yaml") + ": line 2")
