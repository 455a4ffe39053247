"""The paper's reported figures, read once from ``headopt/data/reference/paper_figures.yaml``.

Each figure has the KPI it is compared with, a relation (``>``, ``~``, ``=``, ``range``), its
value in SI (converted from the file's units once, here), the text the report shows and
its citation. The simulation report, its figures and the simulation study kind's summary
read them from :func:`paper_figures`; no figure of the paper is written anywhere else.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import yaml

from headopt.errors import InputError, UnknownNameError
from headopt.params import data_dir, parse_quantity

__all__ = ["PaperFigure", "paper_figures", "paper_figure", "paper_figures_file"]

_RELATIONS = (">", "~", "=", "range")
_FIELDS = ("relation", "value", "unit", "text", "citation", "low")


@dataclass(frozen=True)
class PaperFigure:
    """One reported figure.

    Attributes
    ----------
    key : str
        The KPI (or quantity) it is compared with, e.g. ``peak_power_kW``.
    relation : str
        ``">"`` (the paper's value is a lower bound), ``"~"`` (about), ``"="`` or
        ``"range"`` (``low`` to ``value``).
    value : float
        The figure in SI (W, N·m, ...).
    low : float or None
        The lower end of a range, in SI.
    text : str
        How the report quotes it.
    citation : str
        Where it is from.
    """

    key: str
    relation: str
    value: float
    low: float | None
    text: str
    citation: str

    def in_kpi_unit(self) -> float:
        """The value in the unit its KPI name states (``_kW`` -> kW, ``_Nm`` -> N·m)."""
        return self.value / 1e3 if self.key.endswith("_kW") else self.value


def paper_figures_file():
    """The data file of the paper's figures."""
    return data_dir() / "reference" / "paper_figures.yaml"


@functools.lru_cache(maxsize=4)
def _load(path_text: str) -> dict[str, PaperFigure]:
    try:
        with open(path_text, encoding="utf-8") as f:
            doc = yaml.safe_load(f)
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as exc:
        raise InputError(f"{path_text}: cannot read the paper's figures: {exc}") from exc
    cites = doc.get("citations", {})
    out = {}
    for key, entry in doc.get("figures", {}).items():
        where = f"{path_text}: figures.{key}"
        unknown = [k for k in entry if k not in _FIELDS]
        if unknown:
            raise UnknownNameError(f"field of {where}", unknown[0], _FIELDS)
        if entry["relation"] not in _RELATIONS:
            raise UnknownNameError(f"relation of {where}", entry["relation"], _RELATIONS)
        if entry["citation"] not in cites:
            raise UnknownNameError(f"citation of {where}", entry["citation"], list(cites))
        unit = str(entry["unit"])
        value = parse_quantity(entry["value"], unit, where=f"{where}.value")
        low = (parse_quantity(entry["low"], unit, where=f"{where}.low")
               if "low" in entry else None)
        out[key] = PaperFigure(key, entry["relation"], value, low, str(entry["text"]),
                               " ".join(str(cites[entry["citation"]]).split()))
    return out


def paper_figures(path=None) -> dict[str, PaperFigure]:
    """Every reported figure by key (read once per file)."""
    return _load(str(path or paper_figures_file()))


def paper_figure(key: str) -> PaperFigure:
    """One reported figure; an unknown key names the closest one."""
    figures = paper_figures()
    if key not in figures:
        raise UnknownNameError("paper figure", key, list(figures))
    return figures[key]
