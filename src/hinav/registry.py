"""Name registries for swappable parts (planners, trackers, critics, suites, ...).

Configs and the CLI name implementations; a registry maps names to factories and refuses
duplicates, so no if/elif factory is needed anywhere. Registering a component may register
its config model too (``config=``): whoever validates a section naming the component (a
scenario's ``planner:``, a DWA's critic parameters, ...) looks the model up here, so adding
a component touches its own file and one registration line only.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from typing import Any, Generic, TypeVar, get_args

from pydantic import BaseModel, ValidationError
from pydantic_core import PydanticCustomError
from pydantic_core.core_schema import ErrorType

from hinav.errors import InputError

T = TypeVar("T")


Loc = tuple[int | str, ...]


def relocated(
    exc: ValidationError, *loc: int | str, where: Callable[[Loc], Loc] | None = None
) -> ValidationError:
    """``exc`` with ``loc`` put in front of every error's location (or each location
    mapped by ``where``).

    Raised inside a pydantic validator, the result keeps the full path of a nested
    section (``dwa.params.obstacle.range``) for :func:`hinav.config.first_error`.
    """
    errors: list[Any] = []
    for err in exc.errors(include_url=False):
        new = where(tuple(err["loc"])) if where is not None else (*loc, *err["loc"])
        item: dict[str, Any] = {"type": err["type"], "loc": new}
        item["input"] = err.get("input")
        if err["type"] not in _KNOWN_TYPES:  # a custom error: keep its message as is
            item["type"] = PydanticCustomError(err["type"], err["msg"])
        elif "ctx" in err:
            item["ctx"] = err["ctx"]
        errors.append(item)
    return ValidationError.from_exception_data(exc.title, errors)


_KNOWN_TYPES = frozenset(get_args(ErrorType))


class Registry(Generic[T]):
    """A mapping from names to objects (usually classes or factories) of one kind.

    Args:
        kind: What the registry holds, for error messages (``"planner"``).
    """

    def __init__(self, kind: str) -> None:
        self.kind = kind
        self._items: dict[str, T] = {}
        self._help: dict[str, str] = {}
        self._configs: dict[str, type[BaseModel]] = {}

    def register(
        self, name: str, *, help: str = "", config: type[BaseModel] | None = None
    ) -> Callable[[T], T]:
        """Decorator that registers ``obj`` under ``name`` (and ``config`` as its parameter
        model); a second use of a name raises."""

        def decorator(obj: T) -> T:
            if name in self._items:
                raise ValueError(f"{self.kind} {name!r} is already registered")
            self._items[name] = obj
            doc = help or (getattr(obj, "__doc__", None) or "").strip().split("\n")[0]
            self._help[name] = doc
            if config is not None:
                self._configs[name] = config
            return obj

        return decorator

    def unregister(self, name: str) -> None:
        """Forget ``name`` (a plug-in unloaded, a test's toy component); unknown: no-op."""
        self._items.pop(name, None)
        self._help.pop(name, None)
        self._configs.pop(name, None)

    def get(self, name: str, *, field: str | None = None) -> T:
        """The object registered as ``name``; an unknown name is an :class:`InputError`."""
        try:
            return self._items[name]
        except KeyError:
            raise InputError(self.unknown(name), field=field) from None

    def unknown(self, name: object) -> str:
        """The one-line message for an unknown name, listing the known ones."""
        known = ", ".join(sorted(self._items)) or "none"
        return f"unknown {self.kind} {name!r} (known: {known})"

    def check(self, name: Any) -> str:
        """``name`` if registered, else a pydantic error (for use inside a validator)."""
        if not isinstance(name, str) or name not in self._items:
            raise PydanticCustomError("unknown_name", self.unknown(name))
        return name

    def config(self, name: str) -> type[BaseModel] | None:
        """The config model registered with ``name`` (``None``: none was given)."""
        self.get(name)
        return self._configs.get(name)

    def validate_config(self, name: str, data: Any, *loc: int | str) -> BaseModel | None:
        """``data`` validated into ``name``'s config model (``None`` without a model).

        For use inside a pydantic validator: an error is re-raised with ``loc`` in front of
        its location, so it names the key's full path.
        """
        model = self.config(name)
        if model is None:
            return None
        if isinstance(data, model):
            return data
        try:
            return model.model_validate(data)
        except ValidationError as exc:
            raise relocated(exc, *loc) from None

    def names(self) -> list[str]:
        return sorted(self._items)

    def help(self, name: str) -> str:
        return self._help.get(name, "")

    def __contains__(self, name: object) -> bool:
        return name in self._items

    def __iter__(self) -> Iterator[str]:
        return iter(sorted(self._items))

    def __len__(self) -> int:
        return len(self._items)
