"""Flexuosity: random sweep and crook of the trunk centreline, and the graders' metric.

The Weber-Penn curvature (``0Curve``, ``0CurveV``) bends the trunk in one plane per
segment. Hardwood trunks also sweep (long, gentle bows) and crook (short, abrupt bends)
in every direction. :func:`flexuosity_displacement` draws a horizontal displacement
field ``d(z)`` of height ``z`` with a *degree of flexuosity* (roughly the sweep it gives,
in cm per m), made of

* sweep: a few sine bows per lateral axis, mode ``m`` with half-wavelength ``H/m`` and
  amplitude ``N(0, 1) * degree/100 * (H/m) * 0.5``;
* crook: Poisson(``crook_rate_per_m * H``) dog-legs, each a smooth lateral step of
  ``N(0, 1) * degree/100 * crook_length_m * 2`` over ``crook_length_m`` in a random azimuth.

:func:`sweep_cm_per_m` measures sweep as log graders do (largest deviation from the
chord, in cm per metre of bend length, bends split at inflection points), in every
direction around the chord. The metric is positively homogeneous of degree 1 in the
lateral deviation, which lets the generator scale a trunk into a requested sweep class
exactly (``headopt.trees.generator``).

References
----------
German / Bavarian hardwood log grading practice (RVR, Rahmenvereinbarung für den
Rohholzhandel in Deutschland, 2015): sweep ("Krümmung") in cm/m, classes ≤ 2, 2-4, > 4.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from headopt.errors import InputError

__all__ = [
    "Flexuosity",
    "SWEEP_CLASSES",
    "parse_sweep_class",
    "flexuosity_displacement",
    "sweep_cm_per_m",
    "sweep_of_lateral",
    "draw_sweep_target",
]

# named classes [cm/m]: (low, high); draws stay a margin inside each class
SWEEP_CLASSES: dict[str, tuple[float, float]] = {
    "<=2": (0.0, 2.0),
    "2-4": (2.0, 4.0),
    ">4": (4.0, np.inf),
}
_OPEN_TOP = 8.0  # highest target drawn for the open class "> 4" [cm/m]


@dataclass(frozen=True)
class Flexuosity:
    """Degree and shape of the random trunk flexuosity.

    Attributes
    ----------
    degree : float
        Degree of flexuosity [-], about the sweep produced in cm/m; 0 = none.
    crook_rate_per_m : float
        Mean number of crooks per metre of trunk [1/m].
    crook_length_m : float
        Length over which a crook turns [m].
    sweep_modes : int
        Number of sine bows per lateral axis [-].
    """

    degree: float = 1.0
    crook_rate_per_m: float = 0.08
    crook_length_m: float = 0.8
    sweep_modes: int = 3

    def __post_init__(self) -> None:
        problems = []
        if not np.isfinite(self.degree) or self.degree < 0:
            problems.append(f"degree: expected >= 0, got {self.degree!r}")
        if not np.isfinite(self.crook_rate_per_m) or self.crook_rate_per_m < 0:
            problems.append(f"crook_rate_per_m: expected >= 0 [1/m], got "
                            f"{self.crook_rate_per_m!r}")
        if not np.isfinite(self.crook_length_m) or self.crook_length_m <= 0:
            problems.append(f"crook_length_m: expected > 0 [m], got {self.crook_length_m!r}")
        if int(self.sweep_modes) != self.sweep_modes or self.sweep_modes < 0:
            problems.append(f"sweep_modes: expected an integer >= 0, got {self.sweep_modes!r}")
        if problems:
            raise ValueError("Flexuosity: " + "; ".join(problems))

    def to_dict(self) -> dict:
        """Plain record for JSON."""
        return asdict(self)


def parse_sweep_class(value) -> tuple[float, float]:
    """Read a sweep class: a name of :data:`SWEEP_CLASSES` or a ``(low, high)`` pair [cm/m].

    Parameters
    ----------
    value : str or tuple
        ``"<=2"``, ``"2-4"``, ``">4"`` (spaces and ``≤`` accepted) or ``(low, high)``.

    Returns
    -------
    tuple of float
        ``(low, high)`` [cm/m]; ``high`` may be ``inf``.
    """
    if isinstance(value, str):
        key = value.replace(" ", "").replace("≤", "<=").replace("–", "-").replace("cm/m", "")
        if key in SWEEP_CLASSES:
            return SWEEP_CLASSES[key]
        if "-" in key and not key.startswith("-"):
            lo, hi = key.split("-", 1)
            try:
                return parse_sweep_class((float(lo), float(hi)))
            except ValueError:
                pass
        raise InputError(f"sweep_class: expected one of {sorted(SWEEP_CLASSES)} or 'low-high' "
                         f"in cm/m, got {value!r}")
    try:
        lo, hi = (float(v) for v in value)
    except (TypeError, ValueError):
        raise InputError(f"sweep_class: expected a class name or (low, high) in cm/m, "
                         f"got {value!r}") from None
    if not (0.0 <= lo < hi):
        raise InputError(f"sweep_class: expected 0 <= low < high [cm/m], got {value!r}")
    return lo, hi


def draw_sweep_target(sweep_class, rng: np.random.Generator) -> float:
    """Draw a sweep value [cm/m] uniformly inside a class, 5 % of its width from its ends."""
    lo, hi = parse_sweep_class(sweep_class)
    top = hi if np.isfinite(hi) else max(_OPEN_TOP, 2.0 * lo)
    margin = 0.05 * (top - lo)
    return float(rng.uniform(lo + margin, top - margin))


def flexuosity_displacement(z: np.ndarray, height: float, flex: Flexuosity,
                            rng: np.random.Generator) -> np.ndarray:
    """Horizontal displacement of the trunk centreline at heights ``z`` [m].

    Parameters
    ----------
    z : numpy.ndarray
        Heights (or arc lengths) along the trunk [m].
    height : float
        Trunk length the bows are fitted to [m].
    flex : Flexuosity
        Degree and shape.
    rng : numpy.random.Generator
        Source of the draws (the same number of draws whatever ``degree``).

    Returns
    -------
    numpy.ndarray
        ``(len(z), 2)`` displacement in x and y [m], zero at ``z = 0``.
    """
    z = np.asarray(z, dtype=float)
    out = np.zeros((z.size, 2))
    scale = flex.degree / 100.0
    modes = int(flex.sweep_modes)
    amp = rng.standard_normal((modes, 2))
    phase = rng.uniform(0.0, 2.0 * np.pi, (modes, 2))
    if modes:  # every mode's term at once, added mode after mode
        m = np.arange(1, modes + 1)
        a = 0.5 * scale * (height / m)[:, None] * amp  # (modes, 2)
        arg = (np.pi * m)[None, :, None] * z[:, None, None] / height + phase[None]
        terms = a[None] * (np.sin(arg) - np.sin(phase)[None])
        for k in range(modes):
            out += terms[:, k]
    n_crook = int(rng.poisson(flex.crook_rate_per_m * height))
    where = rng.uniform(0.1 * height, 0.9 * height, n_crook)
    azim = rng.uniform(0.0, 2.0 * np.pi, n_crook)
    size = 2.0 * scale * flex.crook_length_m * rng.standard_normal(n_crook)
    if n_crook:  # every crook's smooth step at once, added crook after crook
        t = np.minimum(np.maximum((z[None, :] - where[:, None]) / flex.crook_length_m + 0.5,
                                  0.0), 1.0)
        step = t * t * (3.0 - 2.0 * t)
        unit = np.stack([np.cos(azim), np.sin(azim)], axis=1)
        for k in range(n_crook):
            out += size[k] * step[k][:, None] * unit[k]
    return out


def _lateral_coordinates(points: np.ndarray, step: float) -> tuple[np.ndarray, np.ndarray]:
    p = np.asarray(points, dtype=float)
    if p.ndim != 2 or p.shape[1] != 3 or p.shape[0] < 3:
        raise ValueError(f"points: expected an (n>=3, 3) array [m], got shape {p.shape}")
    if not np.all(np.isfinite(p)):
        raise ValueError("points: contains NaN or inf")
    chord = p[-1] - p[0]
    length = float(np.linalg.norm(chord))
    if length <= 0:
        raise ValueError("points: the first and last points coincide (no chord)")
    axis = chord / length
    rel = p - p[0]
    zc = rel @ axis
    lateral = rel - np.outer(zc, axis)
    # e1 = axis x helper, e2 = axis x e1, written out (as numpy.cross computes them)
    ax, ay, az = axis.tolist()
    if abs(ax) < 0.9:  # helper (1, 0, 0)
        e1 = np.array([0.0 * ay - 0.0 * az, az * 1.0 - ax * 0.0, ax * 0.0 - ay * 1.0])
    else:  # helper (0, 1, 0)
        e1 = np.array([ay * 0.0 - az * 1.0, az * 0.0 - ax * 0.0, ax * 1.0 - ay * 0.0])
    e1 /= np.linalg.norm(e1)
    bx, by, bz = e1.tolist()
    e2 = np.array([ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx])
    order = np.argsort(zc, kind="stable")
    zs = zc[order]
    n = max(int(np.ceil(length / step)) + 1, 3)
    grid = np.linspace(0.0, length, n)
    w = np.column_stack([np.interp(grid, zs, (lateral @ e)[order]) for e in (e1, e2)])
    return grid, w


def _smoothed(w: np.ndarray, win: int) -> np.ndarray:
    """Moving average of each row of ``w`` over ``win`` samples, edges held.

    The window's terms are added one after another in index order, each times ``1/win``:
    the same operations, in the same order, as ``numpy.convolve`` of the edge-padded
    row with ``numpy.ones(win) / win`` for windows shorter than 16 samples (the
    regression tests check bit-identity), for every row at once.
    """
    n = w.shape[1]
    before, after = win // 2, win - 1 - win // 2
    pad = np.concatenate([np.repeat(w[:, :1], before, axis=1), w,
                          np.repeat(w[:, -1:], after, axis=1)], axis=1)
    weighted = pad * (np.ones(win) / win)[0]
    out = weighted[:, :n].copy()
    for i in range(1, win):
        out += weighted[:, i:i + n]
    return out


def _split_candidates(ws: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Inflection candidates of every row: (row, node index) pairs, in order.

    A candidate lies between two successive second differences of opposite signs,
    ignoring second differences below 1e-6 of the row's largest.
    """
    d1 = ws[:, 1:] - ws[:, :-1]
    d2 = d1[:, 1:] - d1[:, :-1]  # numpy.diff(ws, 2)
    if d2.shape[1] == 0:
        return np.zeros(0, dtype=int), np.zeros(0, dtype=int)
    mag = np.abs(d2)
    m = d2.shape[1]
    flat = np.flatnonzero(mag > 1e-6 * mag.max(axis=1, keepdims=True))  # none in a 0 row
    row = flat // m
    up = d2.ravel()[flat] > 0
    turn = np.nonzero((row[1:] == row[:-1]) & (up[1:] != up[:-1]))[0]
    return row[turn + 1], (flat[turn] + flat[turn + 1]) // 2 + 1 - row[turn + 1] * m


def _sweep_columns(z: np.ndarray, w: np.ndarray, min_bend_m: float, smoothing_m: float,
                   *, want_bends: bool = False):
    """Sweep of every column of ``w`` [cm/m]: the core of :func:`sweep_of_lateral`."""
    n, ncol = w.shape
    w = np.ascontiguousarray(w.T)  # one row per direction
    h = z[1] - z[0]
    win = max(int(round(smoothing_m / h)), 1)
    if win > 1 and n > win:
        if win < 16:
            ws = _smoothed(w, win)
        else:  # long windows: numpy.convolve itself (BLAS sums long windows blockwise)
            kernel = np.ones(win) / win
            ws = np.vstack([
                np.convolve(np.pad(w[j], (win // 2, win - 1 - win // 2), mode="edge"),
                            kernel, mode="valid") for j in range(ncol)])
    else:
        ws = w
    last = n - 1
    cols, ks = _split_candidates(ws)
    room = (z[last] - z[ks]) >= min_bend_m  # a split must leave a whole bend above it
    cols, ks = cols[room], ks[room]
    zk = z[ks].tolist()
    zc = [float(z[0])] * ncol  # position of each row's last split
    chosen = np.zeros(ks.size, dtype=bool)
    for i, (col, zi) in enumerate(zip(cols.tolist(), zk, strict=True)):
        if zi - zc[col] >= min_bend_m:
            chosen[i] = True
            zc[col] = zi
    # split points of every row, row by row: 0, the chosen inflections, last
    pcol = np.concatenate([np.arange(ncol), cols[chosen], np.arange(ncol)])
    pidx = np.concatenate([np.zeros(ncol, dtype=int), ks[chosen], np.full(ncol, last)])
    order = np.lexsort((pidx, pcol))
    pcol, pidx = pcol[order], pidx[order]
    same = pcol[1:] == pcol[:-1]
    a, b, c = pidx[:-1][same], pidx[1:][same], pcol[1:][same]
    keep = (z[b] - z[a]) > 0
    a, b, c = a[keep], b[keep], c[keep]
    best = np.zeros(ncol)
    if a.size:
        # every node of every bend, bend after bend; its deviation from the bend's chord
        length = z[b] - z[a]
        count = b - a + 1
        starts = np.cumsum(count) - count
        node = np.arange(int(starts[-1] + count[-1])) - np.repeat(starts - a, count)
        wa, wb = w[c, a], w[c, b]
        chord = (np.repeat(wa, count) + np.repeat(wb - wa, count)
                 * (z[node] - np.repeat(z[a], count)) / np.repeat(length, count))
        here = w.ravel()[np.repeat(c * n, count) + node]
        dev = np.maximum.reduceat(np.abs(here - chord), starts)
        np.maximum.at(best, c, 100.0 * dev / length)
    if not want_bends:
        return best, None
    bends: list[list[tuple[float, float]]] = [[] for _ in range(ncol)]
    for za, zb, ci in zip(z[a].tolist(), z[b].tolist(), c.tolist(), strict=True):
        bends[ci].append((za, zb))
    return best, bends


def sweep_of_lateral(z: np.ndarray, w: np.ndarray, *, min_bend_m: float = 1.0,
                     smoothing_m: float = 0.5) -> tuple[float, list[tuple[float, float]]]:
    """Sweep of a one-directional lateral offset ``w(z)`` [cm/m] and its bends.

    Bends are split at the inflection points of ``w`` (sign changes of its second
    derivative, after a moving average over ``smoothing_m``); inflections closer than
    ``min_bend_m`` to the previous split are dropped. Each bend's sweep is its largest
    distance from its own chord over its length.

    Parameters
    ----------
    z : numpy.ndarray
        Uniformly spaced positions along the chord [m], at least 3, increasing.
    w : numpy.ndarray
        Lateral offsets [m], one per position, finite.
    min_bend_m : float
        Shortest bend counted [m].
    smoothing_m : float
        Window of the moving average used to find inflections [m].

    Returns
    -------
    sweep : float
        Largest bend sweep [cm/m].
    bends : list of (start, end)
        The bends [m].
    """
    z = np.asarray(z, float)
    w = np.asarray(w, float)
    if z.ndim != 1 or z.size < 3 or w.shape != z.shape:
        raise ValueError(f"sweep_of_lateral: expected z and w of the same length >= 3 "
                         f"[m], got shapes {z.shape} and {w.shape}")
    if not (np.all(np.isfinite(z)) and np.all(np.isfinite(w))):
        raise ValueError("sweep_of_lateral: z or w contains NaN or inf")
    if not z[1] > z[0]:
        raise ValueError(f"sweep_of_lateral: z must increase, got z[0]={z[0]!r}, "
                         f"z[1]={z[1]!r}")
    best, bends = _sweep_columns(z, w[:, None], min_bend_m, smoothing_m, want_bends=True)
    return float(best[0]), bends[0]


def sweep_cm_per_m(points: np.ndarray, *, step_m: float = 0.05, directions: int = 18,
                   min_bend_m: float = 1.0, smoothing_m: float = 0.5) -> float:
    """Sweep of a centreline as log graders measure it [cm/m].

    The centreline is expressed as lateral offsets from its chord (first to last point),
    resampled every ``step_m`` along the chord, and projected on ``directions`` directions
    around the chord; in each direction the offsets are cut into bends at inflection
    points (:func:`sweep_of_lateral`) and the largest deviation of a bend from its chord,
    over the bend's length, is the sweep. The result is the maximum over directions and
    bends (directions every 10 degrees under-read a planar bend by at most 1 - cos 5°,
    0.4 %).

    Parameters
    ----------
    points : numpy.ndarray
        ``(n, 3)`` centreline from the butt up [m].
    step_m : float
        Resampling step along the chord [m].
    directions : int
        Number of directions over 180 degrees [-].
    min_bend_m : float
        Shortest bend counted [m].
    smoothing_m : float
        Window used to locate inflections [m].

    Returns
    -------
    float
        Sweep [cm/m].
    """
    if isinstance(directions, bool) or int(directions) != directions or directions < 1:
        raise ValueError(f"directions: expected a positive integer, got {directions!r}")
    z, w = _lateral_coordinates(points, step_m)
    phi = np.pi * np.arange(directions) / directions
    proj = w @ np.vstack([np.cos(phi), np.sin(phi)])
    best, _ = _sweep_columns(z, proj, min_bend_m, smoothing_m)
    return float(best.max())
