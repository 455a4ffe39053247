"""``headopt calibrate DIR --out OUTDIR``: records to the calibrated parameter set."""

from __future__ import annotations

import argparse
import shlex
from pathlib import Path

__all__ = ["register", "run_calibrate"]


def run_calibrate(args: argparse.Namespace) -> int:
    """Run the calibration and print where everything went."""
    # the CLI imports every command module at start-up: the pipeline (pandas, SciPy,
    # PyYAML, the laws) is loaded only when this command runs
    from headopt.calibration.pipeline import calibrate

    command = "headopt calibrate " + " ".join(
        shlex.quote(a) for a in [str(args.directory), "--out", str(args.out), "--seed",
                                 str(args.seed), "--bootstrap", str(args.bootstrap),
                                 "--name", args.name])
    res = calibrate(args.directory, args.out, seed=args.seed, n_boot=args.bootstrap,
                    name=args.name, figures=not args.no_figures, command=command)
    for q, comp in res.fits.items():
        b = comp.best
        print(f"{q}: {b.family} mean {b.mean / 1e6:.3f} MPa sd {b.std / 1e6:.3f} MPa "
              f"(n = {b.n}, KS p = {b.ks_pvalue:.3g})")
    cut = res.cutting
    k, se, sd = cut.mean, cut.mean_se, cut.spread.sd
    print(f"mean k's at T_H = {cut.reference_moisture_ratio:g} (+- standard error of the "
          f"mean; branch-to-branch sd over {cut.n_curves} curves, {cut.n_branches} "
          "branches):")
    for label, i, scale, unit in (("k_Sx", 0, 1e6, "N/mm^2"), ("k_Sz", 1, 1e6, "N/mm^2"),
                                  ("k_L", 2, 1e3, "N/mm")):
        print(f"  {label} {k[i] / scale:.3f} +- {se[i] / scale:.3f} {unit}; "
              f"spread sd {sd[i] / scale:.3f} {unit} (CoV {sd[i] / k[i]:.1%})")
    for w in cut.warnings:
        print(f"warning: {w}")
    print(f"excluded records: {len(res.exclusions)} (see excluded_records.csv)")
    for e in res.exclusions[:10]:
        print(f"  {e.file}, row {e.row} ({e.record}): {e.rule}: {e.reason}")
    if len(res.exclusions) > 10:
        print(f"  ... and {len(res.exclusions) - 10} more")
    for name, path in res.outputs.items():
        print(f"{name}: {path}")
    return 0


def register(subparsers) -> None:
    """Add the ``calibrate`` command."""
    p = subparsers.add_parser("calibrate", help="fit distributions and cutting coefficients "
                              "to a folder of test records")
    p.add_argument("directory", type=Path, help="folder of gripping_tests.csv, "
                   "feeding_tests.csv, cutting_curves.csv, knives.csv")
    p.add_argument("--out", type=Path, required=True, help="output folder")
    p.add_argument("--seed", type=int, default=20261213, help="bootstrap root seed")
    p.add_argument("--bootstrap", type=int, default=1000, help="bootstrap resamples")
    p.add_argument("--name", default="calibrated_oak", help="parameter-set name")
    p.add_argument("--no-figures", action="store_true", help="skip the figures")
    p.set_defaults(handler=run_calibrate)
