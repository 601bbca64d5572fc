"""What ``system``, ``loadcase`` and ``dlc`` share: the operation and case flags, the damper
flags per configuration, and the reporting of a long run."""
from __future__ import annotations

import argparse
import json
import sys

from floatdamp.errors import FloatdampInputError

from .options import PROG, fail, input_error


def case_options(args) -> dict:
    """The LoadCase fields shared by ``loadcase`` and ``dlc`` (mooring, start, operation,
    Woehler exponents) from their flags."""
    from floatdamp.harness.system.loadcase import parse_wohler

    return {"mooring": args.mooring, "start": args.start, "controller": args.controller,
            "peak_shaving": args.peak_shaving, "rotor": args.rotor,
            "wohler": parse_wohler(args.wohler) if args.wohler else None}


def del_cell(f: dict) -> str:
    """A DEL and its change against the baseline (none when the baseline has no such load)."""
    red = f.get("del_reduction_pct")
    return f"{f['del']:.4g}" + (f" ({red:+.1f} %)" if red is not None else "")


def check_pool_flags(args) -> None:
    if args.workers is not None and args.scheduler:
        raise FloatdampInputError("--workers", args.workers, "no --workers with --scheduler "
                                  "(the Dask cluster's workers run the cases)")
    if args.workers is not None and args.workers < 1:
        raise FloatdampInputError("--workers", args.workers, "an integer >= 1")


def _damped_tunables():
    """``(config, its damper parameters)`` of the damped configurations (the model's table)."""
    from floatdamp.dynamics.model import TUNABLES

    return [(config, names) for config, names in TUNABLES.items() if names]


def add_damper_flags(parser, default: str) -> None:
    """``--tmd-k`` ... ``--tid-kd`` (SI), their default described by ``default``."""
    for config, names in _damped_tunables():
        for n in names:
            parser.add_argument(f"--{config}-{n}", type=float, dest=f"{config}_{n}",
                                metavar=n.upper(), help=f"{config.upper()} {n} (SI; default: "
                                f"{default})")


def damper_flags(args) -> dict:
    """``{"tmd": {...}, "tid": {...}}`` from --tmd-*/--tid-* (None where not given)."""
    out = {}
    for config, names in _damped_tunables():
        given = {n: getattr(args, f"{config}_{n}") for n in names
                 if getattr(args, f"{config}_{n}") is not None}
        out[config] = given or None
    return out


def run_reported(compute, interrupted, as_json=False) -> tuple[int | None, dict | None]:
    """``compute()`` with the case commands' reporting: ``(None, summary)`` for the caller
    to print as text, ``(0, summary)`` once printed as JSON (``as_json``), or the exit
    status after one line on stderr (2 bad input or missing ROSCO, 1 a failed run, 130
    Ctrl-C with ``interrupted()`` saying what is kept)."""
    try:
        summary = compute()
        if as_json:
            print(json.dumps(summary, indent=2))
            return 0, summary
        return None, summary
    except FloatdampInputError as exc:
        return input_error(exc), None
    except FileNotFoundError as exc:  # ROSCO not installed: the message names the command
        return fail(str(exc)), None
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted: {interrupted()}", file=sys.stderr)
        return 130, None
    except RuntimeError as exc:
        return fail(" ".join(str(exc).split())[:600], 1), None


def add_operation_flags(p) -> None:
    """--controller, --peak-shaving/--no-peak-shaving, --rotor (SystemSpec fields)."""
    from floatdamp.harness.system.ssp import CONTROLLERS, ROTOR_STATES

    p.add_argument("--controller", choices=CONTROLLERS, default=None,
                   help="blade-pitch tuning: floating (default: pitch loop below the "
                        "platform pitch mode, floating feedback) or land (ROSCO's shipped "
                        "file, negatively damped above rated on the platform)")
    p.add_argument("--peak-shaving", action=argparse.BooleanOptionalAction, default=True,
                   dest="peak_shaving", help="ROSCO's peak shaving (default: on)")
    p.add_argument("--rotor", choices=ROTOR_STATES, default="operating",
                   help="rotor state (default: operating)")


def add_case_flags(p) -> None:
    """The flags ``loadcase`` and ``dlc`` share beyond their operating condition."""
    from floatdamp.harness.system.ssp import MOORINGS, STARTS

    p.add_argument("--mooring", choices=MOORINGS,
                   help="platform mooring, as for system (default: linear with paper, "
                        "moordyn with oc4)")
    p.add_argument("--start", choices=STARTS, default="equilibrium",
                   help="platform start (default: equilibrium, the static response to the "
                        "mean thrust)")
    add_operation_flags(p)
    p.add_argument("--wohler", metavar="GROUP=M,...",
                   help="Woehler exponents of the DELs: tower (tower_base_moment, default 4), "
                        "lines (fairlead_tension_1..3, default 3), damper (damper_force_2..4, "
                        "default 4), e.g. tower=4,lines=3")
    p.add_argument("--workers", type=int, metavar="N", help="local worker processes")
    p.add_argument("--scheduler", metavar="ADDRESS",
                   help="run the cases on a Dask cluster (tcp://host:port)")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")
