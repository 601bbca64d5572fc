"""What the commands share: the parser classes, the option groups (each declared once), the
validation of every option (one place), and the model, backend and output helpers several
handlers use."""
from __future__ import annotations

import argparse
import json
import math
import re
import sys
from functools import lru_cache
from pathlib import Path

from floatdamp.mechanics.networks import CONFIGS, NETWORKS

PROG = "floatdamp"

#: Field names used by the core and the harness -> the option the user typed.
FIELD_FLAGS = {
    "mass_ratio": "--mass-ratio", "omega": "--omega", "hydro_omega": "--omega",
    "omega_heave": "--omega-heave", "omega_pitch": "--omega-pitch", "hydro": "--hydro",
    "build_dir": "--build-dir", "out": "--out", "scheduler": "--scheduler",
    "backend": "--backend", "workers": "--workers", "mooring": "--mooring",
    **{f"{p} ({c})": f"--{p}" for c, net in NETWORKS.items() for p in net.parameters},
}


#: The built-in networks' parameters, typed as --k, --c, --b, --kd, with their units (from
#: the network files).
DAMPER_UNITS = {p.name: p.unit for net in NETWORKS.values() for p in net.specs}


def _damper_help() -> dict:
    """Each built-in parameter's help from its network files' descriptions (one text when the
    networks that have it agree, else each network's, named)."""
    texts = {}
    for config, net in NETWORKS.items():
        for p in net.specs:
            texts.setdefault(p.name, {})[config] = p.description or p.name
    out = {}
    for name, by_config in texts.items():
        if len(set(by_config.values())) == 1:
            (text,) = set(by_config.values())
            only = "" if len(by_config) == len(NETWORKS) else f"{'/'.join(by_config).upper()} "
            out[name] = only + text
        else:
            out[name] = "; ".join(f"{c.upper()}: {t}" for c, t in by_config.items())
        if any(NETWORKS[c].sole_inertance(name) for c in by_config):
            out[name] += ", > 0"  # the only inertia of a massless node (check_damper)
    return out


#: The built-in parameters' help, from the network files.
DAMPER_HELP = _damper_help()


def param_unit(name: str) -> str:
    """The unit of a damper parameter (built in or from a network file)."""
    from floatdamp.mechanics.networks import unit_of

    return unit_of(name)


class Parser(argparse.ArgumentParser):
    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        # "-1e-3" is a (negative) value, not an option: argparse's own pattern has no exponent
        self._negative_number_matcher = re.compile(r"^-(\d+\.?\d*|\.\d+)(e[+-]?\d+)?$", re.I)

    def error(self, message):  # one clear line, status 2
        self.exit(2, f"floatdamp: error: {message}\n")


class HelpFormatter(argparse.RawDescriptionHelpFormatter):
    """Shows every option's default (unless None/False or already stated)."""

    def _get_help_string(self, action):
        text = action.help or ""
        if (action.option_strings and "default" not in text
                and action.default not in (None, False, argparse.SUPPRESS)):
            text += " (default: %(default)s)"
        return text


class _TpRange:
    """The ``--tp`` range of a help text, computed when the help is shown (the engine's
    kernels, compiled on first use), not at every start of the command line."""

    def __str__(self) -> str:
        from floatdamp.harness.system.ssp import tp_range

        lo, hi = tp_range()
        return f"[{lo:.3g}, {hi:.3g}]"


def add_tp_option(parser) -> None:
    """``--tp``, the JONSWAP peak period of the floating-turbine commands."""
    action = parser.add_argument("--tp", type=float, help="JONSWAP peak period (s), in "
                                 "%(tp_range)s; required with --hs > 0, refused without")
    action.tp_range = _TpRange()  # argparse expands %(name)s from the action's attributes


def add_command(sub, name: str, help: str, parents=(), **kw) -> argparse.ArgumentParser:
    """A sub-command's parser with the shared option groups ``parents`` (names of
    :func:`option_groups`)."""
    groups = option_groups()
    return sub.add_parser(name, help=help, description=help,
                          parents=[groups[p] for p in parents], formatter_class=HelpFormatter,
                          **kw)


def fail(message: str, status: int = 2) -> int:
    print(f"{PROG}: error: {message}", file=sys.stderr)
    return status


def input_error(exc) -> int:
    """Status 2 and one line for a FloatdampInputError, the field named as the user typed it."""
    flag = FIELD_FLAGS.get(exc.field, exc.field)
    return fail(f"{flag} = {exc.value!r} is not allowed: expected {exc.allowed}")


def refuse(flag: str, value, allowed: str):
    from floatdamp.errors import FloatdampInputError

    raise FloatdampInputError(flag, value, allowed)


def emit(result: dict, as_json: bool, lines: list[str]) -> None:
    if as_json:
        print(json.dumps(result, indent=2, allow_nan=False))
    else:
        print("\n".join(lines))


def json_number(v):
    return None if v is None or (isinstance(v, float) and math.isnan(v)) else v


def unit_keys(params: dict) -> dict:
    from floatdamp.harness.results import PARAMETER_KEYS

    return {PARAMETER_KEYS[n]: float(v) for n, v in params.items()}


# ---------------------------------------------------------------- validation (one place)
def check_hydro(value):
    """--hydro: a readable hydrodynamic dataset (NetCDF, or the npz an FMU carries)."""
    from floatdamp.hydrodynamics.hydro import as_table

    path = Path(value)
    if not path.is_file():
        refuse("--hydro", value, "an existing hydrodynamic dataset file (NetCDF)")
    with open(path, "rb") as fh:
        magic = fh.read(4)
    # NetCDF-3 ("CDF"), NetCDF-4/HDF5 and the npz (zip) an FMU carries
    if not (magic.startswith(b"CDF") or magic == b"\x89HDF" or magic.startswith(b"PK")):
        refuse("--hydro", value, "a hydrodynamic dataset in NetCDF as written by "
               "`floatdamp hydro compute` (this file is not NetCDF)")
    try:
        table = as_table(str(path))
    except Exception as exc:  # xarray/netCDF/h5py raise many types; none is our bug
        reason = " ".join(str(exc).split())[:160] or type(exc).__name__
        refuse("--hydro", value, f"a hydrodynamic dataset in NetCDF as written by "
               f"`floatdamp hydro compute` ({type(exc).__name__}: {reason})")
    return table


def validate(args) -> None:
    """Check every option of ``args`` against its range and against the other options;
    raises FloatdampInputError naming the option as typed."""
    from floatdamp.dynamics.model import MASS_RATIO_RANGE, TUNABLES
    from floatdamp.errors import FloatdampInputError, check_range

    cmd = args.command
    config = getattr(args, "config", None)
    hydro = getattr(args, "hydro", None)
    table = check_hydro(hydro) if hydro is not None else None
    # damper values: only those the configuration has, in their physical range
    params = getattr(args, "params", None) or {}
    if params:
        from floatdamp.dynamics.model import check_damper

        names = TUNABLES[config]
        for name, v in params.items():
            if name not in names:
                refuse(f"--param {name}", v, f"a parameter of {config}: "
                       + (", ".join(names) if names else "none (the baseline has no damper)"))
            if getattr(args, name, None) is not None and name in DAMPER_UNITS:
                refuse(f"--param {name}", v, f"one value per parameter (--{name} is given)")
            try:
                check_damper(config, name, v)
            except FloatdampInputError as exc:
                refuse(f"--param {name}", v, exc.allowed)
    for name in DAMPER_UNITS:
        v = getattr(args, name, None)
        if v is None:
            continue
        if config is not None and name not in TUNABLES[config]:
            has = " and ".join(f"--{n}" for n in TUNABLES[config]) or "no damper values"
            refuse(f"--{name}", v, f"no --{name} with --config {config} (it has {has})")
        check_range(f"--{name}", v, 0.0, math.inf, lo_open=name == "b", hi_open=True)
    mu = getattr(args, "mass_ratio", None)
    if mu is not None:
        if config == "baseline":
            refuse("--mass-ratio", mu, "no --mass-ratio with --config baseline (it has no "
                   "damper)")
        # a damper without mass cannot be tuned: optimize and design need mu > 0
        check_range("--mass-ratio", mu, MASS_RATIO_RANGE[0], MASS_RATIO_RANGE[1],
                    lo_open=cmd in ("optimize", "design"))
    mus = getattr(args, "mass_ratios", None)
    if mus is not None:
        if not mus:
            refuse("--mass-ratios", [], "one or more values in (0, 0.5]")
        for m in mus:
            check_range("--mass-ratios", m, MASS_RATIO_RANGE[0], MASS_RATIO_RANGE[1],
                        lo_open=True)
        if len({round(m, 10) for m in mus}) != len(mus):
            refuse("--mass-ratios", mus, "distinct values")
    # coefficient frequencies: inside the hydro data
    lo, hi = (table or _shipped()).frequency_range
    for flag, attr in (("--omega", "omega"), ("--omega-heave", "omega_heave"),
                       ("--omega-pitch", "omega_pitch")):
        v = getattr(args, attr, None)
        if v is not None:
            check_range(flag, v, lo, hi)
    # where the work runs
    backend = backend_name(args) if hasattr(args, "backend") else None
    build_dir = getattr(args, "build_dir", None)
    verify = getattr(args, "verify", False)
    if verify is None:  # study's default: verify linear models through the FMU
        verify = not nonlinear(model_options_of(args))
    uses_fmus = backend in ("fmu", "native") or bool(verify)
    if build_dir is not None:
        if not uses_fmus:
            refuse("--build-dir", build_dir, f"no --build-dir with --backend {backend}"
                   + (" and --no-verify" if cmd == "study" else "") + " (no FMU is used)")
        from floatdamp.harness.evaluation.backends import check_build_dir

        check_build_dir(build_dir, "--build-dir")
    workers = getattr(args, "workers", None)
    if workers is not None:
        if getattr(args, "scheduler", None):
            refuse("--workers", workers, "no --workers with --scheduler (the Dask cluster's "
                   "workers run the cells)")
        if workers < 1:
            refuse("--workers", workers, "an integer >= 1")
    for attr in ("out",):
        v = getattr(args, attr, None)
        if v is not None and Path(v).exists() and not Path(v).is_dir() and cmd != "hydro":
            refuse("--out", v, "a folder (it is a file)")


def _shipped():
    from floatdamp.hydrodynamics.hydro import shipped_table

    return shipped_table()


# ---------------------------------------------------------------- model, backend
def model_kwargs(args) -> dict:
    """SemisubModel arguments common to several sub-commands (validated already)."""
    from floatdamp.dynamics.model import DEFAULT_PARAMETERS

    kw = dict(model_options_of(args))
    if getattr(args, "hydro", None):
        kw["hydro"] = args.hydro
    if args.config != "baseline":
        mu = getattr(args, "mass_ratio", None)
        kw["mass_ratio"] = DEFAULT_PARAMETERS["mass_ratio"] if mu is None else mu
        for name in DAMPER_UNITS:
            v = getattr(args, name, None)
            if v is not None:
                kw[name] = v
        if getattr(args, "params", None):
            kw["params"] = dict(args.params)
    return kw


def damper_values(config: str, kw: dict) -> dict:
    """Every damper value of ``config``: the network's defaults, then the values typed
    (``--k`` ... and ``--param``) as :func:`_model_kwargs` holds them."""
    from floatdamp.mechanics.networks import defaults

    values = defaults(config)
    values.update({n: kw[n] for n in DAMPER_UNITS if n in kw})
    values.update(kw.get("params", {}))
    return values


def model_options_of(args) -> dict:
    """The model options of ``args``: the ``--model`` preset with the finer flags on top."""
    from floatdamp.dynamics.model import model_options

    if not hasattr(args, "model"):
        return {}
    return model_options(args.model, radiation=args.radiation, drag=args.drag,
                         mooring=args.mooring)


def nonlinear(options: dict) -> bool:
    from floatdamp.dynamics.model import options_need_nonlinear

    return options_need_nonlinear(options)


def backend_name(args) -> str:
    """``--backend``, or its default: exact for linear models; with drag or nonlinear mooring
    the physics core, except in ``study``, whose hundreds of nonlinear decays run through the
    native FMUs when gcc can build them (the oc4 study: 5 min against 13 min; the two agree
    to 1e-12, tests/test_native_oc4.py)."""
    import shutil

    if getattr(args, "backend", None):
        return args.backend
    if not nonlinear(model_options_of(args)):
        return "exact"
    return "native" if args.command == "study" and shutil.which("gcc") else "core"


def omega_for(args, test: str) -> float:
    if args.omega is not None:
        return args.omega
    from floatdamp.dynamics.modes import resonant_omega

    return resonant_omega(test, hydro=args.hydro)


def backend_of(args, configs):
    """The backend of ``args``, with the FMUs of ``configs`` built if missing."""
    from floatdamp.harness.evaluation.backends import ensure_fmus, make_backend

    backend = make_backend(backend_name(args), args.build_dir, args.hydro,
                           model_options_of(args))
    ensure_fmus(backend, configs=configs,
                progress=(lambda m: None) if getattr(args, "quiet", False) else None)
    return backend


def typed_dampers(args) -> str:
    typed = [f"--{n} {getattr(args, n):g}" for n in DAMPER_UNITS
             if getattr(args, n, None) is not None]
    typed += [f"--param {n}={v:g}" for n, v in (getattr(args, "params", None) or {}).items()]
    return ", ".join(typed)


def hydro_name(hydro):
    from floatdamp.harness.evaluation.backends import hydro_label

    return hydro_label(hydro) or "shipped"


def progress_of(args):
    return None if getattr(args, "quiet", False) else (lambda m: print(m, file=sys.stderr))


#: Why --omega is refused with Cummins radiation (decay, sea).
NO_OMEGA_CUMMINS = ("no --omega with Cummins radiation (--model oc4 or --radiation cummins: "
                    "the added mass at infinite frequency and the radiation memory replace the "
                    "coefficients at one frequency)")


def uses_cummins(args) -> bool:
    return model_options_of(args).get("radiation") == "cummins"


def check_out_file(flag: str, value) -> Path:
    """A file path to write later: its folder exists and it is not a folder (refused before
    any work)."""
    path = Path(value)
    if path.is_dir() or not path.parent.is_dir():
        refuse(flag, value, "a file path in an existing folder")
    return path


def resolve_network(args) -> None:
    """``--network FILE``: load, check and register the network, whose name becomes
    ``args.config``; ``--param NAME=VALUE`` ... into ``args.params``."""
    if getattr(args, "network", None) is not None:
        from floatdamp.mechanics.networks import load_network

        args.config = load_network(args.network).name
    params = {}
    for text in getattr(args, "param", None) or []:
        name, sep, value = text.partition("=")
        name = name.strip()
        if not sep or not name:
            refuse("--param", text, "NAME=VALUE (a damper parameter's name and its value)")
        if name in params:
            refuse(f"--param {name}", text, "one value per parameter (given twice)")
        try:
            params[name] = float(value)
        except ValueError:
            refuse(f"--param {name}", value.strip(), "a real number")
    if hasattr(args, "param"):
        args.params = params


# ---------------------------------------------------------------- sea states and results
def sea_flags_text(hs, tp, gamma) -> str:
    return f"--hs {hs:g} --tp {tp:g} --gamma {gamma:g}"


def named_sea_error(exc, sea_flags: str, args=None):
    """A spectral error named as the user typed it: the sea state by its flags (or scatter
    row), the damper values by theirs."""
    from floatdamp.errors import FloatdampInputError

    if exc.field == "sea state":
        return FloatdampInputError(sea_flags, exc.value, exc.allowed)
    if exc.field == "damper values" and args is not None:
        typed = [n for n in DAMPER_UNITS if getattr(args, n, None) is not None]
        if not typed:
            return FloatdampInputError("the default damper values", exc.value, exc.allowed)
        return FloatdampInputError("/".join(f"--{n}" for n in typed),
                                   "/".join(f"{getattr(args, n):g}" for n in typed)
                                   if len(typed) > 1 else getattr(args, typed[0]),
                                   exc.allowed)
    return exc


def check_sea_flags(hs, tp, gamma, hydro, calm_ok=False, where=None):
    """The sea of --hs/--tp/--gamma (or of the scatter row ``where``, its columns named) as
    the FMUs check it; a calm sea only where it has an answer (``sea``), not for an
    objective that is a fraction of the calm baseline's motion."""
    from floatdamp.errors import FloatdampInputError
    from floatdamp.harness.system.ssp import check_sea

    if hs is None or tp is None:
        refuse("--hs" if hs is None else "--tp", None, "a value with --objective sea / --pareto")
    try:
        check_sea(hs, tp, gamma, hydro=hydro)
    except FloatdampInputError as exc:
        # the limit that applies, exact (the FMU's own text rounds it, or says "> 0 s" for
        # a period beyond 1e4 s)
        from floatdamp.hydrodynamics.hydro import as_table
        from floatdamp.hydrodynamics.waves import JONSWAP_GAMMA, Sea

        field = {"--hs": "wave_height", "--tp": "wave_period"}.get(exc.field)
        g = JONSWAP_GAMMA if gamma is None else gamma
        exact = None
        if field and isinstance(hs, (int, float)) and math.isfinite(hs) and 1 <= g <= 7:
            exact = Sea.jonswap_limits_text(field, hs, tp, g, as_table(hydro).frequency_range)
        allowed = exact or exc.allowed
        flag = f"{where} {exc.field.lstrip('-')}" if where else exc.field
        raise FloatdampInputError(flag, exc.value, allowed) from None
    if not calm_ok and not hs > 0:
        refuse(f"{where} hs" if where else "--hs", hs, "> 0 m: a calm sea has no motion for "
               "a damper to reduce (the objective is a fraction of the baseline's)")


def parse_weights(text) -> dict:
    if text is None:
        return {"heave": 1.0, "pitch": 1.0}
    out = {}
    try:
        for part in text.split(","):
            key, value = part.split("=")
            key = key.strip()
            if key not in ("heave", "pitch") or key in out:
                raise ValueError
            out[key] = float(value)
    except ValueError:
        refuse("--weights", text, "heave=W,pitch=W (W >= 0, not both 0)")
    out = {"heave": out.get("heave", 0.0), "pitch": out.get("pitch", 0.0)}
    if any(not (math.isfinite(w) and w >= 0) for w in out.values()) or sum(out.values()) <= 0:
        refuse("--weights", text, "heave=W,pitch=W (W >= 0, not both 0)")
    return out


def sea_result_lines(res) -> list[str]:
    """Text of an optimize_sea result (raw parameter names, before :func:`_sea_json`)."""
    lines = [f"{res['config']} mu = {res['mass_ratio']:g}: sea objective {res['objective']:.6g} "
             f"(1 = baseline; {res['evaluations']} evaluations, weights "
             f"{res['weights']})",
             "  " + ", ".join(f"{k} = {v:.6g} {param_unit(k)}"
                              for k, v in res["parameters"].items())]
    if res.get("budget_exhausted"):
        lines.append(f"  the search stopped at its budget of {res['max_evaluations']} "
                     "evaluations: the optimum may be a little better")
    for s in res["sea_states"]:
        st, b = s["std"], s["baseline_std"]
        strokes = [v for k, v in st.items() if k.endswith("_max_m")]
        lines.append(f"  Hs {s['hs']:g} m Tp {s['tp']:g} s (p = {s['probability']:.3g}): heave "
                     f"std {st['heave_m']:.4g} m ({100 * (st['heave_m'] / b['heave_m'] - 1):+.1f} %),"
                     f" pitch std {st['pitch_deg']:.4g} deg "
                     f"({100 * (st['pitch_deg'] / b['pitch_deg'] - 1):+.1f} % against the baseline), largest 3 h stroke "
                     f"{max(strokes):.3g} m")
    for f in res["on_bound"]:
        lines.append(f"  {f.split(':')[0]} is on the {f.split(':')[1]} search bound")
    return lines


def sea_json(res) -> dict:
    """An optimize_sea result with unit-carrying keys, as decay and sea name them:
    ``parameters``/``bounds`` ``k_N_per_m`` ..., ``sea_states[]`` ``hs_m``, ``tp_s``."""
    from floatdamp.harness.results import PARAMETER_KEYS

    out = dict(res)
    out["parameters"] = unit_keys(res["parameters"])
    out["bounds"] = {PARAMETER_KEYS[n]: v for n, v in res["bounds"].items()}
    out["sea_states"] = [{("hs_m" if k == "hs" else "tp_s" if k == "tp" else k): v
                          for k, v in s.items()} for s in res["sea_states"]]
    return out


# ---------------------------------------------------------------- option groups
@lru_cache(maxsize=None)
def option_groups() -> dict:
    """Option groups shared by several sub-commands, each declared once."""
    P = {}

    def parent(name):
        P[name] = argparse.ArgumentParser(add_help=False, formatter_class=HelpFormatter)
        return P[name]

    from floatdamp.dynamics.model import (DEFAULT_PARAMETERS, MODELS, MOORING_MODELS,
                                          RADIATION_MODELS)
    from floatdamp.harness.evaluation.backends import BACKENDS
    from floatdamp.harness.results import TESTS

    for name, choices in (("config", CONFIGS), ("damped", tuple(NETWORKS))):
        p = parent(name)
        g = p.add_mutually_exclusive_group(required=True)
        g.add_argument("--config", choices=choices,
                       help="baseline (no damper), tmd (tuned mass damper) or tid (tuned "
                            "inerter damper) in each offset column"
                            if len(choices) == 3 else "tmd (tuned mass damper) or tid "
                            "(tuned inerter damper) in each offset column")
        g.add_argument("--network", metavar="FILE",
                       help="instead of --config: your own damper network, a TOML file of "
                            "springs, dashpots and inerters (README, 'Damper networks')")
    p = parent("params")
    p.add_argument("--param", action="append", metavar="NAME=VALUE",
                   help="a damper value by name (SI, the unit its network file gives), "
                        "repeatable; the names of --network FILE's parameters, or k, c, b, kd "
                        "(default: the network's defaults)")
    p = parent("mass_ratio")
    p.add_argument("--mass-ratio", type=float, dest="mass_ratio", metavar="MU",
                   help="total damper mass / platform mass, in [0, 0.5]; 0 freezes the "
                        f"dampers (default: {DEFAULT_PARAMETERS['mass_ratio']:g})")
    p = parent("mass_ratio_required")
    p.add_argument("--mass-ratio", type=float, dest="mass_ratio", required=True,
                   metavar="MU", help="total damper mass / platform mass, in (0, 0.5]")
    p = parent("dampers")
    for name, unit in DAMPER_UNITS.items():
        p.add_argument(f"--{name}", type=float, metavar=name.upper(),
                       help=f"{DAMPER_HELP[name]} ({unit}), the same in every column "
                            f"(default: {DEFAULT_PARAMETERS[name]:g})")
    p = parent("omega")
    p.add_argument("--omega", type=float, metavar="W",
                   help="frequency of the constant added mass and radiation damping (rad/s), "
                        "inside the hydro data (default: the test's baseline resonance; "
                        "modes: each mode at its own frequency)")
    p = parent("hydro")
    p.add_argument("--hydro", metavar="FILE",
                   help="hydrodynamic dataset (NetCDF from `floatdamp hydro compute`) instead "
                        "of the shipped Capytaine one (default: shipped)")
    p = parent("backend")
    p.add_argument("--backend", choices=BACKENDS,
                   help="objective: closed form (exact), the physics core's time simulation "
                        "(core), Python FMUs through fmpy (fmu) or native C FMUs (native) "
                        "(default: exact for linear models; with drag or nonlinear mooring "
                        "core, and native in study when gcc is available)")
    p.add_argument("--build-dir", dest="build_dir", metavar="DIR",
                   help="FMU folder for the fmu/native backends, as written by `floatdamp "
                        "build --out DIR`; missing FMUs are built there, others' FMUs never "
                        "replaced (default: build)")
    p = parent("model")
    p.add_argument("--model", choices=tuple(MODELS), default="paper",
                   help="paper: the reference study's setting (constant A, B at --omega, no "
                        "drag, no mooring); oc4: the platform as it floats (Cummins "
                        "radiation, Morison drag, MoorDyn mooring, dampers replacing ballast)")
    p.add_argument("--radiation", choices=RADIATION_MODELS,
                   help="radiation: constant A(omega), B(omega) or Cummins (A_inf + fitted "
                        "memory); overrides --model (default: from --model)")
    p.add_argument("--drag", action=argparse.BooleanOptionalAction, default=None,
                   help="Morison quadratic drag on the members; overrides --model (default: "
                        "from --model)")
    p.add_argument("--mooring", choices=MOORING_MODELS,
                   help="mooring: none, the OC4 linearised stiffness, three MoorDyn lines, or "
                        "three quasi-static catenaries (MAP++'s model); overrides --model "
                        "(default: from --model)")
    p = parent("json")
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    p = parent("quiet")
    p.add_argument("--quiet", action="store_true",
                   help="no progress output or notices on stderr (errors still are)")
    p = parent("test")
    p.add_argument("--test", required=True, choices=TESTS,
                   help="free decay: heave 1 m or pitch 5 deg, 250 s sampled every 0.01 s")
    p = parent("test_decay")
    p.add_argument("--test", choices=TESTS,
                   help="free decay: heave 1 m or pitch 5 deg, 250 s sampled every 0.01 s "
                        "(required with --objective decay)")
    p = parent("sea_design")
    p.add_argument("--weights", metavar="heave=W,pitch=W",
                   help="weights of the heave and pitch standard deviations, each relative "
                        "to the baseline's (default heave=1,pitch=1)")
    p.add_argument("--max-stroke", type=float, dest="max_stroke", metavar="M",
                   help="most probable largest stroke over 3 h in every column and sea state "
                        "(m; default: no limit)")
    return P
