"""``floatdamp cosim``: run a system written by ``floatdamp system`` in libcosim (OSP) or in
fmpy's reference master loop."""
from __future__ import annotations

import json
import sys

from floatdamp.errors import FloatdampInputError

from .options import PROG, fail, input_error


def add_parser(sub) -> None:
    from floatdamp.harness.system.cosim import DEFAULT_TRANSIENT, ENGINES, MAX_STEP

    help_ = "run a system written by `floatdamp system` in libcosim (OSP)"
    c = sub.add_parser("cosim", help=help_, description=help_)
    c.add_argument("--system", required=True, metavar="FILE",
                   help="the .ssp archive or an OspSystemStructure.xml")
    c.add_argument("--stop-time", type=float, required=True, dest="stop_time", metavar="T",
                   help="simulated time (s), a whole number of steps")
    c.add_argument("--step", type=float, required=True, metavar="H",
                   help=f"communication step (s), in (0, {MAX_STEP:g}] (the coupling holds "
                        "thrust and hub velocity over a step)")
    c.add_argument("--transient", type=float, default=DEFAULT_TRANSIENT, metavar="S",
                   help="statistics over t >= S (s), S < T (default: 600)")
    c.add_argument("--csv", metavar="FILE", help="write the time series (pitch in deg)")
    c.add_argument("--engine", choices=ENGINES, default="libcosim",
                   help="libcosim (OSP) or fmpy (the reference master loop; default: "
                        "libcosim)")
    c.add_argument("--json", action="store_true", help="print the result as JSON")
    c.add_argument("--quiet", action="store_true", help="no progress on stderr")
    c.set_defaults(func=run)


def _cosim_progress():
    """Progress lines on stderr: every tenth of the run (and the first after a few s)."""
    state = {"tenth": 0}

    def say(simulated: float, stop: float, wall: float) -> None:
        tenth = int(10 * simulated / stop + 1e-9)
        if tenth > state["tenth"] or (state["tenth"] == 0 and wall > 5.0):
            state["tenth"] = max(tenth, 1)
            left = wall * (stop - simulated) / simulated if simulated > 0 else float("nan")
            print(f"{PROG}: cosim: {simulated:g} of {stop:g} s simulated "
                  f"({100 * simulated / stop:.0f} %), {wall:.0f} s, about {left:.0f} s left",
                  file=sys.stderr, flush=True)

    return say


def run(args) -> int:
    from floatdamp.harness.system.cosim import UNITS, check_transient, run, steps_for

    try:
        n = steps_for(args.stop_time, args.step)
        transient = check_transient(args.transient, args.stop_time)
        result = run(args.system, args.stop_time, args.step, args.engine,
                     progress=None if args.quiet else _cosim_progress())
    except FloatdampInputError as exc:
        return input_error(exc)
    except (RuntimeError, ImportError) as exc:
        return fail(" ".join(str(exc).split())[:400], 1)
    except KeyboardInterrupt:  # the engine child is gone with its files (cosim_system.run)
        print(f"{PROG}: interrupted", file=sys.stderr)
        return 130
    stats = result.statistics(transient)
    if args.csv:
        result.write_csv(args.csv)
    rtf = args.stop_time / result.wall_time if result.wall_time > 0 else float("inf")
    res = {"system": str(args.system), "engine": result.engine, "stop_time_s": args.stop_time,
           "step_s": args.step, "steps": n, "transient_s": transient,
           "wall_time_s": result.wall_time, "real_time_factor": rtf,
           "units": {k: UNITS[k] for k in stats}, "statistics": stats}
    if args.csv:
        res["csv"] = str(args.csv)
    if args.json:
        print(json.dumps(res, indent=2))
        return 0
    lines = [f"{args.system}: {args.stop_time:g} s in steps of {args.step:g} s ({result.engine}, "
             f"{result.wall_time:.2f} s stepping, {rtf:.0f}x real time); statistics after "
             f"{transient:g} s:",
             f"  {'signal':16s} {'unit':5s} {'mean':>13s} {'std':>13s} {'min':>13s} "
             f"{'max':>13s}"]
    for name, s in stats.items():
        lines.append(f"  {name:16s} {UNITS[name]:5s} {s['mean']:13.6g} {s['std']:13.6g} "
                     f"{s['min']:13.6g} {s['max']:13.6g}")
    if args.csv:
        lines.append(f"wrote {args.csv}")
    print("\n".join(lines))
    return 0
