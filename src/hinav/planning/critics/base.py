"""The critic protocol, its config base, its input record and the critic registry.

Each critic owns a config model (:class:`CriticConfig`: its weight and its constants),
registered with it (``@CRITICS.register(name, config=Model)``). :class:`CriticParams`
composes them: one section per registered critic, each validated by the critic's own
model, so a wrong key names its full path (``planner.dwa.params.obstacle.range``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar, Protocol, TypeVar

from pydantic import Field, SerializeAsAny, ValidationError, model_validator
from pydantic_core import InitErrorDetails, PydanticCustomError

from hinav._types import FloatArray
from hinav.config import Config, NonNegFloat, tune_range
from hinav.registry import Loc, Registry, relocated


class CriticConfig(Config):
    """Base of a critic's parameters: its weight in the sum (eq. 5 / eq. 11) and constants.

    ``flat_keys`` maps the flat spellings of ``dwa.params`` that name this critic's
    constants (``obstacle_range``) onto its own fields (``range``); both are accepted.
    """

    weight: NonNegFloat = Field(
        1.0,
        description="Weight of the critic when a preset switches it on [-].",
        json_schema_extra=tune_range(0.0, 1.0),
    )
    flat_keys: ClassVar[dict[str, str]] = {}


C = TypeVar("C", bound=CriticConfig)

SECTIONS = "sections"
"""The key :class:`CriticParams` keeps its validated sections under (its own dump)."""


class CriticParams(Config):
    """Constants of the critics (SPEC section 5): ``min_score`` plus one section per
    registered critic, keyed by its name (``obstacle: {range: 1.5}``); a critic's
    constants may also be given flat (``obstacle_range: 1.5``)."""

    min_score: NonNegFloat = Field(0.0, description="Scores below this are clipped to it [-].")
    sections: dict[str, SerializeAsAny[CriticConfig]] = Field(default_factory=dict)

    @model_validator(mode="before")
    @classmethod
    def _compose(cls, data: Any) -> Any:
        if not isinstance(data, dict):
            return data
        flat = {
            key: (name, field) for name in CRITICS for key, field in _model(name).flat_keys.items()
        }
        raw: dict[str, dict[str, Any]] = {}
        spelled: dict[tuple[str, str], str] = {}  # (critic, field) -> the flat key given
        given: dict[tuple[str, str], str] = {}  # (critic, field) -> how it was spelled
        errors: list[InitErrorDetails] = []
        out: dict[str, Any] = {}
        for key, value in data.items():
            if key == "min_score":
                out[key] = value
            elif key == SECTIONS and isinstance(value, dict):
                for name, section in value.items():
                    raw.setdefault(str(name), {}).update(_as_dict(section))
            elif isinstance(key, str) and key in CRITICS:
                if not isinstance(value, dict | CriticConfig):
                    errors.append({"type": "dict_type", "loc": (key,), "input": value})
                    continue
                for field, v in _as_dict(value).items():
                    if (key, field) in given:
                        errors.append(_twice(key, f"{key}.{field}", given[key, field], v))
                    raw.setdefault(key, {})[field] = v
                    given[key, field] = f"{key}.{field}"
            elif isinstance(key, str) and key in flat:
                name, field = flat[key]
                if (name, field) in given:
                    errors.append(_twice(key, f"{name}.{field}", given[name, field], value))
                raw.setdefault(name, {})[field] = value
                spelled[name, field] = given[name, field] = key
            else:
                errors.append({"type": "extra_forbidden", "loc": (key,), "input": value})
        if errors:
            raise ValidationError.from_exception_data(cls.__name__, errors)
        sections: dict[str, CriticConfig] = {}
        for name in CRITICS:
            model = _model(name)
            section = raw.get(name, {})
            try:
                sections[name] = model.model_validate(section)
            except ValidationError as exc:
                raise _located(exc, name, spelled) from None
        for name in raw:
            if name not in CRITICS:
                raise ValidationError.from_exception_data(
                    cls.__name__, [{"type": "extra_forbidden", "loc": (name,), "input": raw[name]}]
                )
        out[SECTIONS] = sections
        return out

    def __getattr__(self, name: str) -> Any:
        """A critic's constant by its flat spelling (``obstacle_range``), read-only."""
        if not name.startswith("_"):
            sections = self.__dict__.get(SECTIONS, {})
            for section in sections.values():
                field = type(section).flat_keys.get(name)
                if field is not None:
                    return getattr(section, field)
        raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")

    def section(self, name: str, model: type[C]) -> C:
        """Critic ``name``'s validated parameters, as its model ``model``."""
        found = self.sections.get(name)
        if not isinstance(found, model):
            raise TypeError(f"critic {name!r} has no {model.__name__} section")
        return found


def _model(name: str) -> type[CriticConfig]:
    model = CRITICS.config(name)
    if model is None:
        return CriticConfig
    if not issubclass(model, CriticConfig):
        raise TypeError(f"critic {name!r}: its config must derive from CriticConfig")
    return model


def _as_dict(value: Any) -> dict[str, Any]:
    if isinstance(value, CriticConfig):
        return {k: getattr(value, k) for k in value.model_fields_set}
    return dict(value) if isinstance(value, dict) else {}


def _twice(key: str, what: str, other: str, value: Any) -> InitErrorDetails:
    error = PydanticCustomError("given_twice", f"{what} is given twice (also as {other})")
    return {"type": error, "loc": (key,), "input": value}


def _located(
    exc: ValidationError, name: str, spelled: dict[tuple[str, str], str]
) -> ValidationError:
    """``exc`` of critic ``name``'s section, located where the user wrote the key: under
    the critic's name, or at the flat spelling when that was used."""

    def where(loc: Loc) -> Loc:
        flat = spelled.get((name, str(loc[0]))) if loc else None
        return (flat, *loc[1:]) if flat else (name, *loc)

    return relocated(exc, where=where)


@dataclass(frozen=True)
class CriticInput:
    """What every critic may look at, for ``K`` candidates.

    Attributes:
        trajectories: ``(K, T + 1, 3)`` rolled-out poses [m, m, rad].
        controls: ``(K, 2)`` the sampled (v [m/s], omega [rad/s]).
        target: ``(2,)`` the local target (sub-goal) [m].
        clearance: ``(K,)`` smallest footprint-to-obstacle distance along each trajectory [m].
        arc_free: ``(K,)`` free distance along each candidate's arc before the footprint comes
            closer than the margin to an obstacle [m] (the arc's length when none).
        curvature_epsilon: Resolved varsigma of curcon [1/m].
        last_command: ``(2,)`` the command chosen in the previous cycle.
        params: The critics' constants; each critic reads its own section.
    """

    trajectories: FloatArray
    controls: FloatArray
    target: FloatArray
    clearance: FloatArray
    arc_free: FloatArray
    last_command: FloatArray
    params: CriticParams
    curvature_epsilon: float


class Critic(Protocol):
    """Scores candidate trajectories; higher is better, non-negative, shape ``(K,)``."""

    name: str

    def score(self, data: CriticInput) -> FloatArray: ...


CRITICS: Registry[type[Critic]] = Registry("critic")
