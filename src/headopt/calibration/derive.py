"""Per-test quantities from the records, through the force laws (never re-derived here).

* gripping test: sigma_perp = F_s / sum A_t(h), h = measured penetration - crush;
* feeding test: sigma_par = F_e,max / sum A_f(h), F_e,max = max drive torque / lever arm;
* cutting curve point: the regressors (A_xeq, A_zeq, L_eq) of F(p) (paper Eq. 3-4).

A record that a rule rejects is kept in an exclusion list with its file, row and reason;
nothing is dropped silently.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from headopt.calibration.records import RecordError, RecordProblem, RecordTable
from headopt.errors import did_you_mean
from headopt.laws.delimbing import (
    KnifeGeometry,
    branch_section_axes,
    cut_area_x,
    cut_area_z,
    equivalent_edge_length,
)
from headopt.laws.feeding import RollerGeometry, roller_contact_areas

__all__ = [
    "Exclusion",
    "roller_of",
    "spike_type_label",
    "derive_stress_perpendicular",
    "derive_stress_parallel",
    "knives_from_table",
    "cutting_regressors",
    "unknown_knives",
    "robust_outliers",
    "OUTLIER_Z",
]

OUTLIER_Z = 4.0  # robust z-score beyond which a test is excluded as an outlier


@dataclass(frozen=True)
class Exclusion:
    """A record left out of a fit, and why."""

    file: str
    row: int
    record: str
    quantity: str
    rule: str
    reason: str


def roller_of(rec) -> RollerGeometry:
    """The roller of one gripping/feeding record (SI fields)."""
    return RollerGeometry(
        diameter=float(rec["roller_diameter"]),
        width=float(rec["roller_width"]),
        rows=int(rec["rows"]),
        spikes_per_row_odd=int(rec["spikes_per_row_odd"]),
        spikes_per_row_even=int(rec["spikes_per_row_even"]),
        phase=float(rec["phase"]),
        spike_diameter=float(rec["spike_diameter"]),
        spike_height=float(rec["spike_height"]),
        front_cut_angle=float(rec["front_cut_angle"]),
        back_cut_angle=float(rec["back_cut_angle"]),
    )


def spike_type_label(diameter: float, height: float) -> str:
    """``"20x14"`` from a spike diameter and height [m]."""
    return f"{diameter * 1e3:.0f}x{height * 1e3:.0f}"


def _factor_columns(frame: pd.DataFrame) -> pd.DataFrame:
    out = pd.DataFrame(index=frame.index)
    out["roller_diameter_mm"] = np.round(frame["roller_diameter"] * 1e3).astype(int)
    out["debarked"] = np.where(frame["debarked"], "yes", "no")
    out["rows"] = frame["rows"].astype(int)
    out["spike_pattern"] = [f"{min(a, b)}/{max(a, b)}"
                            for a, b in zip(frame["spikes_per_row_even"],
                                            frame["spikes_per_row_odd"], strict=True)]
    out["spike_type"] = [spike_type_label(d, h) for d, h in zip(frame["spike_diameter"],
                                                                frame["spike_height"],
                                                                strict=True)]
    ratio = frame["phase"] * frame["rows"] / np.pi
    out["phase"] = [f"{r:.3g}pi/Nr" if r > 1e-9 else "0" for r in ratio]
    return out


def _depth_areas(table: RecordTable, quantity: str, exclusions: list[Exclusion]):
    frame = table.frame
    depth = np.asarray(frame["penetration"] - frame["crush"], dtype=float)
    sum_t = np.full(len(frame), np.nan)
    sum_f = np.full(len(frame), np.nan)
    ok = np.zeros(len(frame), dtype=bool)
    for i, (_, rec) in enumerate(frame.iterrows()):
        h = depth[i]
        hs = float(rec["spike_height"])
        if not 0.0 < h <= hs:
            exclusions.append(Exclusion(
                str(table.path), int(rec["row"]), str(rec["test_id"]), quantity,
                "depth_range",
                f"corrected depth {h * 1e3:.3g} mm (penetration - crush) is outside "
                f"(0, {hs * 1e3:.3g} mm], the spike height"))
            continue
        at, af = roller_contact_areas(h, float(rec["trunk_diameter"]), roller_of(rec))
        sum_t[i], sum_f[i] = float(at), float(af)
        ok[i] = True
    return depth, sum_t, sum_f, ok


def robust_outliers(values: np.ndarray, z: float = OUTLIER_Z) -> np.ndarray:
    """Mask of values whose robust z-score ``|x - median| / (1.4826 MAD)`` exceeds z.

    Parameters
    ----------
    values : numpy.ndarray
        Sample [any unit].
    z : float
        Threshold [-].

    Returns
    -------
    numpy.ndarray
        Boolean mask, True for outliers.
    """
    v = np.asarray(values, dtype=float)
    med = np.median(v)
    mad = 1.4826 * np.median(np.abs(v - med))
    if mad == 0:
        return np.zeros(v.shape, dtype=bool)
    return np.abs(v - med) / mad > z


def _finish(table: RecordTable, quantity: str, value: np.ndarray, ok: np.ndarray,
            extra: dict, exclusions: list[Exclusion], outlier_z: float) -> pd.DataFrame:
    frame = table.frame
    out = pd.concat([frame[["row", "test_id", "trial"]], _factor_columns(frame)], axis=1)
    for k, v in extra.items():
        out[k] = v
    out[quantity] = value
    out["included"] = ok
    idx = np.flatnonzero(ok)
    mask = robust_outliers(value[idx], outlier_z)
    med = np.median(value[idx])
    for j in idx[mask]:
        rec = frame.iloc[j]
        exclusions.append(Exclusion(
            str(table.path), int(rec["row"]), str(rec["test_id"]), quantity, "outlier",
            f"{quantity} = {value[j] / 1e6:.4g} MPa is more than {outlier_z:g} robust "
            f"standard deviations from the median {med / 1e6:.4g} MPa"))
        out.loc[out.index[j], "included"] = False
    return out


def derive_stress_perpendicular(table: RecordTable, exclusions: list[Exclusion],
                                outlier_z: float = OUTLIER_Z) -> pd.DataFrame:
    """sigma_perp of every gripping test.

    Parameters
    ----------
    table : RecordTable
        Gripping records (schema ``gripping``).
    exclusions : list of Exclusion
        Appended with every test a rule leaves out.
    outlier_z : float
        Robust z-score threshold of the outlier rule [-].

    Returns
    -------
    pandas.DataFrame
        One row per test: factor levels, ``depth`` [m], ``sum_transverse_area`` [m^2],
        ``stress_perpendicular`` [Pa] and ``included``.
    """
    depth, sum_t, _, ok = _depth_areas(table, "stress_perpendicular", exclusions)
    value = np.asarray(table.frame["clamp_force"], dtype=float) / np.where(ok, sum_t, 1.0)
    value = np.where(ok, value, np.nan)
    return _finish(table, "stress_perpendicular", value, ok,
                   {"depth": depth, "sum_transverse_area": sum_t}, exclusions, outlier_z)


def derive_stress_parallel(table: RecordTable, exclusions: list[Exclusion],
                           outlier_z: float = OUTLIER_Z) -> pd.DataFrame:
    """sigma_par of every feeding test.

    Parameters
    ----------
    table : RecordTable
        Feeding records (schema ``feeding``).
    exclusions : list of Exclusion
        Appended with every test a rule leaves out.
    outlier_z : float
        Robust z-score threshold of the outlier rule [-].

    Returns
    -------
    pandas.DataFrame
        One row per test: factor levels, ``depth`` [m], ``feed_force`` [N],
        ``sum_frontal_area`` [m^2], ``stress_parallel`` [Pa] and ``included``.
    """
    depth, _, sum_f, ok = _depth_areas(table, "stress_parallel", exclusions)
    feed = np.asarray(table.frame["max_drive_torque"] / table.frame["lever_arm"], dtype=float)
    value = np.where(ok, feed / np.where(ok, sum_f, 1.0), np.nan)
    return _finish(table, "stress_parallel", value, ok,
                   {"depth": depth, "feed_force": feed, "sum_frontal_area": sum_f},
                   exclusions, outlier_z)


def knives_from_table(table: RecordTable) -> dict[str, KnifeGeometry]:
    """Knife geometries by name from a ``knives`` table."""
    out = {}
    for _, rec in table.frame.iterrows():
        fields = {c.name: float(rec[c.name]) for c in table.schema.columns if c.kind == "float"}
        out[str(rec["knife"])] = KnifeGeometry(**fields)
    return out


def unknown_knives(table: RecordTable, knives) -> list[RecordProblem]:
    """Problems of the cutting records naming a knife that is not in ``knives`` (names)."""
    problems = []
    for _, rec in table.frame.iterrows():
        if rec["knife"] not in knives:
            problems.append(RecordProblem(str(table.path), int(rec["row"]), "knife",
                                          f"knife {rec['knife']!r} is not in the knives "
                                          f"table{did_you_mean(str(rec['knife']), knives)}"))
    return problems


def cutting_regressors(table: RecordTable, knives: dict[str, KnifeGeometry],
                       exclusions: list[Exclusion]) -> pd.DataFrame:
    """Regressors of F(p) for every curve point.

    Parameters
    ----------
    table : RecordTable
        Cutting records (schema ``cutting``).
    knives : dict
        Knife geometries by name.
    exclusions : list of Exclusion
        Appended with every point beyond severing (p > Phi_par).

    Returns
    -------
    pandas.DataFrame
        The records plus ``axis_parallel``, ``axis_perpendicular`` [m], ``area_x``,
        ``area_z`` [m^2], ``edge_length`` [m] and ``included``.

    Raises
    ------
    ValueError
        If a curve names a knife missing from the knives table (file, row, column).
    """
    frame = table.frame.copy()
    problems = unknown_knives(table, knives)
    if problems:
        raise RecordError(problems)
    n = len(frame)
    cols = {k: np.full(n, np.nan) for k in ("axis_parallel", "axis_perpendicular", "area_x",
                                            "area_z", "edge_length")}
    ok = np.ones(n, dtype=bool)
    for _, grp in frame.groupby("curve_id", sort=False):
        rec = grp.iloc[0]
        a_par, a_perp = branch_section_axes(float(rec["branch_diameter"]),
                                            float(rec["insertion_angle"]))
        a_par, a_perp = float(a_par), float(a_perp)
        pos = frame.index.get_indexer(grp.index)
        p = np.asarray(grp["penetration"], dtype=float)
        beyond = p > a_par
        for j in np.flatnonzero(beyond):
            r = grp.iloc[j]
            exclusions.append(Exclusion(
                str(table.path), int(r["row"]), str(r["curve_id"]), "cutting_force",
                "beyond_severing",
                f"penetration {p[j] * 1e3:.4g} mm exceeds the section's long axis "
                f"{a_par * 1e3:.4g} mm: the branch is already severed"))
        ok[pos[beyond]] = False
        pc = np.minimum(p, a_par)
        knife = knives[str(rec["knife"])]
        cols["axis_parallel"][pos] = a_par
        cols["axis_perpendicular"][pos] = a_perp
        cols["area_x"][pos] = np.asarray(cut_area_x(pc, a_par, a_perp), dtype=float)
        cols["area_z"][pos] = np.asarray(cut_area_z(pc, a_par, a_perp, knife), dtype=float)
        cols["edge_length"][pos] = np.asarray(equivalent_edge_length(pc, a_par, a_perp),
                                              dtype=float)
    for k, v in cols.items():
        frame[k] = v
    frame["included"] = ok
    return frame
