"""YAML reading with one-line errors that name the file (and the line for syntax errors).

Documents are parsed once, with libyaml's C parser when PyYAML has it (the pure-Python
parser otherwise), into plain Python data with YAML 1.1's safe types. A mapping with the
same key twice is refused: keeping the last value silently would hide a typo.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import yaml
from yaml.constructor import ConstructorError

from hinav.errors import InputError

_BaseLoader: type[yaml.SafeLoader] = getattr(yaml, "CSafeLoader", yaml.SafeLoader)
_MERGE_TAG = "tag:yaml.org,2002:merge"


class DuplicateKeyError(ConstructorError):
    """A mapping names the same key twice."""


class _Loader(_BaseLoader):  # type: ignore[valid-type,misc]
    """The safe loader, refusing duplicate keys (merge keys ``<<`` may be overridden)."""

    def construct_mapping(self, node: yaml.Node, deep: bool = False) -> dict[Any, Any]:
        if isinstance(node, yaml.MappingNode):
            seen: set[Any] = set()
            for key_node, _ in node.value:
                if key_node.tag == _MERGE_TAG:
                    continue
                key = self.construct_object(key_node, deep=True)
                try:
                    duplicate = key in seen
                    seen.add(key)
                except TypeError:  # an unhashable key: the base constructor refuses it
                    continue
                if duplicate:
                    raise DuplicateKeyError(
                        None, None, f"duplicate key {excerpt(key)}", key_node.start_mark
                    )
        return super().construct_mapping(node, deep=deep)  # type: ignore[no-any-return]


# YAML 1.2's floats with an exponent and no dot or no exponent sign (``1e308``, ``1.5e2``),
# which YAML 1.1 (and so PyYAML) reads as strings: a number where a user wrote one.
_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$"),
    list("-+.0123456789"),
)


def excerpt(value: object, limit: int = 40) -> str:
    """``repr(value)`` cut to ``limit`` characters, for one-line error messages."""
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def load_yaml(text: str) -> Any:
    """Parse YAML ``text`` with the duplicate-refusing safe loader (errors are PyYAML's)."""
    return yaml.load(text, Loader=_Loader)


def read_yaml(path: str | Path) -> Any:
    """Parse a YAML file; missing files and syntax errors become :class:`InputError`."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputError("file not found", source=p) from None
    except IsADirectoryError:
        raise InputError("is a directory, not a file", source=p) from None
    except UnicodeDecodeError:
        raise InputError("not a UTF-8 text file", source=p) from None
    except OSError as exc:
        raise InputError(f"cannot read ({exc.strerror})", source=p) from None
    return parse_yaml(text, source=p)


def parse_yaml(text: str, *, source: str | Path | None = None) -> Any:
    """Parse YAML text; a syntax error names the line and column."""
    try:
        return load_yaml(text)
    except ConstructorError as exc:
        raise InputError(_marked(exc), source=source, field=_where(exc)) from None
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark
        where = f"line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
        problem = exc.problem or "invalid YAML"
        raise InputError(f"YAML syntax error: {problem}", source=source, field=where) from None
    except yaml.YAMLError as exc:  # one line: the reader's messages span several
        raise InputError(f"YAML error: {' '.join(str(exc).split())}", source=source) from None
    except RecursionError:
        raise InputError("YAML nested too deeply", source=source) from None


def _where(exc: yaml.MarkedYAMLError) -> str:
    mark = exc.problem_mark
    return f"line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""


def _marked(exc: yaml.MarkedYAMLError) -> str:
    return " ".join(str(exc.problem or "invalid YAML").split())
