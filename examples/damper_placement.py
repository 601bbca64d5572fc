"""Where the damper weight goes, and what it changes (README, "Damper weight").

floatdamp's ``oc4`` model lets each damper replace water ballast of its own mass at its rest
position (the platform keeps its draft, mass, CG and pitch inertia). Tools that bolt a TMD
onto a model (OpenFAST's ServoDyn structural control, the reference study) add the mass
instead. This runs the same damper both ways in the same 250 s free decay and prints the
RMS of each and their difference.

    python examples/damper_placement.py --test pitch --mass-ratio 0.05 --k 13826 --c 7236
"""
from __future__ import annotations

import argparse
import math

from floatdamp.dynamics.model import DEFAULT_OMEGA, model_options
from floatdamp.harness.evaluation.backends import CoreBackend


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--test", choices=("heave", "pitch"), default="pitch")
    ap.add_argument("--mass-ratio", type=float, default=0.05, dest="mass_ratio")
    ap.add_argument("--k", type=float, default=13826.0, help="TMD spring (N/m)")
    ap.add_argument("--c", type=float, default=7236.0, help="TMD dashpot (N s/m)")
    ap.add_argument("--mooring", choices=("moordyn", "catenary"), default="moordyn")
    args = ap.parse_args(argv)
    unit, scale = ("deg", 180.0 / math.pi) if args.test == "pitch" else ("m", 1.0)
    rms = {}
    for label, replaces in (("replaces ballast (oc4)", True), ("added", False)):
        opts = model_options("oc4", mooring=args.mooring, ballast_compensation=replaces)
        core = CoreBackend(None, opts)  # the decay stepped by the engine in C
        rms[label] = core.rms("tmd", args.test, args.mass_ratio, DEFAULT_OMEGA,
                              {"k": args.k, "c": args.c}) * scale
        print(f"damper mass {label:24s} {args.test} RMS {rms[label]:.4f} {unit}")
    a, b = rms.values()
    print(f"added vs replacing ballast: {100.0 * (b - a) / a:+.2f} %")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
