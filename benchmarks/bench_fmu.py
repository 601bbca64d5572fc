"""Time one 250 s / 0.01 s free decay through fmpy's doStep (as an FMI host steps it) for
each FMU, next to the physics core's Python reference simulation of the same decay
(tests/python_reference), measured in the same run.

    python benchmarks/bench_fmu.py [--repeat 5] [--native]

Prints seconds per decay (best of the repeats) and the ratio FMU / reference. Target: <= 0.3 s
per decay for the Python FMUs (<= 0.1 s for the native ones) on a 2-core machine.
"""
from __future__ import annotations

import argparse
import sys
import math
import tempfile
import time
from pathlib import Path

from floatdamp.dynamics.model import SemisubModel
from floatdamp.engine.variables import MODEL_NAMES
from floatdamp.harness.evaluation.fmu_runner import FMURunner

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from python_reference.simulate import free_decay  # noqa: E402  (tests/: the Python reference)

N, DT = 25000, 0.01


def best(fn, repeat):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--repeat", type=int, default=5)
    p.add_argument("--native", action="store_true", help="also time the native C FMUs")
    args = p.parse_args(argv)
    from floatdamp.harness.fmus.build import build_all

    with tempfile.TemporaryDirectory() as tmp:
        build_all(Path(tmp), progress=None)
        kinds = {"python": Path(tmp)}
        if args.native:
            from floatdamp.harness.fmus.native import build_native_all

            build_native_all(Path(tmp) / "native", progress=None)
            kinds["native"] = Path(tmp) / "native"
        print(f"{'FMU':18s} {'kind':7s} {'test':6s} {'fmpy s':>8s} {'ref s':>8s} {'ratio':>7s}")
        for config, name in MODEL_NAMES.items():
            model = SemisubModel(config)
            for test, start in (("heave", {"z1_0": 1.0}), ("pitch", {"theta1_0": math.radians(5)})):
                t_core = best(lambda: free_decay(model, test), args.repeat)
                for kind, folder in kinds.items():
                    with FMURunner(folder / f"{name}.fmu", run_entry=False) as r:
                        r.run(start, 100, DT)  # warm-up: discretisation cache, imports
                        t_fmu = best(lambda: r.run(start, N, DT, outputs=(test,)), args.repeat)
                    print(f"{name:18s} {kind:7s} {test:6s} {t_fmu:8.3f} {t_core:8.3f} "
                          f"{t_fmu / t_core:7.2f}")


if __name__ == "__main__":
    main()
