"""Do the closed form, the reduced model and the planar model rank head designs alike?

Designs: a Latin hypercube (seed :data:`DESIGN_SEED`) over the head's design values motor
torque, clamp pressure, roller diameter and spike height
(:func:`headopt.head.design.apply_design` on ``kesla25rh_like``). Stems: the first
``--stems`` as-harvested oaks of ``studies/reference_delimbing.yaml``'s population (seed
20261213, sweep class 2-4), the same stems for every design. Each design's share of
stems whose first attack stalls and of stems the head cannot process (re-attacks: the
head's 0.5 m back-off, 3 attempts) is taken by

- the closed form per stem (:func:`headopt.opt.stem_stall.stem_stall`),
- the reduced model at 1 ms (the simulated design step's fidelity),
- with ``--planar``, the planar model at 0.25 ms (the verification's fidelity),

and the Spearman rank correlation of the designs' shares between them is printed (and
written as JSON with ``--json``), with a 95 % interval from a paired bootstrap over the
stems (:data:`BOOTSTRAP` resamples of the stems, the same resample for every design and
every model: the spread of ρ that the finite set of stems leaves). Run from the
repository root:

    python bench/rank_agreement.py --designs 16 --stems 24            # closed form, reduced
    python bench/rank_agreement.py --designs 16 --stems 16 --planar   # and planar
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np
from scipy import stats
from scipy.stats import qmc

#: root seed of the designs' Latin hypercube
DESIGN_SEED = 20261224
#: the design values varied and their ranges [SI]
RANGES = {"motor_max_torque": (1000.0, 6000.0), "clamp_pressure": (8e6, 24e6),
          "roller_diameter": (0.25, 0.45), "spike_height": (0.010, 0.030)}
#: the population of studies/reference_delimbing.yaml
POPULATION = {"species": "oak", "seed": 20261213, "sweep_class": "2-4", "levels": 2,
              "harvest": True}
OUTCOMES = ("first_attack_stall", "cannot_process")
#: stem resamples of the bootstrap interval of ρ, and its seed
BOOTSTRAP, BOOTSTRAP_SEED = 2000, 20261224


def designs(n: int, seed: int = DESIGN_SEED) -> list[dict[str, float]]:
    """``n`` designs of a scrambled Latin hypercube over :data:`RANGES` [SI]."""
    u = qmc.LatinHypercube(d=len(RANGES), seed=seed).random(n)
    lo = np.array([r[0] for r in RANGES.values()])
    hi = np.array([r[1] for r in RANGES.values()])
    return [dict(zip(RANGES, lo + row * (hi - lo), strict=True)) for row in u]


def stems(n: int, seed: int | None = None) -> list:
    """The first ``n`` stems of the reference population (or of another ``seed``)."""
    from headopt.trees import generate_population

    p = dict(POPULATION)
    if seed is not None:
        p["seed"] = seed
    return generate_population(p["species"], n, p["seed"], sweep_class=p["sweep_class"],
                               levels=p["levels"], harvest=p["harvest"])


def closed_form_shares(heads, trees, params) -> np.ndarray:
    """Outcomes (designs x stems x :data:`OUTCOMES`, 0/1) by the closed form per stem."""
    from headopt.opt.stem_stall import stem_stall

    out = []
    for h in heads:
        s = stem_stall(h, trees, params=params)
        out.append(np.column_stack([np.asarray(getattr(s, k), dtype=float)
                                    for k in OUTCOMES]))
    return np.array(out)


def simulated_shares(heads, trees, params, *, fidelity: str, dt: float) -> np.ndarray:
    """Outcomes (designs x stems x :data:`OUTCOMES`, 0/1) by the simulator (torque-limited,
    4 m/s)."""
    from headopt.sim import simulate

    out = []
    for h in heads:
        k = np.array([[simulate(h, t, feed_speed=4.0, fidelity=fidelity, dt=dt,
                                params=params).kpis[o] for o in OUTCOMES] for t in trees])
        out.append(k)
    return np.array(out, dtype=float)


def spearman(a: np.ndarray, b: np.ndarray) -> float:
    """Spearman's rho of two rankings (NaN where either is constant)."""
    if np.ptp(a) == 0 or np.ptp(b) == 0:
        return float("nan")
    return float(stats.spearmanr(a, b).statistic)


def spearman_interval(a: np.ndarray, b: np.ndarray, level: float = 0.95) -> list[float]:
    """Paired stem bootstrap interval of ρ between two models' shares.

    ``a``, ``b``: outcomes (designs x stems, 0/1) of one outcome by two models on the same
    stems; each resample draws the stems with replacement, the same for both models and
    every design, and ρ of the resampled shares is taken; the interval is the percentile
    one at ``level`` over the resamples where ρ is defined.
    """
    rng = np.random.default_rng(BOOTSTRAP_SEED)
    n = a.shape[1]
    rho = []
    for _ in range(BOOTSTRAP):
        idx = rng.integers(0, n, n)
        rho.append(spearman(a[:, idx].mean(axis=1), b[:, idx].mean(axis=1)))
    rho = np.array(rho)
    rho = rho[np.isfinite(rho)]
    q = (1 - level) / 2
    return [float(np.quantile(rho, q)), float(np.quantile(rho, 1 - q))]


def _agreement(res: dict, name: str, x: np.ndarray, y: np.ndarray) -> None:
    """ρ and its bootstrap interval of each outcome between two models, into ``res``."""
    for j, o in enumerate(OUTCOMES):
        res[f"spearman_{name}_{o}"] = spearman(x[:, :, j].mean(axis=1),
                                               y[:, :, j].mean(axis=1))
        res[f"interval_{name}_{o}"] = spearman_interval(x[:, :, j], y[:, :, j])


def main(argv=None) -> dict:
    """Measure and print the rank agreement (see the module docstring)."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--designs", type=int, default=16)
    ap.add_argument("--stems", type=int, default=24)
    ap.add_argument("--planar", action="store_true", help="also the planar model, 0.25 ms")
    ap.add_argument("--json", help="write the numbers here")
    args = ap.parse_args(argv)
    from headopt.head.design import apply_design
    from headopt.head.model import load_head
    from headopt.params import load_parameter_set

    params = load_parameter_set("paper_reference")
    base = load_head("kesla25rh_like")
    ds = designs(args.designs)
    heads = [apply_design(base, d) for d in ds]
    trees = stems(args.stems)
    res: dict = {"designs": ds, "stems": args.stems, "population": POPULATION}
    t0 = time.perf_counter()
    cf = closed_form_shares(heads, trees, params)
    res["time_closed_form_s"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    red = simulated_shares(heads, trees, params, fidelity="reduced", dt=1e-3)
    res["time_reduced_s"] = time.perf_counter() - t0
    res["closed_form"], res["reduced"] = cf.mean(axis=1).tolist(), red.mean(axis=1).tolist()
    res["per_stem"] = {"closed_form": cf.astype(int).tolist(), "reduced": red.astype(int).tolist()}
    _agreement(res, "closed_form_reduced", cf, red)
    if args.planar:
        t0 = time.perf_counter()
        pl = simulated_shares(heads, trees, params, fidelity="planar", dt=2.5e-4)
        res["time_planar_s"] = time.perf_counter() - t0
        res["planar"] = pl.mean(axis=1).tolist()
        res["per_stem"]["planar"] = pl.astype(int).tolist()
        _agreement(res, "reduced_planar", red, pl)
        _agreement(res, "closed_form_planar", cf, pl)
    for k, v in res.items():
        if k.startswith(("spearman", "time")):
            print(f"{k}: {v:.3f}" + (" [{:.3f}, {:.3f}]".format(*res[k.replace("spearman",
                                     "interval")]) if k.startswith("spearman") else ""))
    print("shares (first attack, cannot process): closed form | reduced"
          + (" | planar" if args.planar else ""))
    for i in range(len(ds)):
        c, r = res["closed_form"][i], res["reduced"][i]
        row = f"{i:2d} {c[0]:.3f} {c[1]:.3f} | {r[0]:.3f} {r[1]:.3f}"
        if args.planar:
            row += f" | {res['planar'][i][0]:.3f} {res['planar'][i][1]:.3f}"
        print(row)
    if args.json:
        with open(args.json, "w", encoding="utf-8") as fh:
            json.dump(res, fh, indent=1)
    return res


if __name__ == "__main__":
    main()
