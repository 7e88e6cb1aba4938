"""YAML reading with one-line errors that name the file (and the line for syntax errors)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

from hinav.errors import InputError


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
        return yaml.safe_load(text)
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark
        where = f"line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
        problem = exc.problem or "invalid YAML"
        raise InputError(f"YAML syntax error: {problem}", source=source, field=where) from None
    except yaml.YAMLError as exc:  # one line: the reader's messages span several
        raise InputError(f"YAML error: {' '.join(str(exc).split())}", source=source) from None
    except RecursionError:
        raise InputError("YAML nested too deeply", source=source) from None
