"""Parameter overlays: a YAML file of ``planner:`` and ``controller:`` sections merged onto
a stack's parameters (``hinav run --params FILE``, ``hinav bench --params FILE``; ``hinav
tune`` writes its best parameters as one, ``DIR/best.yaml``).

A section is spelled as in a scenario: an optional ``name`` (the component it is for) and
that component's parameters, nested as its config model nests them::

    planner:
      name: improved-dwa
      dwa: {params: {obstacle: {weight: 0.31}}}
    controller:
      name: adaptive-mpc
      state_weights: [1.2, 0.8, 0.8]

Merging is deep: a mapping is merged key by key into the parameters already in effect
(the scenario's section, or a benchmark method's own), any other value replaces the one
there. The merged parameters are validated by the component's model when the stack is
built, so a wrong key names its path.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path as FsPath
from typing import TYPE_CHECKING, Any

from hinav.errors import InputError
from hinav.io.yamlio import read_yaml

if TYPE_CHECKING:
    from hinav.scenario.spec import Scenario

SECTIONS = ("planner", "controller")


@dataclass(frozen=True)
class Overlay:
    """A parameter overlay.

    Attributes:
        planner: The planner section's parameters (without ``name``).
        controller: The controller section's parameters (without ``name``).
        planner_name: The planner the overlay is for, or ``None`` (any).
        controller_name: The controller the overlay is for, or ``None`` (any).
        source: The file it was read from.
    """

    planner: Mapping[str, Any] = field(default_factory=dict)
    controller: Mapping[str, Any] = field(default_factory=dict)
    planner_name: str | None = None
    controller_name: str | None = None
    source: str | None = None

    def params(self, section: str) -> Mapping[str, Any]:
        """The parameters of ``section`` (``planner`` or ``controller``)."""
        return self.planner if section == "planner" else self.controller

    def name(self, section: str) -> str | None:
        """The component ``section`` is for, or ``None``."""
        return self.planner_name if section == "planner" else self.controller_name


def deep_merge(base: Mapping[str, Any], update: Mapping[str, Any]) -> dict[str, Any]:
    """``base`` with ``update`` merged in: mappings key by key, other values replaced."""
    out = dict(base)
    for key, value in update.items():
        if isinstance(value, Mapping) and isinstance(out.get(key), Mapping):
            out[key] = deep_merge(out[key], value)
        else:
            out[key] = value
    return out


def parse_overlay(data: Any, source: str | FsPath | None = None) -> Overlay:
    """An :class:`Overlay` from parsed YAML.

    Raises:
        InputError: Not a mapping, a key other than ``planner`` / ``controller``, a section
            that is not a mapping, or a ``name`` that is not a string.
    """
    if not isinstance(data, dict):
        raise InputError(
            "a parameter overlay must be a mapping of planner:/controller:", source=source
        )
    unknown = [k for k in data if k not in SECTIONS]
    if unknown:
        raise InputError(
            "unknown key (an overlay holds planner: and controller:)",
            source=source,
            field=str(unknown[0]),
        )
    parts: dict[str, Any] = {"source": None if source is None else str(source)}
    for section in SECTIONS:
        body = data.get(section) or {}
        if not isinstance(body, dict):
            raise InputError("must be a mapping of parameters", source=source, field=section)
        body = dict(body)
        name = body.pop("name", None)
        if name is not None and not isinstance(name, str):
            raise InputError("must be a component name", source=source, field=f"{section}.name")
        parts[section] = body
        parts[f"{section}_name"] = name
    return Overlay(**parts)


def load_overlay(path: str | FsPath) -> Overlay:
    """Read a parameter overlay file (module docstring).

    Raises:
        InputError: A missing or malformed file (one line naming it and the field).
    """
    p = FsPath(path)
    if not p.is_file():
        raise InputError("file not found", source=p)
    return parse_overlay(read_yaml(p), source=p)


def merged_params(
    overlay: Overlay, section: str, chosen: str, params: Mapping[str, Any]
) -> dict[str, Any]:
    """``params`` of component ``chosen`` with the overlay's ``section`` merged in.

    Raises:
        InputError: The overlay's section names another component than ``chosen``.
    """
    named = overlay.name(section)
    if named is not None and named != chosen:
        raise InputError(
            f"is for {section} {named!r}, not {chosen!r} (give --{section} {named})",
            source=overlay.source,
            field=f"{section}.name",
        )
    return deep_merge(params, overlay.params(section))


def stack_params(
    scenario: Scenario,
    overlay: Overlay,
    *,
    planner: str | None = None,
    controller: str | None = None,
) -> tuple[str, str, dict[str, Any], dict[str, Any]]:
    """The stack of ``scenario`` with ``overlay`` applied: the planner and controller names
    (an option given, else the overlay's, else the scenario's, else the default) and their
    parameters (the scenario's section when it is for that component, the overlay merged in).

    Raises:
        InputError: An overlay section for another component than the one chosen.
    """
    from hinav.scenario.stack import chosen_names

    p_name, c_name = chosen_names(
        scenario, planner or overlay.planner_name, controller or overlay.controller_name
    )
    out: list[dict[str, Any]] = []
    for section, spec, chosen in (
        ("planner", scenario.spec.planner, p_name),
        ("controller", scenario.spec.controller, c_name),
    ):
        own = spec.params if spec.name in (None, chosen) else {}
        out.append(merged_params(overlay, section, chosen, own))
    return p_name, c_name, out[0], out[1]


__all__ = [
    "Overlay",
    "deep_merge",
    "load_overlay",
    "merged_params",
    "parse_overlay",
    "stack_params",
]
