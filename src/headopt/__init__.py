"""headopt: design optimisation and uncertainty quantification of harvester heads."""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("headopt")
except PackageNotFoundError:  # pragma: no cover - running from a source tree
    __version__ = "0.0.0+unknown"

__all__ = ["__version__"]
