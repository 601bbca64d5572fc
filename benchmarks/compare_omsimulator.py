"""Compare an OMSimulator run of a floatdamp SSP with `floatdamp cosim --json` of the same
archive: every statistic (mean, std, min, max over t >= TRANSIENT) of every signal the JSON
holds, relative to the signal's range |max| + |min| (the test suite's measure).

    OMSimulator --stopTime=600 --resultFile=out.csv FT.ssp
    floatdamp cosim --system FT.ssp --stop-time 600 --step 0.025 --transient 100 --json > lc.json
    python benchmarks/compare_omsimulator.py out.csv lc.json --transient 100

OMSimulator is not a dependency (README, "The SSP in OMSimulator": built from source); this
script reads only its result CSV. The platform's pitch is in rad there, deg in the JSON.
"""
from __future__ import annotations

import argparse
import csv
import json
import sys

import numpy as np

#: the component each signal of `floatdamp cosim` comes from (the rest: Platform)
_COMPONENT = {"wind_speed": "Wind", "thrust": "Rotor5MW", "rotor_speed": "Rotor5MW",
              "blade_pitch": "Rotor5MW", "generator_power": "Rotor5MW"}


def read_result(path) -> tuple[list[str], np.ndarray]:
    """(Component.variable names, rows) of an OMSimulator CSV, one row per time (its first)."""
    with open(path, newline="") as fh:
        rows = list(csv.reader(fh))
    names = [".".join(h.strip().strip('"').split(".")[-2:]) for h in rows[0]]
    data = np.array([[float(x) for x in r] for r in rows[1:]])
    _, first = np.unique(np.round(data[:, 0], 9), return_index=True)
    return names, data[np.sort(first)]


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("result", help="OMSimulator's result CSV")
    p.add_argument("cosim_json", help="the output of floatdamp cosim --json")
    p.add_argument("--transient", type=float, default=600.0,
                   help="statistics over t >= this (s), as given to cosim")
    args = p.parse_args(argv)
    names, data = read_result(args.result)
    data = data[data[:, 0] >= args.transient - 1e-9]
    with open(args.cosim_json) as fh:
        reference = json.load(fh)["statistics"]
    worst = 0.0
    for signal, ref in reference.items():
        column = f"{_COMPONENT.get(signal, 'Platform')}.{signal}"
        if column not in names:
            print(f"{column:34s} not in the result file")
            continue
        x = data[:, names.index(column)]
        if signal == "pitch":
            x = np.degrees(x)
        mine = {"mean": x.mean(), "std": x.std(), "min": x.min(), "max": x.max()}
        scale = abs(ref["max"]) + abs(ref["min"]) or 1.0
        diff = max(abs(mine[k] - ref[k]) / scale for k in mine)
        worst = max(worst, diff)
        print(f"{column:34s} {diff:.2e}")
    print(f"largest difference {worst:.2e} of the range, {len(data)} rows")
    return 0


if __name__ == "__main__":
    sys.exit(main())
