"""A field given now or made on its first read: one descriptor for every such field.

A result's tables (:mod:`headopt.sim.result`) and a cutting table's energy and peak
(:mod:`headopt.sim.core.cutting`) may be given in place as a :class:`Pending` value,
which the first read makes and keeps; a value set later replaces it.
"""

from __future__ import annotations

import abc
from typing import Any

__all__ = ["Pending", "MadeOnRead"]


class Pending(abc.ABC):
    """A field's value not made yet; :meth:`made` makes it (each kind says how)."""

    __slots__ = ()

    @abc.abstractmethod
    def made(self, name: str) -> Any:
        """The value of the field ``name`` this stands for."""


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
