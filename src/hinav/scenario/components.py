"""The scenario's ``planner:`` and ``controller:`` sections: a registered name plus that
component's parameters, checked against the component's registered config model."""

from __future__ import annotations

from typing import Any, ClassVar

from pydantic import BaseModel, ConfigDict, ValidationError, model_validator

from hinav.config import Str
from hinav.registry import Registry, relocated


class ComponentSpec(BaseModel):
    """``planner:`` / ``controller:``: a registered name plus that component's parameters.

    When the section names a registered component that registered its config model, the
    parameters are validated against that model here, so a wrong key names its path
    (``planner.dwa.critics``); the component validates them again when it is built.
    """

    model_config = ConfigDict(extra="allow", frozen=True)
    kind: ClassVar[str | None] = None
    """Which registry the name is looked up in (``planner``, ``controller``)."""
    name: Str | None = None

    @property
    def params(self) -> dict[str, Any]:
        return dict(self.model_extra or {})

    @model_validator(mode="after")
    def _params_valid(self) -> ComponentSpec:
        if self.name is None or self.kind is None:
            return self
        from hinav.interfaces.registry import CONTROLLERS, PLANNERS
        from hinav.scenario.stack import load_components

        load_components()
        registry: Registry[Any] = PLANNERS if self.kind == "planner" else CONTROLLERS
        if self.name not in registry:  # the stack refuses it, naming the known ones
            return self
        model = registry.config(self.name)
        if model is not None:
            try:
                model.model_validate(self.params)
            except ValidationError as exc:
                raise relocated(exc) from None
        return self

    @classmethod
    def parameters_of(cls, name: str | None) -> frozenset[str]:
        """The top-level parameters component ``name`` (``None``: the default) takes: its
        registered config model's fields; none for an unknown name or one without a model."""
        from hinav.interfaces.registry import CONTROLLERS, PLANNERS
        from hinav.scenario.stack import DEFAULT_CONTROLLER, DEFAULT_PLANNER, load_components

        load_components()
        if cls.kind == "planner":
            registry: Registry[Any] = PLANNERS
            name = name or DEFAULT_PLANNER
        else:
            registry, name = CONTROLLERS, name or DEFAULT_CONTROLLER
        model = registry.config(name) if name in registry else None
        return frozenset(model.model_fields) if model is not None else frozenset()


class PlannerSpec(ComponentSpec):
    """``planner:``: a registered planner and its parameters."""

    kind = "planner"


class ControllerSpec(ComponentSpec):
    """``controller:``: a registered controller (tracker) and its parameters."""

    kind = "controller"


__all__ = ["ComponentSpec", "ControllerSpec", "PlannerSpec"]
