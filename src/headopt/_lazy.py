"""Public names of a package loaded on first use (PEP 562).

A package ``__init__`` that re-exports names from costly submodules writes::

    __getattr__, __dir__ = lazy_exports(__name__, {"simulate": "headopt.sim.api", ...})

so importing the package (or a light submodule of it) imports none of them; the first
``package.simulate`` or ``from package import simulate`` imports its module and keeps the
value in the package's namespace. Imports nothing of headopt.
"""

from __future__ import annotations

import importlib
import sys
from collections.abc import Callable, Mapping
from typing import Any

__all__ = ["lazy_exports"]


def lazy_exports(package: str, names: Mapping[str, str]
                 ) -> tuple[Callable[[str], Any], Callable[[], list[str]]]:
    """The module ``__getattr__`` and ``__dir__`` of a package with lazy public names.

    Parameters
    ----------
    package : str
        The package's ``__name__``.
    names : Mapping[str, str]
        Public name -> the module that defines it.

    Returns
    -------
    tuple
        ``(__getattr__, __dir__)`` to assign at the package's top level. ``__getattr__``
        also imports a submodule named like the attribute; any other name raises
        ``AttributeError``.
    """
    names = dict(names)

    def __getattr__(name: str) -> Any:
        namespace = vars(sys.modules[package])
        if name in names:
            value = getattr(importlib.import_module(names[name]), name)
            namespace[name] = value
            return value
        try:
            return importlib.import_module(f"{package}.{name}")
        except ModuleNotFoundError as exc:
            if exc.name != f"{package}.{name}":
                raise
        raise AttributeError(f"module {package!r} has no attribute {name!r}")

    def __dir__() -> list[str]:
        return sorted(set(vars(sys.modules[package])) | set(names))

    return __getattr__, __dir__
