"""A registry of strategy classes chosen by name (mission planners, guard policies).

Each class says its own ``name``; :meth:`Registry.register` adds it (as a class decorator) and
:meth:`Registry.lookup` finds it, refusing an unknown name with the choices.
"""

from __future__ import annotations

from typing import Any, Generic, TypeVar

from .errors import InputError

T = TypeVar("T", bound=type)


class Registry(dict[str, T], Generic[T]):
    """Classes by name, in the order they were registered. ``what`` names the kind of thing in
    errors (``"planner"``), ``parameter`` the parameter that chose it."""

    def __init__(self, what: str, parameter: str) -> None:
        super().__init__()
        self.what, self.parameter = what, parameter

    def register(self, cls: T) -> T:
        """Add ``cls`` under ``cls.name``; returns it, so that it works as a decorator."""
        self[cls.name] = cls
        return cls

    def lookup(self, name: Any) -> T:
        """The class registered as ``name``; InputError naming the choices otherwise."""
        if name not in self:
            raise InputError(f"unknown {self.what} {name!r}; choose from {', '.join(self)}",
                             self.parameter)
        return self[name]
