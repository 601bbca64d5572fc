"""The design load set's time: ``floatdamp dlc --wind-speeds 4:24:2 --seeds 1 --duration 3600
--native --mooring catenary`` (11 wind speeds x baseline/TMD/TID, sea-optimum dampers per
wind speed) against the issue's target of 30 min on 2 cores, extrapolated from a reduced set
run here through the same code (:func:`floatdamp.harness.system.dlc.run`, 2 local workers).

    python benchmarks/bench_dlc.py [--wind-speeds 8,16] [--duration 600] [--model paper]

Measured in this run:

* one case alone (baseline, the first wind speed, ``--duration``), in one process;
* the reduced set: its set-up (FMU builds, then per wind speed the sea optimisation of the
  TMD and the TID and the systems) and its cases on 2 workers;
* the ratio of a case's time inside the set (2 at a time on 2 cores) to the case alone.

* the same case alone at the full 3600 s: a case has a fixed start-up (Python, the FMUs,
  the turbulence record; about 2.3 s) besides its steps, so the reduced case's time does not
  scale with the simulated time (measured: 300 s in 6.3 s, 600 s in 8.8 s).

Extrapolation: ``builds + 11 x (set-up per wind speed) + ceil(33 / workers) x (the full case
alone) x (slot / alone at the reduced duration)``. ``floatdamp dlc`` itself, run in full, is
the final word (README gives its measured time).
"""
from __future__ import annotations

import argparse
import math
import sys
import tempfile
import time
from pathlib import Path

TARGET_S = 1800.0
FULL_DURATION = 3600.0
FULL_SPEEDS = 11
CONFIGS = 3


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--wind-speeds", default="8,16")
    ap.add_argument("--duration", type=float, default=600.0)
    ap.add_argument("--model", default="paper")
    ap.add_argument("--workers", type=int, default=2,
                    help="local worker processes of the set (default 2)")
    args = ap.parse_args(argv)

    from floatdamp.harness.system import dlc
    from floatdamp.harness.system import loadcase as lcmod
    from floatdamp.harness.system.ssp import write_system

    speeds = dlc.parse_speeds(args.wind_speeds)
    dls = dlc.DesignLoadSet(wind_speeds=speeds, seeds=1, duration=args.duration,
                            model=args.model, native=True, mooring="catenary")
    with tempfile.TemporaryDirectory(prefix="bench_dlc_") as tmp:
        tmp = Path(tmp)
        marks = {"build_s": 0.0, "building": None}

        def progress(msg: str) -> None:
            now = time.perf_counter()
            if marks["building"] is not None:  # a build lasts until the next message
                marks["build_s"] += now - marks["building"]
                marks["building"] = None
            if msg.startswith("building"):
                marks["building"] = now
            if msg.startswith("running"):
                marks["running"] = now
            print(f"  {now - t0:7.1f} s  {msg}", file=sys.stderr, flush=True)

        t0 = time.perf_counter()
        summary = dlc.run(dls, tmp / "set", workers=args.workers, progress=progress)
        t_end = time.perf_counter()
        n_cases = len(speeds) * CONFIGS
        t_build = marks["build_s"]
        t_setup = marks["running"] - t0 - t_build
        t_cases = t_end - marks["running"]
        per_slot = t_cases / math.ceil(n_cases / args.workers)

        # one case alone, with the FMUs and the dampers of the set
        first = summary["wind_speeds"][0]
        _v, lc, _sea = dls.cases()[0]
        used = lcmod.replace(lc, tmd=first["tmd"], tid=first["tid"],
                             transient=first["transient_s"]).checked()
        fmus = tmp / "set" / "fmus"
        from floatdamp.harness.system.ssp import PLATFORM, ROTOR, WIND

        def mark(name):
            return fmus / (fmus / name).read_text()

        ssp = tmp / "alone" / "FloatingTurbine.ssp"
        write_system(used.spec("baseline", 1), ssp,
                     fmus={WIND: mark(f".{WIND}.built"), ROTOR: mark(f".{ROTOR}.built"),
                           PLATFORM: mark(".baseline_native.built")})
        t1 = time.perf_counter()
        lcmod.run_case(str(ssp), str(tmp / "alone" / "c.json"), str(tmp / "alone" / "c.csv"),
                       used.duration, used.step, used.transient)
        t_alone = time.perf_counter() - t1
        t1 = time.perf_counter()
        lcmod.run_case(str(ssp), str(tmp / "alone" / "f.json"), str(tmp / "alone" / "f.csv"),
                       FULL_DURATION, used.step, used.transient)
        t_full = time.perf_counter() - t1

    full = (t_build + FULL_SPEEDS * t_setup / len(speeds)
            + math.ceil(FULL_SPEEDS * CONFIGS / args.workers) * t_full * per_slot / t_alone)
    print(f"reduced set: wind speeds {', '.join(f'{v:g}' for v in speeds)} m/s x {CONFIGS} "
          f"configurations, {args.duration:g} s, native, catenary, {args.workers} workers")
    print(f"  FMU builds {t_build:.1f} s; set-up per wind speed (sea optimisation of TMD and "
          f"TID, systems) {t_setup / len(speeds):.1f} s")
    print(f"  {n_cases} cases in {t_cases:.1f} s on {args.workers} workers: {per_slot:.1f} s "
          f"per slot of {args.workers} cases; one case alone {t_alone:.1f} s (ratio slot / "
          f"alone {per_slot / t_alone:.2f}); the case alone at {FULL_DURATION:g} s "
          f"{t_full:.1f} s")
    print(f"extrapolated: floatdamp dlc --wind-speeds 4:24:2 --seeds 1 --duration 3600 --native "
          f"--mooring catenary: {full:.0f} s = {full / 60:.1f} min (target {TARGET_S / 60:.0f} "
          f"min: {'met' if full <= TARGET_S else 'NOT met'}; {full / TARGET_S:.2f} x target)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
