"""A field given now or made on its first read: one descriptor for every such field.

A result's tables (:mod:`headopt.sim.result`) and a cutting table's energy and peak
(:mod:`headopt.sim.core.cutting`) may be given in place as a :class:`Pending` value,
which the first read makes and keeps; a value set later replaces it.
"""

from __future__ import annotations

from typing import Any

__all__ = ["Pending", "MadeOnRead"]


class Pending:
    """A field's value not made yet; :meth:`made` makes it."""

    __slots__ = ()

    def made(self, name: str) -> Any:  # pragma: no cover - every kind defines it
        """The value of the field ``name`` this stands for."""
        raise NotImplementedError


class MadeOnRead:
    """A data descriptor: the instance's own value, made on the first read while pending."""

    def __init__(self, name: str) -> None:
        self.name = name

    def __get__(self, obj: Any, owner: Any = None) -> Any:
        if obj is None:
            return self
        try:
            value = obj.__dict__[self.name]
        except KeyError:
            raise AttributeError(self.name) from None
        if isinstance(value, Pending):
            value = obj.__dict__[self.name] = value.made(self.name)
        return value

    def __set__(self, obj: Any, value: Any) -> None:
        obj.__dict__[self.name] = value
