"""``headopt explore``: serve the interactive design explorer on 127.0.0.1.

Registering the command imports nothing heavy: Panel and the simulator load when the
command runs (Panel is a dependency of headopt).
"""

from __future__ import annotations

import argparse

__all__ = ["register", "run_explore"]


def register(subparsers) -> None:
    """Add the ``explore`` command to the ``headopt`` parser."""
    p = subparsers.add_parser(
        "explore", help="serve the interactive design explorer in the browser",
        description="Serve the design explorer on http://127.0.0.1:PORT: sliders for the "
                    "roller, spikes, clamp, knife, motors and oil circuit; live c_adh, "
                    "F(p), feed capacity and the reduced model's stall shares on a tree "
                    "population; save the design as a study; verify it in the planar "
                    "model.")
    p.add_argument("--port", type=int, default=5006, help="port on 127.0.0.1 (default 5006)")
    p.add_argument("--no-browser", action="store_true", help="do not open a browser tab")
    p.add_argument("--head", default="kesla25rh_like",
                   help="shipped head the design starts from and is compared with")
    p.add_argument("--species", default="oak", help="species preset of the population")
    p.add_argument("--stems", type=int, default=48, help="stems of the population (48)")
    p.add_argument("--seed", type=int, default=20261213, help="root seed of the population")
    p.add_argument("--save-dir", default=".", help="folder 'save as study' writes into")
    p.add_argument("--workers", type=int, default=1,
                   help="processes feeding the population's stems in the reduced model "
                        "(default 1; 2 on a 2-core machine halves a run once started)")
    p.set_defaults(handler=run_explore)


def run_explore(args: argparse.Namespace) -> int:
    """Serve the explorer until interrupted (Ctrl-C)."""
    try:
        import panel  # noqa: F401 - checked here to give the install hint
    except ImportError:
        print("headopt explore needs Panel, a dependency of headopt that is missing "
              "here: reinstall headopt (pip install -e .) or pip install panel")
        return 1
    from headopt.explore.app import serve

    if args.stems < 2:
        raise ValueError(f"--stems must be >= 2, got {args.stems}")
    if args.workers < 1:
        raise ValueError(f"--workers must be >= 1, got {args.workers}")
    print(f"headopt explore: serving on http://127.0.0.1:{args.port}/ (Ctrl-C stops)",
          flush=True)
    serve(args.port, open_browser=not args.no_browser, head=args.head, species=args.species,
          stems=args.stems, seed=args.seed, save_dir=args.save_dir,
          workers=args.workers)
    return 0
