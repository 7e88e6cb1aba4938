"""Validated configuration: the base model and the field types every component uses.

Each component has one frozen, keyword-only pydantic model whose fields carry a
description with their unit. Scenario and parameter files map onto these models one to
one: an unknown key, a wrong type (a string where a number belongs, a float where an
integer belongs) or a non-finite number is an error that names its path.

A numeric field may carry the range ``hinav tune`` searches it in, when its declared
bounds (``ge``/``gt``/``le``/``lt``) are missing or too wide to search:
``Field(0.4, json_schema_extra=tune_range(0.0, 1.0))`` (see :func:`tune_range`).
"""

from __future__ import annotations

from typing import Annotated, Any

from pydantic import AllowInfNan, BaseModel, ConfigDict, Field, Strict, ValidationError

from hinav.errors import InputError

MAX_SEED = 2**63 - 1
"""Largest seed: seeds are stored as 64-bit integers (results stores, logs)."""

Float = Annotated[float, Strict(), AllowInfNan(False)]
PosFloat = Annotated[float, Strict(), AllowInfNan(False), Field(gt=0.0)]
NonNegFloat = Annotated[float, Strict(), AllowInfNan(False), Field(ge=0.0)]
UnitFloat = Annotated[float, Strict(), AllowInfNan(False), Field(ge=0.0, le=1.0)]
Int = Annotated[int, Strict()]
PosInt = Annotated[int, Strict(), Field(gt=0)]
NonNegInt = Annotated[int, Strict(), Field(ge=0)]
Bool = Annotated[bool, Strict()]
Str = Annotated[str, Strict()]
Vec2 = tuple[Float, Float]
Pose2 = tuple[Float, Float, Float]


TUNE_KEY = "tune"
"""The ``json_schema_extra`` key a field's tuning range is kept under."""


def tune_range(low: float, high: float, *, log: bool = False) -> dict[str, Any]:
    """The ``json_schema_extra`` of a field that ``hinav tune`` searches in ``[low, high]``.

    Args:
        low: Lowest value searched, in the field's unit.
        high: Highest value searched (> ``low``).
        log: Search on a log scale (``low`` must then be > 0).

    Returns:
        ``{"tune": {"low": low, "high": high, "log": log}}`` (it also shows in the
        model's JSON schema). For a tuple field the range holds for each element.
    """
    if not low < high or (log and low <= 0.0):
        raise ValueError(f"bad tuning range [{low}, {high}] (log={log})")
    return {TUNE_KEY: {"low": float(low), "high": float(high), "log": bool(log)}}


class Config(BaseModel):
    """Base of every component configuration: frozen, keyword-only, no unknown keys."""

    model_config = ConfigDict(extra="forbid", frozen=True, validate_default=True)

    def replace(self, **changes: Any) -> Any:
        """A validated copy with ``changes`` applied."""
        data = self.model_dump()
        data.update(changes)
        return type(self).model_validate(data)


def format_location(loc: tuple[int | str, ...], prefix: str = "") -> str:
    """``('world', 'obstacles', 2, 'circle')`` -> ``world.obstacles[2].circle``."""
    out = prefix
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        elif part in ("function-after", "function-before", "function-wrap"):
            continue
        else:
            text = str(part) if str(part).isprintable() else repr(part)  # one line
            out += f".{text}" if out else text
    return out


def first_error(exc: ValidationError, *, source: object = None, prefix: str = "") -> InputError:
    """Turn pydantic's report into one :class:`InputError` line naming the first bad field."""
    err = exc.errors(include_url=False)[0]
    loc = tuple(p for p in err["loc"] if not (isinstance(p, str) and "[" in p))
    field = format_location(loc, prefix) or "(top level)"
    msg = str(err["msg"]).removeprefix("Value error, ")  # a validator's own message
    if err.get("type") == "extra_forbidden":
        msg = "unknown key"
    elif err.get("type") == "missing":
        msg = "required key is missing"
    if len(exc.errors()) > 1:
        msg += f" (and {len(exc.errors()) - 1} more problem(s))"
    return InputError(msg, source=str(source) if source is not None else None, field=field)


def validate(model: type[Any], data: Any, *, source: object = None, prefix: str = "") -> Any:
    """Validate ``data`` into ``model``; errors become one-line :class:`InputError`."""
    try:
        return model.model_validate(data)
    except ValidationError as exc:
        raise first_error(exc, source=source, prefix=prefix) from None
