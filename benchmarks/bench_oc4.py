"""Time a 250 s heave free decay at 0.0125 s steps with the `oc4` model (Cummins radiation,
Morison drag, MoorDyn mooring), and with its quasi-static catenary lines in place of MoorDyn
(`--mooring catenary`, FMU mooring_model = 3), beside the `paper` model, measured in the
same run: the core backend (which steps the C engine, the native FMU's binary, in process:
floatdamp.harness.evaluation.engine), the physics core's Python reference
(tests/python_reference), the pythonfmu FMU and (with --native) the native FMU, both
FMUs stepped by fmpy's doStep as an FMI host steps them.

    python benchmarks/bench_oc4.py [--repeat 3] [--native] [--config baseline]

Targets: native FMU <= 0.5 s, pythonfmu FMU <= 10 s per oc4 decay (issue 8); the core
backend within 1.3x of the native FMU (issue 16).
"""
from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

from floatdamp.dynamics.model import SemisubModel, model_options
from floatdamp.engine.variables import MODEL_NAMES
from floatdamp.harness.evaluation.backends import CoreBackend
from floatdamp.harness.evaluation.fmu_runner import FMURunner

from bench_fmu import best  # same folder: run as python benchmarks/bench_oc4.py

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from python_reference.simulate import free_decay  # noqa: E402  (tests/: the Python reference)

DURATION, DT = 250.0, 0.0125
N = int(round(DURATION / DT))
#: FMU parameters of each model preset (radiation_model, viscous_drag, mooring_model).
FMU_SETTINGS = {
    "paper": {},
    "oc4": {"radiation_model": 1, "viscous_drag": True, "mooring_model": 2},
    "oc4-catenary": {"radiation_model": 1, "viscous_drag": True, "mooring_model": 3},
}
#: The core's options of each row.
CORE_OPTIONS = {"paper": model_options("paper"), "oc4": model_options("oc4"),
                "oc4-catenary": model_options("oc4", mooring="catenary")}


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--repeat", type=int, default=3)
    p.add_argument("--native", action="store_true", help="also time the native C FMU")
    p.add_argument("--config", default="baseline", choices=tuple(MODEL_NAMES))
    args = p.parse_args(argv)
    from floatdamp.harness.fmus.build import build_fmu

    name = MODEL_NAMES[args.config]
    with tempfile.TemporaryDirectory() as tmp:
        kinds = {"python": build_fmu(args.config, Path(tmp))}
        if args.native:
            from floatdamp.harness.fmus.native import build_native_fmu

            kinds["native"] = build_native_fmu(args.config, Path(tmp) / "native")
        print(f"{name}, 250 s heave decay, dt = {DT} s ({N} steps); seconds per decay")
        print(f"{'model':12s} {'core':>8s} {'python ref':>11s} "
              + " ".join(f"{k + ' fmu':>11s}" for k in kinds))
        times = {}
        for model_name, fmu_settings in FMU_SETTINGS.items():
            model = SemisubModel(args.config, **CORE_OPTIONS[model_name])
            core = CoreBackend(None, CORE_OPTIONS[model_name])
            mu = None if args.config == "baseline" else model.mass_ratio
            core.trajectory(args.config, "heave", mu, model.omega, dt=DT)  # build, warm-up
            row = {"core": best(lambda: core.trajectory(args.config, "heave", mu,
                                                        model.omega, dt=DT), args.repeat),
                   "python ref": best(lambda: free_decay(model, "heave", DURATION, DT),
                                      args.repeat)}
            start = {"z1_0": 1.0, **fmu_settings}
            if model_name != "paper" and args.config != "baseline":
                start["ballast_compensation"] = True
            for kind, path in kinds.items():
                with FMURunner(path, run_entry=False) as r:
                    r.run(start, 10, DT)  # warm-up: imports, caches
                    row[kind] = best(lambda: r.run(start, N, DT, outputs=("heave",)),
                                     args.repeat)
            times[model_name] = row
            print(f"{model_name:12s} {row['core']:8.3f} {row['python ref']:11.3f} "
                  + " ".join(f"{row[k]:11.3f}" for k in kinds))
        for name in ("oc4", "oc4-catenary"):
            print(f"ratio {name} / paper: " + ", ".join(
                f"{k} {times[name][k] / times['paper'][k]:.1f}x" for k in times[name]))
        if "native" in kinds:
            for name, row in times.items():
                print(f"core / native fmu, {name}: {row['core'] / row['native']:.2f} "
                      "(target <= 1.3)")


if __name__ == "__main__":
    main()
