"""The exact closed-form objective against a naive one that integrates the ODE with
scipy's solve_ivp for every evaluation, measured in the same run.

    python benchmarks/bench_objective.py [--evals 20]

Target: exact >= 100x faster, at equal RMS (the naive RMS is printed for comparison).
"""
from __future__ import annotations

import argparse
import time

import numpy as np
from scipy.integrate import solve_ivp

from floatdamp.dynamics.exact import FreeDecayRMS
from floatdamp.dynamics.model import active_state
from floatdamp.dynamics.protocol import DT, DURATION, decay_initial_offsets


def naive_rms(objective: FreeDecayRMS, params: dict) -> float:
    model = objective.model(params)
    A, _ = model.linear().state_space()
    x0 = active_state(model, model.initial_state(**decay_initial_offsets(objective.test)))
    n = int(round(DURATION / DT))
    t = DT * np.arange(1, n + 1)
    sol = solve_ivp(lambda _t, x: A @ x, (0.0, DURATION), x0, t_eval=t, rtol=1e-10,
                    atol=1e-12, method="DOP853")
    y = sol.y[1 if objective.test == "heave" else 2]
    return float(np.sqrt(np.mean(y * y)))


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--evals", type=int, default=10)
    args = p.parse_args(argv)
    rng = np.random.default_rng(0)
    print(f"{'config':7s} {'test':6s} {'exact s/eval':>13s} {'naive s/eval':>13s} "
          f"{'speed-up':>9s} {'rel. diff':>10s}")
    for config, test, base in (("tmd", "heave", {"k": 2.9e4, "c": 1.3e4}),
                               ("tid", "pitch", {"k": 1.3e4, "c": 140.0, "b": 4.9e3,
                                                 "kd": 280.0})):
        f = FreeDecayRMS(config, test, mass_ratio=0.05, omega=0.3628 if test == "heave" else 0.238)
        samples = [{k: v * 10 ** rng.uniform(-0.2, 0.2) for k, v in base.items()}
                   for _ in range(args.evals)]
        t0 = time.perf_counter()
        exact = [f(s) for s in samples]
        t_exact = (time.perf_counter() - t0) / len(samples)
        t0 = time.perf_counter()
        naive = [naive_rms(f, s) for s in samples]
        t_naive = (time.perf_counter() - t0) / len(samples)
        diff = max(abs(a / b - 1) for a, b in zip(exact, naive))
        print(f"{config:7s} {test:6s} {t_exact:13.2e} {t_naive:13.2e} {t_naive / t_exact:9.0f} "
              f"{diff:10.1e}")


if __name__ == "__main__":
    main()
