"""``floatdamp``: a thin command line over the harness and the core's public functions.

One module per command (``floatdamp.harness.cli.<command>``: its parser and its handler);
the option groups several commands share, the validation of every option and the helpers
they share are in :mod:`.options` (and, for the turbine's load cases, :mod:`.cases`).
Every option is declared once and validated in one place (:func:`.options.validate`) before
anything is computed or written: bad input exits with status 2 and one line on stderr that
names the option as typed and the allowed range; an option that a command has but the given
combination does not use (``--k`` with ``--config baseline``, ``--b`` with ``tmd``,
``--workers`` with ``--scheduler``) is refused the same way, never ignored. Ctrl-C stops with
one line and status 130 (a study resumes when rerun). Results go to stdout (text or
``--json``), notices to stderr. Handlers compute through the library and print; files and
figures are written by the library modules they call.

Units: see :mod:`floatdamp.harness.study.run` (keys name their unit; the RMS is in
``rms_unit``).
"""
from __future__ import annotations

import argparse
import sys

from . import (build, calibrate, cosim, decay, design, dlc, hydro, install_rosco, loadcase,
               modes, optimize, sea, study, system)

from .options import HelpFormatter, Parser, fail, input_error, resolve_network, validate

#: The commands in the order ``floatdamp --help`` lists them.
COMMANDS = (hydro, build, modes, decay, sea, optimize, study, design, calibrate, system, cosim,
            loadcase, dlc, install_rosco)


def build_parser():
    import floatdamp

    top = Parser(prog="floatdamp", formatter_class=HelpFormatter,
                 description="Tuned mass and inerter dampers in the OC4 DeepCwind "
                             "semisubmersible: FMUs, free decays, optimisation, the "
                             "mass-ratio study, the floating turbine's co-simulation.",
                 epilog="`floatdamp COMMAND --help` lists every option with its unit and "
                        "default. Bad input: status 2 and one line naming the option.")
    top.add_argument("--version", action="version", version=f"floatdamp {floatdamp.__version__}",
                     help="print the version and exit")
    # a load case's cosim child (system.loadcase): it ends with the worker that started it
    top.add_argument("--as-child", action="store_true", dest="as_child", help=argparse.SUPPRESS)
    sub = top.add_subparsers(dest="command", parser_class=Parser, metavar="COMMAND")
    for command in COMMANDS:
        command.add_parser(sub)
    return top


def main(argv=None) -> int:
    from floatdamp.errors import FloatdampInputError
    from floatdamp.mechanics.networks import NetworkFileError
    from floatdamp.harness.evaluation.fmu_runner import FMURunError

    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return 2
    if args.as_child:
        from floatdamp.harness.procs import watch_parent

        watch_parent()  # a load case's cosim child ends with the worker that started it
    try:
        resolve_network(args)
        validate(args)
        return args.func(args)
    except NetworkFileError as exc:
        return fail(str(exc))
    except FloatdampInputError as exc:
        return input_error(exc)
    except FMURunError as exc:
        return fail("the FMU refused the run: " + " ".join(str(exc).split())[:300])
    except OSError as exc:
        return fail(" ".join(str(exc).split()))
    except KeyboardInterrupt:
        print("floatdamp: interrupted", file=sys.stderr)
        return 130
