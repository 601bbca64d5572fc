"""Speed of the sea objective (issue 10, issue 18): one evaluation, the optimised cells of
README (paper and oc4, TMD and TID, Hs 2 m Tp 10 s, mu 0.05), a 10-sea-state design.

    python benchmarks/bench_sea.py [--repeat 200] [--no-design]

Targets: one oc4 evaluation <= 2 ms (not met: the Cummins grid has ~600 frequencies);
``optimize --objective sea`` oc4 TID <= 60 s, paper TID <= 20 s, the TMDs <= 10 s; a
10-sea-state design <= 2 min on 2 cores. References measured in the same run: beside each
evaluation one eigen-decomposition of the same state matrix (what the modal path,
LinearResponse, costs at the least); beside each optimum its objective recomputed from
`floatdamp sea`'s converged responses (the damper's and the baseline's, sea_response) -- the
searches run on coarser grids, so the ratio must be 1 within 1e-3 -- and the cell's time in
units of one such converged response.
"""
from __future__ import annotations

import argparse
import time

import numpy as np

#: Time targets (s) of the optimised cells.
CELL_TARGETS = {("paper", "tmd"): 10.0, ("paper", "tid"): 20.0, ("oc4", "tmd"): 10.0,
                ("oc4", "tid"): 60.0}


def main(argv=None) -> int:
    from floatdamp.dynamics.model import SemisubModel, model_options
    from floatdamp.dynamics.spectral import sea_response
    from floatdamp.harness.design.sea_design import SeaObjective, SeaState, optimize_sea

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--repeat", type=int, default=200)
    p.add_argument("--no-design", action="store_true", help="skip the 10-sea-state design")
    args = p.parse_args(argv)
    opts = model_options("oc4")
    sea = SeaState(3.0, 9.0)
    for config, params in (("tmd", {"k": 4e4, "c": 2e4}),
                           ("tid", {"k": 4e4, "c": 2e4, "b": 2e5, "kd": 1e5})):
        obj = SeaObjective(config, 0.05, [sea], options=opts)
        obj(params)
        t0 = time.perf_counter()
        for _ in range(args.repeat):
            obj(params)
        per = (time.perf_counter() - t0) / args.repeat
        A, _ = SemisubModel(config, mass_ratio=0.05, linearized=True,
                            **{k: v for k, v in opts.items() if k != "drag"},
                            **params).linear().state_space()
        t0 = time.perf_counter()
        for _ in range(args.repeat):
            np.linalg.eig(A)
        eig = (time.perf_counter() - t0) / args.repeat
        print(f"oc4 {config}: one sea evaluation {per * 1e3:.2f} ms "
              f"({len(obj.cases[0]._fixed[1])} shared frequencies, {A.shape[0]} states; one "
              f"eig {eig * 1e3:.2f} ms, ratio {per / eig:.1f}); target <= 2 ms: "
              f"{'met' if per <= 2e-3 else 'missed'}")
    cell_sea = SeaState(2.0, 10.0)
    for (model, config), target in CELL_TARGETS.items():
        mopts = model_options(model)
        t0 = time.perf_counter()
        res = optimize_sea(config, 0.05, [cell_sea], model=model)
        cell = time.perf_counter() - t0
        t0 = time.perf_counter()
        base = sea_response("baseline", hs=2.0, tp=10.0, **mopts)["std"]
        one = time.perf_counter() - t0
        own = sea_response(config, hs=2.0, tp=10.0, mass_ratio=0.05, **res["parameters"],
                           **mopts)["std"]
        ref = 0.5 * (own["heave_m"] / base["heave_m"] + own["pitch_deg"] / base["pitch_deg"])
        ratio = res["objective"] / ref
        print(f"{model} {config}: optimize --objective sea --hs 2 --tp 10 {cell:.1f} s "
              f"({res['evaluations']} evaluations, grid levels {res['grid_levels']}, "
              f"{res['drag_relinearisations']} drag re-linearisations; {cell / one:.0f} x one "
              f"converged baseline response of {one * 1e3:.0f} ms); objective {res['objective']:.6f}, "
              f"ratio to the converged-grid objective at the optimum {ratio:.6f}; target "
              f"<= {target:g} s and |ratio - 1| <= 1e-3: "
              f"{'met' if cell <= target and abs(ratio - 1) <= 1e-3 else 'missed'}")
    if args.no_design:
        return 0
    states = [SeaState(hs, tp, probability=1.0) for hs, tp in
              ((1.0, 7.5), (1.5, 8.0), (2.0, 8.5), (2.5, 9.0), (3.0, 9.5), (3.5, 10.0),
               (4.0, 10.5), (5.0, 11.0), (6.0, 12.0), (7.0, 13.0))]
    states = [SeaState(s.hs, s.tp, probability=0.1) for s in states]
    t0 = time.perf_counter()
    res = optimize_sea("tmd", 0.05, states, model="oc4")
    design = time.perf_counter() - t0
    print(f"oc4 tmd: 10-sea-state design {design:.1f} s ({res['evaluations']} evaluations); "
          f"target <= 120 s: {'met' if design <= 120 else 'missed'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
