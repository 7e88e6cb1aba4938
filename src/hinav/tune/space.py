"""The search space of ``hinav tune``: dotted parameter names resolved against the typed
config models of a method's planner and controller.

A name is the path of a field in a scenario's ``planner:`` / ``controller:`` section,
``planner.dwa.params.obstacle.weight`` or ``controller.kappa2``; an element of a tuple
field is ``controller.state_weights[0]``, and the tuple's name alone stands for all its
elements. ``*`` matches within one dotted segment, ``**`` across segments, and a name
that stops at a section (``controller.rotate``) stands for every numeric field under it.
Globs and sections take numeric fields only; a ``bool`` or ``Literal`` field is searched
over its values when it is named exactly.

Aliases: ``planner.dwa.weights.NAME`` is ``planner.dwa.params.NAME.weight`` for the
critics that score under the planner's preset (``planner.dwa.weights.*``: all of them),
``controller.q`` is ``controller.state_weights`` (Q, eq. 19) and ``controller.r`` is
``controller.input_weights`` (R).

Bounds: the field's tuning range (:func:`hinav.config.tune_range`) if it has one, else
its declared constraints (``ge``/``gt``/``le``/``lt``); ``NAME=LOW:HIGH[:log]`` on the
command line overrides both within the declared constraints. A numeric field with no
finite bound on a side is refused, naming it (an :class:`~hinav.errors.InputError`).
"""

from __future__ import annotations

import difflib
import math
import re
import types
import typing
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Literal

import annotated_types as at
from pydantic import BaseModel
from pydantic.fields import FieldInfo

from hinav.config import TUNE_KEY, validate
from hinav.errors import InputError

if typing.TYPE_CHECKING:
    from hinav.bench.suite import Method

Key = str | int
"""One step of a path inside a section: a field name, or a tuple element's index."""
SECTIONS = ("planner", "controller")
OPTION = "--params"

ALIASES: dict[str, str] = {
    "controller.q": "controller.state_weights",
    "controller.r": "controller.input_weights",
}
"""Short names of fields, as the paper writes them."""
WEIGHTS_ALIAS = "planner.dwa.weights"


@dataclass(frozen=True)
class Param:
    """One searched parameter.

    Attributes:
        name: Its dotted name (``controller.state_weights[0]``), also the Optuna name.
        section: ``planner`` or ``controller``.
        keys: The path inside the section (``("state_weights", 0)``).
        kind: ``float``, ``int`` or ``choice``.
        low: Lowest value searched (numeric kinds), in the field's unit.
        high: Highest value searched (numeric kinds).
        log: Searched on a log scale.
        choices: The values of a ``choice`` parameter.
        default: The value the method has without tuning.
        description: The field's description (with its unit).
    """

    name: str
    section: str
    keys: tuple[Key, ...]
    kind: Literal["float", "int", "choice"]
    low: float | None = None
    high: float | None = None
    log: bool = False
    choices: tuple[Any, ...] = ()
    default: Any = None
    description: str = ""

    def contains(self, value: Any) -> bool:
        """Whether ``value`` is a point of this parameter's range."""
        if self.kind == "choice":
            return value in self.choices
        if isinstance(value, bool) or not isinstance(value, int | float):
            return False
        assert self.low is not None and self.high is not None
        return self.low <= value <= self.high


@dataclass(frozen=True)
class _Leaf:
    """A tunable field found in a model: its path, kind, bounds and range."""

    name: str
    section: str
    keys: tuple[Key, ...]
    kind: Literal["float", "int", "choice"]
    field: FieldInfo
    bounds: tuple[float | None, float | None] = (None, None)
    strict: tuple[bool, bool] = (False, False)
    tune: Mapping[str, Any] | None = None
    choices: tuple[Any, ...] = ()


# ============================================================================ the catalogue


def _unwrap(annotation: Any) -> tuple[Any, list[Any]]:
    """The type under ``Optional`` and ``Annotated``, and the ``Annotated`` metadata."""
    meta: list[Any] = []
    while True:
        origin = typing.get_origin(annotation)
        if origin is typing.Annotated:
            annotation, *extra = typing.get_args(annotation)
            meta += extra
        elif origin in (typing.Union, types.UnionType):
            args = [a for a in typing.get_args(annotation) if a is not type(None)]
            if len(args) != 1:
                return annotation, meta
            annotation = args[0]
        else:
            return annotation, meta


def _constraints(
    meta: Sequence[Any],
) -> tuple[tuple[float | None, float | None], tuple[bool, bool]]:
    """Lower and upper bounds (and whether each is strict) of constraint metadata."""
    low: float | None = None
    high: float | None = None
    strict = [False, False]
    flat: list[Any] = []
    for m in meta:
        flat += list(m.metadata) if isinstance(m, FieldInfo) else [m]
    for m in flat:
        for attr, side, is_strict in (
            ("ge", 0, False),
            ("gt", 0, True),
            ("le", 1, False),
            ("lt", 1, True),
        ):
            value = getattr(m, attr, None) if isinstance(m, at.BaseMetadata) else None
            if value is None:
                continue
            value = float(value)
            if side == 0 and (low is None or value >= low):
                low, strict[0] = value, is_strict
            elif side == 1 and (high is None or value <= high):
                high, strict[1] = value, is_strict
    return (low, high), (strict[0], strict[1])


def _model_of(
    name: str, field: FieldInfo, data: Mapping[str, Any], owner: type[BaseModel]
) -> type[BaseModel] | None:
    """The config model of a nested section: the field's own, or the registered one of a
    section typed by a registry (the sub-goal selector's parameters)."""
    if name == "subgoal_params":
        from hinav.planning.subgoal import SUBGOALS

        selector = data.get("subgoal") or getattr(owner, "default_subgoal", None)
        return SUBGOALS.config(str(selector)) if selector in SUBGOALS else None
    base, _ = _unwrap(field.annotation)
    return base if isinstance(base, type) and issubclass(base, BaseModel) else None


def _walk(
    model: type[BaseModel], data: Mapping[str, Any], section: str, prefix: tuple[Key, ...]
) -> Iterator[_Leaf]:
    from hinav.planning.critics.base import CRITICS, CriticParams, _model

    if issubclass(model, CriticParams):
        yield from _walk_fields(
            model, {"min_score": model.model_fields["min_score"]}, data, section, prefix
        )
        for critic in CRITICS.names():
            sub = data.get(critic)
            yield from _walk(
                _model(critic), sub if isinstance(sub, Mapping) else {}, section, (*prefix, critic)
            )
        return
    yield from _walk_fields(model, model.model_fields, data, section, prefix)


def _walk_fields(
    model: type[BaseModel],
    fields: Mapping[str, FieldInfo],
    data: Mapping[str, Any],
    section: str,
    prefix: tuple[Key, ...],
) -> Iterator[_Leaf]:
    for name, field in fields.items():
        keys = (*prefix, name)
        dotted = _dotted(section, keys)
        nested = _model_of(name, field, data, model)
        if nested is not None:
            sub = data.get(name)
            yield from _walk(nested, sub if isinstance(sub, Mapping) else {}, section, keys)
            continue
        base, meta = _unwrap(field.annotation)
        extra = field.json_schema_extra if isinstance(field.json_schema_extra, dict) else {}
        found = extra.get(TUNE_KEY)
        tune: Mapping[str, Any] | None = found if isinstance(found, Mapping) else None
        if typing.get_origin(base) is tuple:
            for i, element in enumerate(typing.get_args(base)):
                ebase, emeta = _unwrap(element)
                kind = _numeric_kind(ebase)
                if kind is not None:
                    bounds, strict = _constraints(emeta)
                    yield _Leaf(
                        f"{dotted}[{i}]", section, (*keys, i), kind, field, bounds, strict, tune
                    )
            continue
        if base is bool:
            yield _Leaf(dotted, section, keys, "choice", field, choices=(False, True))
        elif typing.get_origin(base) is Literal:
            yield _Leaf(dotted, section, keys, "choice", field, choices=typing.get_args(base))
        elif (kind := _numeric_kind(base)) is not None:
            bounds, strict = _constraints([*meta, *field.metadata])
            yield _Leaf(dotted, section, keys, kind, field, bounds, strict, tune)


def _numeric_kind(base: Any) -> Literal["float", "int"] | None:
    if base is float:
        return "float"
    if base is int:
        return "int"
    return None


def _dotted(section: str, keys: Sequence[Key]) -> str:
    out = section
    for k in keys:
        out += f"[{k}]" if isinstance(k, int) else f".{k}"
    return out


def section_model(method: Method, section: str) -> type[BaseModel]:
    """The registered config model of the method's planner or controller."""
    from hinav.interfaces.registry import CONTROLLERS, PLANNERS
    from hinav.scenario.stack import load_components

    load_components()
    registry: Any = PLANNERS if section == "planner" else CONTROLLERS
    name = method.planner if section == "planner" else method.controller
    model = registry.config(name)
    if model is None:
        raise InputError(f"{section} {name!r} registers no parameter model to tune", field=OPTION)
    assert isinstance(model, type) and issubclass(model, BaseModel)
    return model


def _params_of(method: Method, section: str) -> Mapping[str, Any]:
    return method.planner_params if section == "planner" else method.controller_params


def catalogue(method: Method) -> list[_Leaf]:
    """Every tunable field of the method's planner and controller, in model order."""
    leaves: list[_Leaf] = []
    for section in SECTIONS:
        leaves += _walk(section_model(method, section), _params_of(method, section), section, ())
    return leaves


# ============================================================================ resolving names


def _pattern(text: str) -> re.Pattern[str]:
    out = ""
    i = 0
    while i < len(text):
        if text.startswith("**", i):
            out, i = out + ".*", i + 2
        elif text[i] == "*":
            out, i = out + r"[^.\[]*", i + 1
        elif text[i] == "?":
            out, i = out + r"[^.\[]", i + 1
        else:
            out, i = out + re.escape(text[i]), i + 1
    return re.compile(out + r"(?:[.\[].*)?")  # a section or a tuple stands for its fields


def _expand_alias(name: str, method: Method) -> list[str]:
    for short, full in ALIASES.items():
        if name == short or name.startswith(short + "["):
            return [full + name[len(short) :]]
    if name == WEIGHTS_ALIAS or name.startswith(WEIGHTS_ALIAS + "."):
        import fnmatch

        critics = scoring_critics(method)
        glob = name[len(WEIGHTS_ALIAS) + 1 :] or "*"
        chosen = [c for c in critics if fnmatch.fnmatchcase(c, glob)]
        if not chosen:
            raise InputError(
                f"{name}: no scoring critic matches (the planner's critics: {', '.join(critics)})",
                field=OPTION,
            )
        return [f"planner.dwa.params.{c}.weight" for c in chosen]
    return [name]


def scoring_critics(method: Method) -> list[str]:
    """The critics that score in the method's DWA (its preset's, or its ``critics`` map);
    a method whose weights are a ``critics`` map has them there, not in ``params``."""
    from hinav.planning.critics import PRESETS

    model = section_model(method, "planner")
    config = validate(model, dict(method.planner_params), prefix="planner")
    critics = getattr(getattr(config, "dwa", None), "critics", None)
    if isinstance(critics, str):
        return list(PRESETS[critics])
    raise InputError(
        f"{WEIGHTS_ALIAS}: method {method.name!r} gives its weights as planner.dwa.critics; "
        "tune planner.dwa.critics.NAME instead",
        field=OPTION,
    )


def _bounds(leaf: _Leaf, given: tuple[float, float, bool] | None) -> tuple[float, float, bool]:
    (lo, hi), (lo_strict, hi_strict) = leaf.bounds, leaf.strict
    if given is not None:
        low, high, log = given
        if (lo is not None and (low < lo or (lo_strict and low == lo))) or (
            hi is not None and (high > hi or (hi_strict and high == hi))
        ):
            raise InputError(
                f"the range {low:g}:{high:g} leaves the field's declared bounds "
                f"[{_fmt(lo)}, {_fmt(hi)}]",
                source=OPTION,
                field=leaf.name,
            )
        return low, high, log
    if leaf.tune is not None:
        return float(leaf.tune["low"]), float(leaf.tune["high"]), bool(leaf.tune.get("log"))
    if lo is None or hi is None or not (math.isfinite(lo) and math.isfinite(hi)):
        side = "lower" if lo is None else "upper"
        raise InputError(
            f"has no finite {side} bound and no tuning range; give one as {leaf.name}=LOW:HIGH",
            source=OPTION,
            field=leaf.name,
        )
    if lo_strict:
        lo = lo + 1 if leaf.kind == "int" else math.nextafter(lo, math.inf)
    if hi_strict:
        hi = hi - 1 if leaf.kind == "int" else math.nextafter(hi, -math.inf)
    return lo, hi, False


def _fmt(x: float | None) -> str:
    return "-inf" if x is None else f"{x:g}"


def _split_range(item: str) -> tuple[str, tuple[float, float, bool] | None]:
    if "=" not in item:
        return item, None
    name, text = (p.strip() for p in item.split("=", 1))
    parts = text.split(":")
    try:
        if len(parts) not in (2, 3) or (len(parts) == 3 and parts[2] != "log"):
            raise ValueError
        low, high = float(parts[0]), float(parts[1])
    except ValueError:
        raise InputError(
            f"the range must be LOW:HIGH or LOW:HIGH:log, got {text!r}", source=OPTION, field=name
        ) from None
    log = len(parts) == 3
    if not (math.isfinite(low) and math.isfinite(high) and low < high) or (log and low <= 0):
        raise InputError(f"bad range {text!r}", source=OPTION, field=name)
    return name, (low, high, log)


def resolve(text: str, method: Method) -> list[Param]:
    """The parameters ``text`` names for ``method`` (module docstring), in the order given.

    Args:
        text: Comma-separated names or globs, each optionally ``NAME=LOW:HIGH[:log]``.
        method: The tuned method (its planner and controller, and its own parameters as
            the defaults).

    Raises:
        InputError: An empty list, a name that matches no field (with the closest names),
            a parameter without finite bounds or range, a bad range.
    """
    items = [p.strip() for p in text.split(",") if p.strip()]
    if not items:
        raise InputError("name at least one parameter", field=OPTION)
    leaves = catalogue(method)
    by_name = {leaf.name: leaf for leaf in leaves}
    parsed = [_split_range(item) for item in items]
    # a range given for one name holds wherever that parameter is matched (a glob too)
    ranges: dict[str, tuple[float, float, bool]] = {}
    for name, given in parsed:
        if given is not None:
            for expanded in _expand_alias(name, method):
                ranges[expanded] = given
    chosen: dict[str, Param] = {}
    for name, _ in parsed:
        if name.split(".")[0].split("[")[0] not in SECTIONS:
            raise InputError("must start with planner. or controller.", source=OPTION, field=name)
        matched: list[_Leaf] = []
        for expanded in _expand_alias(name, method):
            exact = by_name.get(expanded)
            if exact is not None:
                matched.append(exact)
                continue
            rx = _pattern(expanded)
            matched += [x for x in leaves if x.kind != "choice" and rx.fullmatch(x.name)]
        if not matched:
            close = difflib.get_close_matches(name, list(by_name), n=3, cutoff=0.6)
            hint = f" (did you mean {', '.join(close)}?)" if close else ""
            raise InputError(
                f"matches no tunable parameter of {method.planner} + {method.controller}{hint}",
                source=OPTION,
                field=name,
            )
        for leaf in matched:
            if leaf.name not in chosen:
                chosen[leaf.name] = _param(leaf, ranges.get(leaf.name), method)
    return list(chosen.values())


def _param(leaf: _Leaf, given: tuple[float, float, bool] | None, method: Method) -> Param:
    default = default_value(method, leaf.section, leaf.keys)
    description = leaf.field.description or ""
    if leaf.kind == "choice":
        if given is not None:
            raise InputError(
                "takes no range: its values are searched", source=OPTION, field=leaf.name
            )
        return Param(
            leaf.name,
            leaf.section,
            leaf.keys,
            "choice",
            choices=leaf.choices,
            default=default,
            description=description,
        )
    low, high, log = _bounds(leaf, given)
    if leaf.kind == "int":
        low, high = float(math.ceil(low)), float(math.floor(high))
    if not low < high or (log and low <= 0):
        raise InputError(f"empty range [{low:g}, {high:g}]", source=OPTION, field=leaf.name)
    return Param(
        leaf.name,
        leaf.section,
        leaf.keys,
        leaf.kind,
        low,
        high,
        log,
        default=default,
        description=description,
    )


# ============================================================================ values


def _config(method: Method, section: str) -> BaseModel:
    config: BaseModel = validate(
        section_model(method, section), dict(_params_of(method, section)), prefix=section
    )
    return config


def default_value(method: Method, section: str, keys: Sequence[Key]) -> Any:
    """The value the method has at ``keys`` of ``section`` (its parameters, else the model's
    defaults)."""
    from hinav.planning.critics.base import CriticParams

    obj: Any = _config(method, section)
    for key in keys:
        if isinstance(key, int):
            obj = obj[key]
        elif isinstance(obj, CriticParams) and key in obj.sections:
            obj = obj.sections[key]
        else:
            obj = getattr(obj, key)
    return obj.item() if hasattr(obj, "item") else obj


def overlay(
    params: Sequence[Param], values: Mapping[str, Any], method: Method
) -> dict[str, dict[str, Any]]:
    """The ``planner:`` / ``controller:`` parameters that set ``values`` (by parameter
    name), nested as a scenario section holds them (:mod:`hinav.scenario.overlay`); a tuple
    is written whole, its other elements at the method's values."""
    out: dict[str, dict[str, Any]] = {}
    for p in params:
        if p.name not in values:
            continue
        value = values[p.name]
        if p.kind == "int":
            value = int(value)
        elif p.kind == "float":
            value = float(value)
        node = out.setdefault(p.section, {})
        *parents, last = p.keys
        if isinstance(last, int):  # a tuple element: the tuple, whole
            *parents, field = parents
            for key in parents:
                node = node.setdefault(str(key), {})
            current = node.get(str(field))
            if current is None:
                current = list(default_value(method, p.section, p.keys[:-1]))
            current[last] = value
            node[str(field)] = current
            continue
        for key in parents:
            node = node.setdefault(str(key), {})
        node[str(last)] = value
    return out


def check_values(method: Method) -> None:
    """Validate the method's parameters against its models (an :class:`InputError` naming
    the first bad field, e.g. ``lookahead_max must be >= lookahead_min``)."""
    for section in SECTIONS:
        _config(method, section)


__all__ = [
    "ALIASES",
    "WEIGHTS_ALIAS",
    "Param",
    "catalogue",
    "check_values",
    "default_value",
    "overlay",
    "resolve",
    "scoring_critics",
    "section_model",
]
