"""Wall time of the whole default study (16 cells, FMU verification included), measured
against one free decay of the physics core in the same run.

    python benchmarks/bench_study.py [--workers 2] [--fmu]

Targets on a 2-core machine: exact backend <= 10 s; ``--fmu`` (every evaluation through the
FMU) <= 10 min.
"""
from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

from floatdamp.dynamics.model import SemisubModel
from floatdamp.harness.fmus.build import build_all
from floatdamp.harness.study.run import run_study

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from python_reference.simulate import free_decay  # noqa: E402  (tests/: the Python reference)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--fmu", action="store_true", help="also run the study with --backend fmu")
    args = p.parse_args(argv)
    model = SemisubModel("tmd")
    free_decay(model, "heave")  # warm-up (imports, discretisation)
    t0 = time.perf_counter()
    free_decay(model, "heave")
    t_ref = time.perf_counter() - t0
    with tempfile.TemporaryDirectory() as tmp:
        build = Path(tmp) / "build"
        build_all(build, progress=None)
        backends = ["exact"] + (["fmu"] if args.fmu else [])
        for backend in backends:
            t0 = time.perf_counter()
            rows = run_study(Path(tmp) / backend, backend=backend, workers=args.workers,
                             build_dir=build, progress=False)
            dt = time.perf_counter() - t0
            print(f"study backend={backend:5s} workers={args.workers}: {dt:8.2f} s for "
                  f"{len(rows)} cells ({dt / t_ref:8.0f} x one core decay of {t_ref:.3f} s)")


if __name__ == "__main__":
    main()
