"""Generate the stand-in test campaign of src/headopt/data/experiments/ (GENERATED, not measured).

The source paper published no raw data, only means (sigma_perp 22.14 MPa, sigma_par
24.14 MPa, Table 2). This script makes records with that truth so the calibration
pipeline has something realistic to run on. Every assumption is a constant below and is
listed in src/headopt/data/experiments/README.md. Run from the repository root::

    python scripts/generate_campaign.py            # rewrites the CSV files
    python scripts/generate_campaign.py --out DIR  # writes elsewhere

Same seed -> byte-identical files. The force laws come from headopt.laws (one
definition): the generator computes the contact areas and cutting regressors with the
same functions the calibration inverts.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np
import pandas as pd
from scipy import stats

from headopt.calibration.records import CUTTING, FEEDING, GRIPPING, KNIVES, write_records
from headopt.laws.delimbing import (
    KnifeGeometry,
    branch_section_axes,
    cutting_coefficients,
    cutting_force,
)
from headopt.laws.feeding import RollerGeometry, roller_contact_areas
from headopt.params import load_parameter_set

SEED = 20261213
# the campaign ships with the package data
HERE = Path(__file__).resolve().parents[1] / "src" / "headopt" / "data" / "experiments"

# --- Table 1 factors (levels chosen: the two ends of 150-350 mm) -------------------
ROLLER_DIAMETERS_MM = (150.0, 350.0)
DEBARKED = (False, True)
ROWS = (24, 48)
PATTERNS = ((5, 4), (5, 6))  # (odd rows n_a, even rows n_b): "4/5" and "5/6"
SPIKE_TYPES_MM = ((16.0, 14.0), (20.0, 14.0), (22.0, 14.0))
PHASE_STEPS = (0, 1, 2)  # phase = step * pi / N_r
TRIALS = (1, 2)
ROLLER_WIDTH_MM = 200.0
FRONT_CUT_DEG, BACK_CUT_DEG = 30.0, 60.0  # assumed spike cut angles (all types)
TRUNK_DIAMETER_MM = (250.0, 350.0)  # uniform range of the test logs
REFERENCE_DEPTH_MM = (4.0, 10.0)  # uniform range of the depth reached by a test

# --- truth: factor effects on the strengths (multiplicative, mean 1 over the design) -
EFFECT_PERP_DEBARKED = {True: 1.06, False: 0.94}  # bark is softer than wood
EFFECT_PERP_SPIKE = {16.0: 1.04, 20.0: 1.00, 22.0: 0.96}  # indenter size effect
EFFECT_PAR_DEBARKED = {True: 1.05, False: 0.95}

# --- measurement model --------------------------------------------------------------
FORCE_NOISE_REL = 0.005  # load cell / torque transducer, 0.5 % of reading (1 sd)
TORQUE_NOISE_REL = 0.01  # drive torque from hydraulic pressure, 1 %
DEPTH_NOISE_MM = 0.05  # roller displacement transducer
CRUSH_NOISE_MM = 0.03  # inductive plunging-core sensor
CRUSH_STIFFNESS_KN_PER_MM = {False: 18.0, True: 28.0}  # trunk crush: bark on / debarked

# --- cutting campaign ----------------------------------------------------------------
BRANCH_DIAMETERS_MM = (20.0, 30.0, 40.0, 50.0)
INSERTION_ANGLES_DEG = (30.0, 45.0, 60.0, 90.0)
CUTTING_SPEEDS = (0.05, 3.0)  # slow bench and rapid (pendulum) bench [m/s], no effect
CUT_REPLICATES = 2
POINTS_PER_CURVE = 40
POINTS_AFTER_SEVERING = 2
MOISTURE_RANGE = (0.14, 0.95)  # branch moisture ratio T_H (oven-dry), uniform, LHS
CUT_FORCE_NOISE_N = 80.0  # load cell of the cutting bench (1 sd)
CUT_DEPTH_NOISE_MM = 0.02
DRY_TO_GREEN = 51.3 / 24.5  # white oak compression parallel, Wood Handbook Table 5-3a
# curve-to-curve spread of the k's: every curve cuts its own branch, whose k's at T_ref
# are the Table 2 means times (1 + CoV z), z independent standard normal per k and per
# curve (plain random draws: the branches of a campaign are a random sample of the
# population, not stratified). The paper gives no spread; the CoVs are borrowed from
# Wood Handbook Table 5-6 (an assumption): friction on the faces (k_Sx) that of shear
# parallel, the edge effect normal to the feed (k_Sz) that of compression parallel (as
# the UQ fallback does), the fibre incision (k_L) that of the modulus of rupture.
K_SPREAD_PROPERTY = {"cutting_coefficient_x": "shear_parallel",
                     "cutting_coefficient_z": "compression_parallel",
                     "cutting_coefficient_edge": "modulus_of_rupture"}
K_NAMES = tuple(K_SPREAD_PROPERTY)
KNIVES_SPEC = {
    "plain_8mm": dict(clearance_angle=5.0, sharpness_angle=25.0, rake_angle=60.0,
                      implantation_angle=10.0, oblique_angle=0.0, thickness=8.0,
                      rib_pitch=0.0, rib_width=0.0, rib_thickness=0.0, width=120.0,
                      length=150.0),
    "ribbed_4mm": dict(clearance_angle=5.0, sharpness_angle=25.0, rake_angle=60.0,
                       implantation_angle=10.0, oblique_angle=0.0, thickness=4.0,
                       rib_pitch=20.0, rib_width=6.0, rib_thickness=10.0, width=120.0,
                       length=150.0),
}


def _lhs_normal(rng: np.random.Generator, n: int) -> np.ndarray:
    """Standard-normal scores stratified in n equal-probability bins, shuffled."""
    u = (rng.permutation(n) + rng.uniform(size=n)) / n
    return stats.norm.ppf(u)


def _lhs_uniform(rng: np.random.Generator, n: int, lo: float, hi: float) -> np.ndarray:
    u = (rng.permutation(n) + rng.uniform(size=n)) / n
    return lo + (hi - lo) * u


def _configurations() -> list[dict]:
    out = []
    for d in ROLLER_DIAMETERS_MM:
        for deb in DEBARKED:
            for rows in ROWS:
                for n_odd, n_even in PATTERNS:
                    for phi_s, h_s in SPIKE_TYPES_MM:
                        for step in PHASE_STEPS:
                            for trial in TRIALS:
                                out.append(dict(roller_diameter=d, debarked=deb, rows=rows,
                                                spikes_per_row_odd=n_odd,
                                                spikes_per_row_even=n_even,
                                                spike_diameter=phi_s, spike_height=h_s,
                                                phase=step * 180.0 / rows, trial=trial))
    return out


def _roller(cfg: dict) -> RollerGeometry:
    return RollerGeometry(
        diameter=cfg["roller_diameter"] * 1e-3, width=ROLLER_WIDTH_MM * 1e-3,
        rows=cfg["rows"], spikes_per_row_odd=cfg["spikes_per_row_odd"],
        spikes_per_row_even=cfg["spikes_per_row_even"], phase=math.radians(cfg["phase"]),
        spike_diameter=cfg["spike_diameter"] * 1e-3, spike_height=cfg["spike_height"] * 1e-3,
        front_cut_angle=math.radians(FRONT_CUT_DEG), back_cut_angle=math.radians(BACK_CUT_DEG))


def _roller_campaign(kind: str, rng: np.random.Generator, truth: dict) -> pd.DataFrame:
    cfgs = _configurations()
    n = len(cfgs)
    eps_perp = _lhs_normal(rng, n)
    eps_par = _lhs_normal(rng, n)
    h0 = _lhs_uniform(rng, n, *REFERENCE_DEPTH_MM) * 1e-3
    trunk = _lhs_uniform(rng, n, *TRUNK_DIAMETER_MM) * 1e-3
    noise = rng.standard_normal((n, 4))
    rows = []
    for i, cfg in enumerate(cfgs):
        roller = _roller(cfg)
        at, af = roller_contact_areas(h0[i], trunk[i], roller)
        s_perp = (truth["stress_perpendicular"] * EFFECT_PERP_DEBARKED[cfg["debarked"]]
                  * EFFECT_PERP_SPIKE[cfg["spike_diameter"]]
                  * (1 + truth["cov_perpendicular"] * eps_perp[i]))
        clamp = s_perp * float(at)
        crush = clamp / (CRUSH_STIFFNESS_KN_PER_MM[cfg["debarked"]] * 1e6)
        rec = dict(cfg, test_id=f"{kind[0].upper()}{i + 1:03d}", species="oak",
                   roller_width=ROLLER_WIDTH_MM, front_cut_angle=FRONT_CUT_DEG,
                   back_cut_angle=BACK_CUT_DEG, trunk_diameter=trunk[i] * 1e3,
                   clamp_force=clamp * (1 + FORCE_NOISE_REL * noise[i, 0]) * 1e-3,
                   penetration=(h0[i] + crush) * 1e3 + DEPTH_NOISE_MM * noise[i, 1],
                   crush=max(crush * 1e3 + CRUSH_NOISE_MM * noise[i, 2], 0.0))
        if kind == "feeding":
            s_par = (truth["stress_parallel"] * EFFECT_PAR_DEBARKED[cfg["debarked"]]
                     * (1 + truth["cov_parallel"] * eps_par[i]))
            feed = s_par * float(af)
            lever = roller.diameter / 2 + roller.spike_height - h0[i] / 2
            rec["max_drive_torque"] = feed * lever * (1 + TORQUE_NOISE_REL * noise[i, 3])
            rec["lever_arm"] = lever * 1e3
        rows.append(rec)
    return pd.DataFrame(rows)


def _inject_roller_faults(frame: pd.DataFrame, kind: str) -> pd.DataFrame:
    """Append faulty repeats (trial 3) that the calibration's rules must exclude."""
    extra = []
    if kind == "gripping":
        a = frame.iloc[10].copy()
        a["trial"], a["test_id"] = 3, "G289"
        a["penetration"] = a["penetration"] + 12.0  # displacement sensor slipped (+12 mm)
        b = frame.iloc[100].copy()
        b["trial"], b["test_id"] = 3, "G290"
        b["clamp_force"] = b["clamp_force"] * 4.0  # force logged on the wrong range
        extra = [a, b]
    else:
        c = frame.iloc[50].copy()
        c["trial"], c["test_id"] = 3, "F289"
        c["max_drive_torque"] = c["max_drive_torque"] * 3.5  # pressure spike at stick-slip
        extra = [c]
    return pd.concat([frame, pd.DataFrame(extra)], ignore_index=True)


def _knives() -> tuple[pd.DataFrame, dict[str, KnifeGeometry]]:
    rows, geo = [], {}
    for name, spec in KNIVES_SPEC.items():
        rows.append(dict(knife=name, **spec))
        si = {k: (math.radians(v) if k.endswith("angle") else v * 1e-3) for k, v in spec.items()}
        geo[name] = KnifeGeometry(**si)
    return pd.DataFrame(rows), geo


def cutting_truth() -> tuple[dict, dict[str, float]]:
    """The generator's truth of the cutting campaign.

    Returns
    -------
    truth_params : dict
        Mean k's at T_ref [Pa, Pa, N/m] (paper Table 2) and the moisture law.
    spread_cov : dict
        Curve-to-curve coefficient of variation of each k [-] (Wood Handbook Table 5-6).
    """
    ref = load_parameter_set("paper_reference")
    wh = load_parameter_set("wood_handbook_green")
    truth_params = {
        "cutting_coefficient_x": ref["cutting_coefficient_x"],
        "cutting_coefficient_z": ref["cutting_coefficient_z"],
        "cutting_coefficient_edge": ref["cutting_coefficient_edge"],
        "reference_moisture_ratio": ref["reference_moisture_ratio"],
        "dry_to_green_ratio": DRY_TO_GREEN,
        "fibre_saturation_moisture": wh["species.white_oak.fibre_saturation_moisture"],
    }
    cv = wh.group("coefficient_of_variation")
    return truth_params, {k: float(cv[prop]) for k, prop in K_SPREAD_PROPERTY.items()}


def cutting_campaign(rng: np.random.Generator, spread_rng: np.random.Generator,
                     truth_params: dict, spread_cov: dict[str, float], *,
                     points_per_curve: int = POINTS_PER_CURVE,
                     replicates: int = CUT_REPLICATES
                     ) -> tuple[pd.DataFrame, pd.DataFrame, pd.DataFrame]:
    """Force-penetration curves, each on its own branch (file units: mm, deg, kN).

    Parameters
    ----------
    rng : numpy.random.Generator
        Moisture ratios and measurement noise.
    spread_rng : numpy.random.Generator
        The branches' k's (one standard-normal score per k and curve).
    truth_params : dict
        Mean k's and moisture law (:func:`cutting_truth`).
    spread_cov : dict
        Curve-to-curve CoV of each k [-].
    points_per_curve : int
        Points before severing per curve.
    replicates : int
        Curves per (diameter, angle, knife) cell.

    Returns
    -------
    curves : pandas.DataFrame
        The records (schema ``cutting``, file units).
    knives : pandas.DataFrame
        The knives (schema ``knives``, file units).
    branches : pandas.DataFrame
        Per curve: ``curve_id``, ``moisture_ratio`` and the branch's k's at T_ref (SI).
    """
    knives_frame, knives = _knives()
    specs = []
    for d in BRANCH_DIAMETERS_MM:
        for ang in INSERTION_ANGLES_DEG:
            for knife in knives:
                for rep in range(replicates):
                    specs.append((d, ang, knife, CUTTING_SPEEDS[rep % len(CUTTING_SPEEDS)]))
    n = len(specs)
    moisture = _lhs_uniform(rng, n, *MOISTURE_RANGE)
    scores = spread_rng.standard_normal((n, len(K_NAMES)))
    mean_k = np.array([truth_params[k] for k in K_NAMES])
    cov_k = np.array([spread_cov[k] for k in K_NAMES])
    branch_k = mean_k * (1.0 + cov_k * scores)
    if np.any(branch_k <= 0):
        raise RuntimeError("generated a non-positive branch k; lower the spread")
    rows, branches = [], []
    for i, (d, ang, knife, speed) in enumerate(specs):
        a_par, a_perp = branch_section_axes(d * 1e-3, math.radians(ang))
        a_par, a_perp = float(a_par), float(a_perp)
        branch_params = dict(truth_params, **dict(zip(K_NAMES, branch_k[i], strict=True)))
        coeff = cutting_coefficients(moisture[i], branch_params)
        p_true = np.linspace(0.03, 0.98, points_per_curve) * a_par
        force = np.asarray(cutting_force(p_true, a_par, a_perp, knives[knife], coeff),
                           dtype=float)
        force = force + CUT_FORCE_NOISE_N * rng.standard_normal(p_true.size)
        p_meas = p_true + CUT_DEPTH_NOISE_MM * 1e-3 * rng.standard_normal(p_true.size)
        after = a_par * (1.0 + 0.05 * np.arange(1, POINTS_AFTER_SEVERING + 1))
        p_all = np.concatenate([p_meas, after])
        f_all = np.concatenate([force, np.abs(CUT_FORCE_NOISE_N
                                              * rng.standard_normal(after.size))])
        if np.any(f_all < 0):
            raise RuntimeError("generated a negative cutting force; lower the noise")
        cid = f"C{i + 1:03d}"
        t_h = round(float(moisture[i]), 4)
        branches.append({"curve_id": cid, "moisture_ratio": t_h,
                         **dict(zip(K_NAMES, branch_k[i], strict=True))})
        for p, f in zip(p_all, f_all, strict=True):
            rows.append(dict(curve_id=cid, species="oak", knife=knife,
                             branch_diameter=d, insertion_angle=ang, cutting_speed=speed,
                             moisture_ratio=t_h, penetration=p * 1e3, force=f * 1e-3))
    return pd.DataFrame(rows), knives_frame, pd.DataFrame(branches)


CUTTING_UNITS = dict(branch_diameter="mm", insertion_angle="deg", cutting_speed="m/s",
                     moisture_ratio="1", penetration="mm", force="kN")
KNIFE_UNITS = {k: ("deg" if k.endswith("angle") else "mm") for k in KNIVES_SPEC["plain_8mm"]}


def _comment(kind: str, what: str) -> list[str]:
    return [
        f"GENERATED stand-in for the paper's {kind} campaign: NOT measured data.",
        f"Made by scripts/generate_campaign.py, seed {SEED}; {what}",
        "Assumptions (truth, spread, factor effects, noise, injected faults): "
        "src/headopt/data/experiments/README.md.",
    ]


def generate(out_dir: Path = HERE, seed: int = SEED) -> dict[str, Path]:
    """Write the four campaign CSV files into ``out_dir``; return their paths."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    ref = load_parameter_set("paper_reference")
    wh = load_parameter_set("wood_handbook_green")
    truth = {
        "stress_perpendicular": ref["stress_perpendicular"],
        "stress_parallel": ref["stress_parallel"],
        "cov_perpendicular": wh["coefficient_of_variation.compression_perpendicular"],
        "cov_parallel": wh["coefficient_of_variation.compression_parallel"],
    }
    truth_params, spread_cov = cutting_truth()
    # the first three streams are those of the campaign before the k spread was added
    # (SeedSequence children do not depend on how many are spawned): the roller records,
    # the moisture ratios and the noise are unchanged, the fourth draws the branches' k's
    grip_rng, feed_rng, cut_rng, spread_rng = (
        np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(4))
    roller_units = dict(roller_diameter="mm", roller_width="mm", spike_diameter="mm",
                        spike_height="mm", front_cut_angle="deg", back_cut_angle="deg",
                        phase="deg", trunk_diameter="mm", clamp_force="kN",
                        penetration="mm", crush="mm")
    paths = {}
    grip = _inject_roller_faults(_roller_campaign("gripping", grip_rng, truth), "gripping")
    paths["gripping"] = out_dir / "gripping_tests.csv"
    write_records(paths["gripping"], GRIPPING, grip, roller_units,
                  _comment("gripping", "full factorial of Table 1, 2 trials each, plus 2 "
                           "faulty repeats (trial 3)."))
    feed = _inject_roller_faults(_roller_campaign("feeding", feed_rng, truth), "feeding")
    paths["feeding"] = out_dir / "feeding_tests.csv"
    write_records(paths["feeding"], FEEDING, feed,
                  dict(roller_units, max_drive_torque="N*m", lever_arm="mm"),
                  _comment("feeding", "factorial of Table 1, 2 trials each, plus 1 faulty "
                           "repeat (trial 3)."))
    curves, knives, branches = cutting_campaign(cut_rng, spread_rng, truth_params, spread_cov)
    paths["cutting"] = out_dir / "cutting_curves.csv"
    spread_text = ", ".join(f"{k.split('_')[-1]} {spread_cov[k]:.0%}" for k in K_NAMES)
    write_records(paths["cutting"], CUTTING, curves, CUTTING_UNITS,
                  _comment("cutting", "force-penetration curves over branch diameter, "
                           "insertion angle, knife and moisture; each curve a branch of its "
                           f"own, k's spread curve to curve (CoV {spread_text})."))
    paths["knives"] = out_dir / "knives.csv"
    write_records(paths["knives"], KNIVES, knives, KNIFE_UNITS,
                  _comment("knife", "the two knives of the stand-in cutting bench."))
    paths["branches"] = out_dir / "cutting_branches_truth.csv"
    with open(paths["branches"], "w", encoding="utf-8", newline="") as fh:
        fh.write("# GENERATED: the k's at T_ref each generated curve's branch was given "
                 "(the truth the calibration does not see). Not measured data.\n"
                 f"# Made by scripts/generate_campaign.py, seed {seed}; SI units "
                 "(Pa, Pa, N/m).\n")
        branches.to_csv(fh, index=False, float_format="%.6g")
    return paths


def main() -> None:
    """Command-line entry: write the campaign."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=HERE)
    parser.add_argument("--seed", type=int, default=SEED)
    args = parser.parse_args()
    for kind, path in generate(args.out, args.seed).items():
        print(f"{kind}: {path}")


if __name__ == "__main__":
    main()
