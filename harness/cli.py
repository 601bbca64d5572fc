"""``floatdamp``: a thin command line over the harness and the core's public functions.

Every option is declared once (parent parsers shared by the sub-commands that use it) and
validated in one place (:func:`validate`) before anything is computed or written: bad input
exits with status 2 and one line on stderr that names the option as typed and the allowed
range; an option that a command has but the given combination does not use (``--k`` with
``--config baseline``, ``--b`` with ``tmd``, ``--workers`` with ``--scheduler``) is refused
the same way, never ignored. Ctrl-C stops with one line and status 130 (a study resumes
when rerun). Results go to stdout (text or ``--json``), notices to stderr.

Units: see :mod:`harness.study` (keys name their unit; the RMS is in ``rms_unit``).
"""
from __future__ import annotations

import argparse
import json
import math
import re
import sys
from pathlib import Path

import numpy as np

from floatdamp.mechanics.networks import CONFIGS, NETWORKS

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
DAMPER_HELP = {"k": "damper spring, column top to mass", "c": "damper dashpot (TMD: top to "
               "mass; TID: top to the intermediate point)", "b": "TID inerter, top to the "
               "intermediate point, > 0", "kd": "TID series spring, intermediate point to mass"}


def _unit(name: str) -> str:
    """The unit of a damper parameter (built in or from a network file)."""
    from floatdamp.mechanics.networks import unit_of

    return unit_of(name)


class _Parser(argparse.ArgumentParser):
    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        # "-1e-3" is a (negative) value, not an option: argparse's own pattern has no exponent
        self._negative_number_matcher = re.compile(r"^-(\d+\.?\d*|\.\d+)(e[+-]?\d+)?$", re.I)

    def error(self, message):  # one clear line, status 2
        self.exit(2, f"floatdamp: error: {message}\n")


class _Help(argparse.RawDescriptionHelpFormatter):
    """Shows every option's default (unless None/False or already stated)."""

    def _get_help_string(self, action):
        text = action.help or ""
        if (action.option_strings and "default" not in text
                and action.default not in (None, False, argparse.SUPPRESS)):
            text += " (default: %(default)s)"
        return text


def _fail(message: str, status: int = 2) -> int:
    print(f"floatdamp: error: {message}", file=sys.stderr)
    return status


def _refuse(flag: str, value, allowed: str):
    from floatdamp.errors import FloatdampInputError

    raise FloatdampInputError(flag, value, allowed)


def _emit(result: dict, as_json: bool, lines: list[str]) -> None:
    if as_json:
        print(json.dumps(result, indent=2, allow_nan=False))
    else:
        print("\n".join(lines))


def _json_number(v):
    return None if v is None or (isinstance(v, float) and math.isnan(v)) else v


def _unit_keys(params: dict) -> dict:
    from harness.study import PARAMETER_KEYS

    return {PARAMETER_KEYS[n]: float(v) for n, v in params.items()}


# ---------------------------------------------------------------- validation (one place)
def _check_hydro(value):
    """--hydro: a readable hydrodynamic dataset (NetCDF, or the npz an FMU carries)."""
    from floatdamp.hydrodynamics.hydro import as_table

    path = Path(value)
    if not path.is_file():
        _refuse("--hydro", value, "an existing hydrodynamic dataset file (NetCDF)")
    with open(path, "rb") as fh:
        magic = fh.read(4)
    # NetCDF-3 ("CDF"), NetCDF-4/HDF5 and the npz (zip) an FMU carries
    if not (magic.startswith(b"CDF") or magic == b"\x89HDF" or magic.startswith(b"PK")):
        _refuse("--hydro", value, "a hydrodynamic dataset in NetCDF as written by "
                "`floatdamp hydro compute` (this file is not NetCDF)")
    try:
        table = as_table(str(path))
    except Exception as exc:  # xarray/netCDF/h5py raise many types; none is our bug
        reason = " ".join(str(exc).split())[:160] or type(exc).__name__
        _refuse("--hydro", value, f"a hydrodynamic dataset in NetCDF as written by "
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
    table = _check_hydro(hydro) if hydro is not None else None
    # damper values: only those the configuration has, in their physical range
    params = getattr(args, "params", None) or {}
    if params:
        from floatdamp.dynamics.model import check_damper

        names = TUNABLES[config]
        for name, v in params.items():
            if name not in names:
                _refuse(f"--param {name}", v, f"a parameter of {config}: "
                        + (", ".join(names) if names else "none (the baseline has no damper)"))
            if getattr(args, name, None) is not None and name in DAMPER_UNITS:
                _refuse(f"--param {name}", v, f"one value per parameter (--{name} is given)")
            try:
                check_damper(config, name, v)
            except FloatdampInputError as exc:
                _refuse(f"--param {name}", v, exc.allowed)
    for name in DAMPER_UNITS:
        v = getattr(args, name, None)
        if v is None:
            continue
        if config is not None and name not in TUNABLES[config]:
            has = " and ".join(f"--{n}" for n in TUNABLES[config]) or "no damper values"
            _refuse(f"--{name}", v, f"no --{name} with --config {config} (it has {has})")
        check_range(f"--{name}", v, 0.0, math.inf, lo_open=name == "b", hi_open=True)
    mu = getattr(args, "mass_ratio", None)
    if mu is not None:
        if config == "baseline":
            _refuse("--mass-ratio", mu, "no --mass-ratio with --config baseline (it has no "
                    "damper)")
        # a damper without mass cannot be tuned: optimize and design need mu > 0
        check_range("--mass-ratio", mu, MASS_RATIO_RANGE[0], MASS_RATIO_RANGE[1],
                    lo_open=cmd in ("optimize", "design"))
    mus = getattr(args, "mass_ratios", None)
    if mus is not None:
        if not mus:
            _refuse("--mass-ratios", [], "one or more values in (0, 0.5]")
        for m in mus:
            check_range("--mass-ratios", m, MASS_RATIO_RANGE[0], MASS_RATIO_RANGE[1],
                        lo_open=True)
        if len({round(m, 10) for m in mus}) != len(mus):
            _refuse("--mass-ratios", mus, "distinct values")
    # coefficient frequencies: inside the hydro data
    lo, hi = (table or _shipped()).frequency_range
    for flag, attr in (("--omega", "omega"), ("--omega-heave", "omega_heave"),
                       ("--omega-pitch", "omega_pitch")):
        v = getattr(args, attr, None)
        if v is not None:
            check_range(flag, v, lo, hi)
    # where the work runs
    backend = _backend_name(args) if hasattr(args, "backend") else None
    build_dir = getattr(args, "build_dir", None)
    verify = getattr(args, "verify", False)
    if verify is None:  # study's default: verify linear models through the FMU
        verify = not _nonlinear(_model_options(args))
    uses_fmus = backend in ("fmu", "native") or bool(verify)
    if build_dir is not None:
        if not uses_fmus:
            _refuse("--build-dir", build_dir, f"no --build-dir with --backend {backend}"
                    + (" and --no-verify" if cmd == "study" else "") + " (no FMU is used)")
        from harness.backends import check_build_dir

        check_build_dir(build_dir, "--build-dir")
    workers = getattr(args, "workers", None)
    if workers is not None:
        if getattr(args, "scheduler", None):
            _refuse("--workers", workers, "no --workers with --scheduler (the Dask cluster's "
                    "workers run the cells)")
        if workers < 1:
            _refuse("--workers", workers, "an integer >= 1")
    for attr in ("out",):
        v = getattr(args, attr, None)
        if v is not None and Path(v).exists() and not Path(v).is_dir() and cmd != "hydro":
            _refuse("--out", v, "a folder (it is a file)")


def _shipped():
    from floatdamp.hydrodynamics.hydro import shipped_table

    return shipped_table()


# ---------------------------------------------------------------- hydro
def cmd_hydro_compute(args) -> int:
    from floatdamp.errors import check_range

    check_range("--panel-size", args.panel_size, 0.2, 10.0)
    check_range("--omega-min", args.omega_min, 0.0, 10.0, lo_open=True)
    check_range("--omega-step", args.omega_step, 0.0, 10.0, lo_open=True)
    check_range("--omega-max", args.omega_max, args.omega_min, 10.0)
    if args.jobs < 1:
        _refuse("--jobs", args.jobs, "an integer >= 1")
    out = Path(args.out)
    if out.is_dir() or not out.parent.is_dir():
        _refuse("--out", args.out, "a NetCDF file path in an existing folder")
    existed = out.exists()
    try:  # before an hour of solving, not after
        with open(out, "ab"):
            pass
    except OSError as exc:
        _refuse("--out", args.out, f"a writable file path ({exc.strerror or exc})")
    finally:
        if not existed and out.exists() and out.stat().st_size == 0:
            out.unlink()
    try:
        from floatdamp.hydrodynamics import bem
        import capytaine  # noqa: F401
    except ImportError:
        return _fail("Capytaine is not installed: pip install -e \".[bem]\"")

    top = min(1.5, args.omega_max)
    omegas = np.round(np.concatenate([np.arange(args.omega_min, top + 1e-9, args.omega_step),
                                      np.arange(1.6, args.omega_max + 1e-9, 0.1)]), 6)
    ds = bem.compute(omegas, panel_size=args.panel_size, n_jobs=args.jobs,
                     pontoons=not args.no_pontoons, braces=args.braces,
                     progress=not args.quiet)
    try:
        ds.to_netcdf(out)
    except OSError as exc:
        _refuse("--out", args.out, f"a writable NetCDF file path ({exc.strerror or exc})")
    print(f"wrote {out}: {ds.sizes['omega']} frequencies, {ds.attrs['mesh_nb_faces']} panels")
    return 0


# ---------------------------------------------------------------- modes
#: What the modes of a model with drag leave out.
MODES_DRAG_NOTE = ("the damping ratios leave out Morison drag: quadratic in velocity, it has "
                   "no linear part about rest, and its equivalent linear damping depends on "
                   "the motion's amplitude (a decay's: `floatdamp decay`, with its period and "
                   "damping ratio; a sea's: `floatdamp sea`)")


def cmd_modes(args) -> int:
    from floatdamp.dynamics.model import SemisubModel
    from floatdamp.dynamics.modes import mode_shares, natural_modes
    from floatdamp.hydrodynamics.hydro import as_table

    kwargs = _model_kwargs(args)
    kwargs["hydro"] = as_table(kwargs.get("hydro"))  # read once
    res = natural_modes(args.config, omega=args.omega, **kwargs)
    names, shares = [], []
    for T, w in zip(res["periods_s"], res["omega_rad_s"]):
        lin = SemisubModel(args.config, omega=w, **kwargs).linear()
        periods, _, V = lin.modes()
        s = mode_shares(lin, V[:, int(np.argmin(np.abs(periods - T)))])
        shares.append(s)
        names.append(max(s, key=s.get))
    # a platform motion that no mode is dominated by (the oc4 TID's pitch, whose energy sits
    # mostly in the dampers) names the mode with most of it: "pitch-damper"
    for dof in ("surge", "heave", "pitch"):
        if shares and dof not in names:
            j = max(range(len(shares)), key=lambda i: shares[i][dof])
            if shares[j][dof] >= 0.05 and names[j] == "damper":
                names[j] = f"{dof}-damper"
    res.update(mode_names=names, mode_shares=shares,
               mass_ratio=kwargs.get("mass_ratio") if args.config != "baseline" else None)
    drag = bool(kwargs.get("drag"))
    res["drag_included"] = False if drag else None
    if drag:
        res["note"] = MODES_DRAG_NOTE
    lines = [f"{args.config}: natural periods and damping ratios (linear model"
             + ("; WITHOUT drag damping" if drag else "") + ")"]
    width = max(6, *(len(n) for n in names)) if names else 6
    for T, z, w, name, s in zip(res["periods_s"], res["damping_ratios"], res["omega_rad_s"],
                                names, shares):
        mix = ", ".join(f"{g} {100 * v:.0f} %" for g, v in
                        sorted(s.items(), key=lambda kv: -kv[1]) if v >= 0.05)
        lines.append(f"  {name:{width}s}  T = {T:9.3f} s   zeta = {z:<10.4g}  "
                     f"(coefficients at {w:.4f} rad/s; energy {mix})")
    if drag:
        lines.append(f"  note: {MODES_DRAG_NOTE}")
    _emit(res, args.json, lines)
    return 0


#: Why --omega is refused with Cummins radiation (decay, sea).
NO_OMEGA_CUMMINS = ("no --omega with Cummins radiation (--model oc4 or --radiation cummins: "
                    "the added mass at infinite frequency and the radiation memory replace the "
                    "coefficients at one frequency)")


def _cummins(args) -> bool:
    return _model_options(args).get("radiation") == "cummins"


def _sea_flags_text(hs, tp, gamma) -> str:
    return f"--hs {hs:g} --tp {tp:g} --gamma {gamma:g}"


def _named_sea_error(exc, sea_flags: str, args=None):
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


def _check_out_file(flag: str, value) -> Path:
    """A file path to write later: its folder exists and it is not a folder (refused before
    any work)."""
    path = Path(value)
    if path.is_dir() or not path.parent.is_dir():
        _refuse(flag, value, "a file path in an existing folder")
    return path


def _write_atomic_csv(flag: str, path: Path, columns: dict) -> None:
    """Columns of equal length as CSV, written to a unique temporary name and renamed."""
    import os
    import tempfile

    data = np.column_stack(list(columns.values()))
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".part", dir=path.parent)
    try:
        with os.fdopen(fd, "w") as fh:
            np.savetxt(fh, data, delimiter=",", header=",".join(columns), comments="",
                       fmt="%.10g")
        os.replace(tmp, path)
    except OSError as exc:
        Path(tmp).unlink(missing_ok=True)
        _refuse(flag, str(path), f"a writable file path ({exc.strerror or exc})")
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def cmd_sea(args) -> int:
    from floatdamp.dynamics.model import DEFAULT_OMEGA
    from floatdamp.dynamics.spectral import (OUTPUT_POINTS, response_amplitude_operators,
                                             sea_response)
    from floatdamp.errors import FloatdampInputError

    kwargs = _model_kwargs(args)
    cummins = _cummins(args)
    if args.omega is not None:
        if cummins:
            _refuse("--omega", args.omega, NO_OMEGA_CUMMINS)
        kwargs["omega"] = args.omega
    _check_sea_flags(args.hs, args.tp, args.gamma, args.hydro, calm_ok=True)
    rao = _check_out_file("--rao", args.rao) if args.rao else None
    try:
        res = sea_response(args.config, hs=args.hs, tp=args.tp, gamma=args.gamma,
                           **dict(kwargs))
        table = response_amplitude_operators(args.config, res, **dict(kwargs)) if rao else None
    except FloatdampInputError as exc:
        raise _named_sea_error(exc, _sea_flags_text(args.hs, args.tp, args.gamma),
                               args) from None
    params = _damper_values(args.config, kwargs)
    omega = None if cummins else kwargs.get("omega", DEFAULT_OMEGA)
    res.update(model=args.model, mass_ratio=kwargs.get("mass_ratio"),
               parameters=_unit_keys(params), omega_rad_s=omega,
               points={k: v for k, v in OUTPUT_POINTS.items() if k in res["std"]},
               rao_csv=str(rao) if rao else None)
    if rao:
        _write_atomic_csv("--rao", rao, table)
        res["rao_frequencies"] = len(table["omega_rad_s"])
    std = res["std"]
    coeffs = ("Cummins radiation" if cummins else
              f"coefficients at omega = {omega:.4f} rad/s")
    lines = [f"{args.config} in a JONSWAP sea Hs {args.hs:g} m, Tp {args.tp:g} s, gamma "
             f"{args.gamma:g} ({args.model} model, linearised, {coeffs}; {res['grid_points']} "
             f"frequencies over {res['band_rad_s'][0]:.3f}-{res['band_rad_s'][1]:.3f} rad/s"
             + (f", drag linearised in {res['drag_iterations']} iterations" if
                res["drag_iterations"] else "") + ")"]
    if params:
        lines.append(f"  dampers: mu = {res['mass_ratio']:g}, " + ", ".join(
            f"{k} = {v:g} {_unit(k)}" for k, v in params.items()))
    lines.append("  standard deviations:")
    lines += [f"  {k:28s} {v:.6g}" + (f"  ({OUTPUT_POINTS[k]})" if k in OUTPUT_POINTS
                                       and k.startswith("surge") else "")
              for k, v in std.items()]
    if rao:
        lines.append(f"  RAOs (per metre of wave amplitude, CG and still-water point) at "
                     f"{res['rao_frequencies']} frequencies: {rao}")
    _emit(res, args.json, lines)
    return 0


def _model_kwargs(args) -> dict:
    """SemisubModel arguments common to several sub-commands (validated already)."""
    from floatdamp.dynamics.model import DEFAULT_PARAMETERS

    kw = dict(_model_options(args))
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


def _damper_values(config: str, kw: dict) -> dict:
    """Every damper value of ``config``: the network's defaults, then the values typed
    (``--k`` ... and ``--param``) as :func:`_model_kwargs` holds them."""
    from floatdamp.mechanics.networks import defaults

    values = defaults(config)
    values.update({n: kw[n] for n in DAMPER_UNITS if n in kw})
    values.update(kw.get("params", {}))
    return values


# ---------------------------------------------------------------- decay / optimize
def _model_options(args) -> dict:
    """The model options of ``args``: the ``--model`` preset with the finer flags on top."""
    from floatdamp.dynamics.model import model_options

    if not hasattr(args, "model"):
        return {}
    return model_options(args.model, radiation=args.radiation, drag=args.drag,
                         mooring=args.mooring)


def _nonlinear(options: dict) -> bool:
    from floatdamp.dynamics.model import options_need_nonlinear

    return options_need_nonlinear(options)


def _backend_name(args) -> str:
    """``--backend``, or its default: exact for linear models; with drag or nonlinear mooring
    the physics core, except in ``study``, whose hundreds of nonlinear decays run through the
    native FMUs when gcc can build them (the oc4 study: 5 min against 13 min; the two agree
    to 1e-12, tests/test_native_oc4.py)."""
    import shutil

    if getattr(args, "backend", None):
        return args.backend
    if not _nonlinear(_model_options(args)):
        return "exact"
    return "native" if args.command == "study" and shutil.which("gcc") else "core"


def _omega_for(args, test: str) -> float:
    if args.omega is not None:
        return args.omega
    from floatdamp.dynamics.modes import resonant_omega

    return resonant_omega(test, hydro=args.hydro)


def _backend(args, configs):
    """The backend of ``args``, with the FMUs of ``configs`` built if missing."""
    from harness.backends import ensure_fmus, make_backend

    backend = make_backend(_backend_name(args), args.build_dir, args.hydro,
                           _model_options(args))
    ensure_fmus(backend, configs=configs,
                progress=(lambda m: None) if getattr(args, "quiet", False) else None)
    return backend


def _typed_dampers(args) -> str:
    typed = [f"--{n} {getattr(args, n):g}" for n in DAMPER_UNITS
             if getattr(args, n, None) is not None]
    typed += [f"--param {n}={v:g}" for n, v in (getattr(args, "params", None) or {}).items()]
    return ", ".join(typed)


def cmd_decay(args) -> int:
    from floatdamp.dynamics.model import SemisubModel
    from harness.backends import AGREEMENT, agrees_with_exact
    from harness.fmu_runner import FMURunError
    from harness.study import RMS_UNIT, rms_units

    kw = _model_kwargs(args)
    mu = kw.get("mass_ratio")
    cummins = _cummins(args)
    if cummins and args.omega is not None:
        _refuse("--omega", args.omega, NO_OMEGA_CUMMINS)
    omega = _omega_for(args, args.test)  # with Cummins unused by the model, passed along
    params = _damper_values(args.config, kw)
    SemisubModel(args.config, mass_ratio=mu, omega=omega, hydro=args.hydro, params=params)
    backend = _backend(args, (args.config,))
    try:
        rms = backend.rms(args.config, args.test, mu, omega, params)
    except FMURunError as exc:
        typed = _typed_dampers(args) or "these damper values"
        return _fail(f"{typed} not allowed with --backend {backend.name}: the FMU refused the "
                     f"run ({' '.join(str(exc).split())[:200]}); use --backend exact")
    options = _model_options(args)
    if backend.name not in ("exact", "core") and not _nonlinear(options):
        ok, exact = agrees_with_exact(backend, args.config, args.test, mu, omega, params, rms,
                                      hydro=args.hydro)
        if not ok:
            typed = _typed_dampers(args) or "these damper values"
            return _fail(f"{typed} not allowed with --backend {backend.name}: its time "
                         f"stepping gives RMS {rms_units(args.test, rms):.7g} against the "
                         f"exact {rms_units(args.test, exact):.7g} {RMS_UNIT[args.test]} "
                         f"(more than {AGREEMENT:g} apart; the damper is too stiff for a "
                         "matrix-exponential step); use --backend exact")
    unit = RMS_UNIT[args.test]
    # period and damping from the time series of the physics core's simulation
    from floatdamp.dynamics.analysis import log_decrement_damping, zero_upcrossing_period
    from harness.backends import CoreBackend

    core = CoreBackend(args.hydro, options)
    traj = backend.last_trajectory if getattr(backend, "last_trajectory", None) else \
        core.trajectory(args.config, args.test, mu, omega, params)
    x = traj.heave if args.test == "heave" else traj.pitch
    period, zeta = zero_upcrossing_period(traj.t, x), log_decrement_damping(traj.t, x)
    if args.csv:
        _write_decay_csv(args.csv, traj, args.config != "baseline")
    res = {"config": args.config, "test": args.test, "backend": backend.name,
           "model": args.model, "options": {k: v for k, v in options.items()},
           "mass_ratio": mu, "omega_rad_s": None if cummins else omega,
           "parameters": _unit_keys(params),
           "rms": rms_units(args.test, rms), "rms_unit": unit,
           "period_s": _json_number(period), "damping_ratio": _json_number(zeta),
           "hydro": _hydro_name(args.hydro)}
    coeffs = "Cummins radiation" if cummins else f"omega = {omega:.4f} rad/s"
    _emit(res, args.json, [f"{args.config} {args.test} decay ({backend.name} backend, "
                           f"{coeffs}): RMS = {res['rms']:.6g} {unit}"])
    return 0


def _write_decay_csv(path, traj, dampers: bool) -> None:
    """The decay's time series in SI with pitch in degrees (columns name their units)."""
    cols = {"time_s": traj.t, "surge_m": traj.surge, "heave_m": traj.heave,
            "pitch_deg": np.degrees(traj.pitch)}
    if dampers:
        s = traj.strokes()
        cols.update({f"stroke_{i}_m": s[:, j] for j, i in enumerate((2, 3, 4))})
    data = np.column_stack(list(cols.values()))
    try:
        np.savetxt(path, data, delimiter=",", header=",".join(cols), comments="", fmt="%.10g")
    except OSError as exc:
        _refuse("--csv", path, f"a writable file path ({exc.strerror or exc})")


def _hydro_name(hydro):
    from harness.backends import hydro_label

    return hydro_label(hydro) or "shipped"


def _weights(text) -> dict:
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
        _refuse("--weights", text, "heave=W,pitch=W (W >= 0, not both 0)")
    out = {"heave": out.get("heave", 0.0), "pitch": out.get("pitch", 0.0)}
    if any(not (math.isfinite(w) and w >= 0) for w in out.values()) or sum(out.values()) <= 0:
        _refuse("--weights", text, "heave=W,pitch=W (W >= 0, not both 0)")
    return out


def _sea_result_lines(res) -> list[str]:
    """Text of an optimize_sea result (raw parameter names, before :func:`_sea_json`)."""
    lines = [f"{res['config']} mu = {res['mass_ratio']:g}: sea objective {res['objective']:.6g} "
             f"(1 = baseline; {res['evaluations']} evaluations, weights "
             f"{res['weights']})",
             "  " + ", ".join(f"{k} = {v:.6g} {_unit(k)}"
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


def _sea_json(res) -> dict:
    """An optimize_sea result with unit-carrying keys, as decay and sea name them:
    ``parameters``/``bounds`` ``k_N_per_m`` ..., ``sea_states[]`` ``hs_m``, ``tp_s``."""
    from harness.study import PARAMETER_KEYS

    out = dict(res)
    out["parameters"] = _unit_keys(res["parameters"])
    out["bounds"] = {PARAMETER_KEYS[n]: v for n, v in res["bounds"].items()}
    out["sea_states"] = [{("hs_m" if k == "hs" else "tp_s" if k == "tp" else k): v
                          for k, v in s.items()} for s in res["sea_states"]]
    return out


def _progress(args):
    return None if getattr(args, "quiet", False) else (lambda m: print(m, file=sys.stderr))


def _check_sea_flags(hs, tp, gamma, hydro, calm_ok=False, where=None):
    """The sea of --hs/--tp/--gamma (or of the scatter row ``where``, its columns named) as
    the FMUs check it; a calm sea only where it has an answer (``sea``), not for an
    objective that is a fraction of the calm baseline's motion."""
    from floatdamp.errors import FloatdampInputError
    from harness.ssp import check_sea

    if hs is None or tp is None:
        _refuse("--hs" if hs is None else "--tp", None, "a value with --objective sea / --pareto")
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
        _refuse(f"{where} hs" if where else "--hs", hs, "> 0 m: a calm sea has no motion for "
                "a damper to reduce (the objective is a fraction of the baseline's)")


def _cmd_optimize_sea(args) -> int:
    from harness.sea_design import SeaState, optimize_sea

    for flag, value in (("--test", args.test), ("--backend", args.backend),
                        ("--omega", args.omega)):
        if value is not None:
            _refuse(flag, value, "no value with --objective sea (frequency domain, "
                    "coefficients of the --model)")
    if args.cross_check:
        _refuse("--cross-check", True, "no cross-check with --objective sea")
    _check_sea_flags(args.hs, args.tp, args.gamma, args.hydro)
    if args.max_stroke is not None:
        from floatdamp.errors import check_range

        check_range("--max-stroke", args.max_stroke, 0.0, math.inf, lo_open=True)
    flags = _sea_flags_text(args.hs, args.tp, args.gamma)
    res = optimize_sea(args.config, args.mass_ratio,
                       [SeaState(args.hs, args.tp, args.gamma, source=flags)],
                       weights=_weights(args.weights), model=args.model,
                       options={k: v for k, v in _model_options(args).items()},
                       hydro=args.hydro, max_stroke=args.max_stroke, progress=_progress(args))
    res["model"] = args.model
    _emit(_sea_json(res), args.json, _sea_result_lines(res))
    return 0


def cmd_design(args) -> int:
    from harness.sea_design import SeaState, optimize_sea, pareto_front, read_scatter

    weights = _weights(args.weights)
    if args.max_stroke is not None:
        from floatdamp.errors import check_range

        check_range("--max-stroke", args.max_stroke, 0.0, math.inf, lo_open=True)
    if args.pareto:
        if args.scatter:
            _refuse("--scatter", args.scatter, "no --scatter with --pareto (one sea state)")
        if args.weights:
            _refuse("--weights", args.weights, "no --weights with --pareto (it sweeps them)")
        _check_sea_flags(args.hs, args.tp, 3.3, args.hydro)
        if not 2 <= args.points <= 50:
            _refuse("--points", args.points, "an integer in [2, 50]")
        out = Path(args.out or "design")
        flags = _sea_flags_text(args.hs, args.tp, 3.3)
        rows = pareto_front(args.config, args.mass_ratio, SeaState(args.hs, args.tp,
                                                                   source=flags),
                            n=args.points, model=args.model, options=_model_options(args),
                            hydro=args.hydro, max_stroke=args.max_stroke,
                            progress=_progress(args))
        created = not out.exists()
        out.mkdir(parents=True, exist_ok=True)  # after the work: a refused run leaves none
        csv_path, png = out / f"pareto_{args.config}.csv", out / f"pareto_{args.config}.png"
        try:
            _write_pareto(rows, csv_path, png, args)
        except BaseException:
            if created:
                import shutil

                shutil.rmtree(out, ignore_errors=True)
            raise
        res = {"config": args.config, "mass_ratio": args.mass_ratio, "front": rows,
               "csv": str(csv_path), "figure": str(png)}
        _emit(res, args.json, [f"{len(rows)} optima on the front: {csv_path}, {png}"] + [
            f"  w_heave {r['weight_heave']:.3f}: heave std {r['heave_std_m']:.4g} m, pitch std "
            f"{r['pitch_std_deg']:.4g} deg" for r in rows])
        return 0
    if not args.scatter:
        _refuse("--scatter", None, "a CSV of sea states (hs, tp, probability), or --pareto")
    for flag in ("hs", "tp"):
        if getattr(args, flag) is not None:
            _refuse(f"--{flag}", getattr(args, flag), "no value with --scatter (the file "
                    "gives the sea states)")
    out = Path(args.out) if args.out else None
    states = read_scatter(args.scatter)
    for st in states:
        _check_sea_flags(st.hs, st.tp, st.gamma, args.hydro, where=st.source)
    res = optimize_sea(args.config, args.mass_ratio, states, weights=weights, model=args.model,
                       options=_model_options(args), hydro=args.hydro,
                       max_stroke=args.max_stroke, progress=_progress(args))
    res["model"] = args.model
    lines = _sea_result_lines(res)
    res = _sea_json(res)
    if out is not None:  # the result, as --json prints it, into DIR
        path = out / f"design_{args.config}.json"
        res["result_json"] = str(path)
        _write_atomic_text("--out", out, path, json.dumps(res, indent=2, allow_nan=False))
        lines.append(f"  written to {path}")
    _emit(res, args.json, lines)
    return 0


def _write_atomic_text(flag: str, folder: Path, path: Path, text: str) -> None:
    """``text`` into ``path`` (``folder`` created if missing, removed again if the write
    fails), by a unique temporary name and a rename."""
    import os
    import tempfile

    created = not folder.exists()
    try:
        folder.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".part", dir=folder)
        try:
            with os.fdopen(fd, "w") as fh:
                fh.write(text + "\n")
            os.replace(tmp, path)
        finally:
            Path(tmp).unlink(missing_ok=True)
    except OSError as exc:
        if created:
            import shutil

            shutil.rmtree(folder, ignore_errors=True)
        _refuse(flag, str(folder), f"a writable folder ({exc.strerror or exc})")


def _write_pareto(rows, csv_path, png, args):
    import csv as _csv

    from harness.sea_design import pareto_figure

    with open(csv_path, "w", newline="") as f:
        w = _csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        for r in rows:
            w.writerow({k: repr(v) for k, v in r.items()})
    fig = pareto_figure(rows, f"{args.config.upper()}, μ = {args.mass_ratio:g}: heave-pitch "
                        f"Pareto front ({args.model} model)\nJONSWAP H$_s$ = {args.hs:g} m, "
                        f"T$_p$ = {args.tp:g} s, γ = 3.3")
    fig.savefig(png, dpi=130)


def cmd_optimize(args) -> int:
    from floatdamp.dynamics.model import SemisubModel

    if args.objective == "sea":
        return _cmd_optimize_sea(args)
    for flag in ("hs", "tp", "weights", "max_stroke"):
        if getattr(args, flag) is not None:
            _refuse("--" + flag.replace("_", "-"), getattr(args, flag),
                    "no value with --objective decay (use --objective sea)")
    if args.test is None:
        _refuse("--test", None, "heave or pitch with --objective decay")
    from harness.optimize import on_bounds, optimize_cell, search_bounds
    from harness.study import PARAMETER_KEYS, RMS_UNIT, rms_units

    mu = args.mass_ratio
    omega = _omega_for(args, args.test)
    SemisubModel(args.config, mass_ratio=mu, omega=omega, hydro=args.hydro)
    backend = _backend(args, ("baseline", args.config))
    opt = optimize_cell(args.config, args.test, mu, omega, backend, hydro=args.hydro,
                        with_cross_check=args.cross_check)
    unit = RMS_UNIT[args.test]
    box = search_bounds(mu, config=args.config)
    flags = on_bounds(opt.parameters, box)
    res = {"config": args.config, "test": args.test, "backend": backend.name,
           "model": args.model, "options": _model_options(args),
           "mass_ratio": mu, "omega_rad_s": omega, "rms": rms_units(args.test, opt.rms),
           "baseline_rms": rms_units(args.test, opt.baseline_rms), "rms_unit": unit,
           "reduction_pct": opt.reduction_pct, "parameters": _unit_keys(opt.parameters),
           "evaluations": opt.evaluations, "on_bound": flags,
           "bounds": {PARAMETER_KEYS[n]: list(box[n]) for n in opt.parameters},
           "hydro": _hydro_name(args.hydro)}
    lines = [f"{args.config} {args.test}, mu = {mu:g}, omega = {omega:.4f} rad/s "
             f"({backend.name} backend, {opt.evaluations} evaluations)",
             "  " + ", ".join(f"{k} = {v:.6g} {_unit(k)}"
                              for k, v in opt.parameters.items()),
             f"  RMS = {res['rms']:.6g} {unit} (baseline {res['baseline_rms']:.6g} {unit}), "
             f"reduction {opt.reduction_pct:.2f} %"]
    for f in flags:
        name, side = f.split(":")
        lo, hi = box[name]
        lines.append(f"  {name} is on the {side} search bound of [{lo:g}, {hi:g}] "
                     f"{_unit(name)}: the optimum may lie beyond it")
    from harness.design_metrics import optimum_metrics

    d = optimum_metrics(args.config, args.test, mu, omega, opt.parameters,
                        options=_model_options(args), hydro=args.hydro, backend=backend,
                        rms=lambda p: backend.rms(args.config, args.test, mu, omega, p))
    res["design"] = d
    tm, mis = d["tuned_mode"], d.get("mistuning_rms_change_pct", {})
    lines += [f"  stroke: max {d['stroke_max_m']:.3g} m, RMS {d['stroke_rms_m']:.3g} m (free "
              f"stroke in the column {d['free_stroke_m']:.3g} m"
              + (", EXCEEDED" if d["exceeds_free_stroke"] else "") + f"); peak damper force "
              f"{d['damper_force_max_N']:.3g} N",
              f"  tuned mode: T = {tm['period_s']:.3f} s, zeta = {tm['damping_ratio']:.3g}; "
              + ("RMS change with " + ", ".join(f"{k[:-4]} {k[-4:-1]} %: {v:+.2f} %"
                                                 for k, v in mis.items()) if mis else "")]
    if opt.cross_check:
        cc = dict(opt.cross_check)
        cc["rms"] = rms_units(args.test, cc["rms"])
        cc["parameters"] = _unit_keys(cc["parameters"])
        res["cross_check"] = cc
        lines.append(f"  cross-check ({cc['optimizer']}): RMS = {cc['rms']:.6g} {unit}, "
                     f"{'agrees' if cc['agrees'] else 'FOUND A BETTER OPTIMUM'}")
    _emit(res, args.json, lines)
    return 0


# ---------------------------------------------------------------- study
def cmd_study(args) -> int:
    from floatdamp.mechanics.networks import load_network
    from harness.study import read_rows, run_study

    for path in args.networks or ():
        load_network(path)  # a bad file is refused before any work

    kwargs = {}
    if args.mass_ratios:
        kwargs["mass_ratios"] = args.mass_ratios
    if args.networks:
        kwargs["networks"] = args.networks
    out = Path(args.out)
    if args.preset:
        if args.model != "paper" or args.omega_heave is not None or \
                args.omega_pitch is not None:
            _refuse("--preset", args.preset, "the paper model without --omega-heave/"
                    "--omega-pitch (the preset calibrates them)")
        cal = _preset_frequencies(args, out)
        args.omega_heave, args.omega_pitch = cal["heave"], cal["pitch"]
    try:
        rows = run_study(out, omega_heave=args.omega_heave, omega_pitch=args.omega_pitch,
                         backend=_backend_name(args), workers=args.workers or 1,
                         scheduler=args.scheduler, build_dir=args.build_dir, hydro=args.hydro,
                         verify=(not _nonlinear(_model_options(args)) if args.verify is None
                                 else args.verify), options=_model_options(args),
                         progress=not args.quiet,
                         notice=(lambda m: None) if args.quiet else None, **kwargs)
    except KeyboardInterrupt:
        try:
            from harness.study import CONFIGS, study_columns

            own = tuple(load_network(p).name for p in args.networks or ())
            n = len(read_rows(out / "study.csv", study_columns(CONFIGS + own)))
        except Exception:
            n = 0
        print(f"floatdamp: interrupted: {n} cells saved in {out / 'study.csv'}; rerun the "
              "same command to resume", file=sys.stderr)
        return 130
    res = {"cells": len(rows), "backend": _backend_name(args), "model": args.model,
           "study_csv": str(out / "study.csv"),
           "study_nc": str(out / "study.nc"), "report": str(out / "report.md"),
           "mass_ratios": sorted({r["mass_ratio"] for r in rows}),
           "omega_rad_s": {t: next((r["omega_rad_s"] for r in rows if r["test"] == t), None)
                           for t in ("heave", "pitch")}, "hydro": _hydro_name(args.hydro)}
    if args.preset:
        _append_side_by_side(out, rows)
    _emit(res, args.json, [f"{len(rows)} cells in {out / 'study.csv'}; "
                           f"report: {out / 'report.md'}"])
    return 0


# ---------------------------------------------------------------- build
def _build_native_turbine(folder: Path, fmi: int, say) -> list[Path]:
    """The native Wind and Rotor5MW FMUs in ``folder`` (Rotor5MW only with ROSCO installed:
    said, not refused, as the platform FMUs need no ROSCO)."""
    from floatdamp.aero.rotor import installed_rosco_files
    from harness.native_rotor import build_native_rotor_fmu
    from harness.native_wind import build_native_wind_fmu

    paths = [build_native_wind_fmu(folder, fmi)]
    say(f"built {paths[-1]}")
    try:
        installed_rosco_files()
    except FileNotFoundError as exc:
        say(f"Rotor5MW not built: {exc}")
        return paths
    paths.append(build_native_rotor_fmu(folder, fmi))
    say(f"built {paths[-1]}")
    return paths


def cmd_build(args) -> int:
    from floatdamp.engine.variables import MODEL_NAMES
    from floatdamp.errors import FloatdampInputError
    from harness.backends import record_build

    out = Path(args.out)
    own = []
    if args.networks:
        from floatdamp.mechanics.networks import load_network

        own = [load_network(path).name for path in args.networks]
    configs = tuple(dict.fromkeys((args.config or ([] if own else list(MODEL_NAMES))) + own))
    if args.fmi == 3 and not args.native:
        raise FloatdampInputError("--fmi", 3, "2 without --native (the Python FMUs are FMI 2.0, "
                                  "pythonfmu's); use --native --fmi 3")
    folder = (out / ("native-fmi3" if args.fmi == 3 else "native")) if args.native else out
    created = [p for p in (out, folder) if not p.exists()]
    say = (lambda m: None) if args.quiet else print
    try:
        try:
            folder.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise FloatdampInputError("out", args.out, "a folder that can be created "
                                      f"({exc.strerror or exc})") from None
        if args.native:
            from harness.native import build_native_all

            paths = build_native_all(folder, configs=configs, hydro=args.hydro, progress=say,
                                     fmi=args.fmi)
            if args.config is None and not own:  # the whole turbine: Wind and Rotor5MW too
                paths += _build_native_turbine(folder, args.fmi, say)
        else:
            from harness.build import build_all, build_force_source

            paths = build_all(folder, configs=configs, hydro=args.hydro, progress=say)
            if args.config is None and not own:
                say(f"built {build_force_source(folder)}")
        record_build(folder, paths, auto=False, hydro=args.hydro)
    except RuntimeError as exc:  # a failed pythonfmu or gcc run: its first line
        for p in reversed(created):
            try:
                p.rmdir()
            except OSError:
                pass
        return _fail(str(exc).strip().splitlines()[0])
    except BaseException:
        for p in reversed(created):  # leave no empty folder behind
            try:
                p.rmdir()
            except OSError:
                pass
        raise
    return 0


# ---------------------------------------------------------------- parser
def _parents() -> dict:
    """Option groups shared by several sub-commands, each declared once."""
    P = {}

    def parent(name):
        P[name] = argparse.ArgumentParser(add_help=False, formatter_class=_Help)
        return P[name]

    from floatdamp.dynamics.model import DEFAULT_PARAMETERS, MODELS, MOORING_MODELS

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
    p.add_argument("--backend", choices=("exact", "core", "fmu", "native"),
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
    p.add_argument("--radiation", choices=("constant", "cummins"),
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
    p.add_argument("--test", required=True, choices=("heave", "pitch"),
                   help="free decay: heave 1 m or pitch 5 deg, 250 s sampled every 0.01 s")
    p = parent("test_decay")
    p.add_argument("--test", choices=("heave", "pitch"),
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


def build_parser() -> argparse.ArgumentParser:
    import floatdamp

    P = _parents()
    top = _Parser(prog="floatdamp", formatter_class=_Help,
                  description="Tuned mass and inerter dampers in the OC4 DeepCwind "
                              "semisubmersible: FMUs, free decays, optimisation, the "
                              "mass-ratio study.",
                  epilog="`floatdamp COMMAND --help` lists every option with its unit and "
                         "default. Bad input: status 2 and one line naming the option.")
    top.add_argument("--version", action="version", version=f"floatdamp {floatdamp.__version__}",
                     help="print the version and exit")
    sub = top.add_subparsers(dest="command", parser_class=_Parser, metavar="COMMAND")

    def command(name, help, parents=(), **kw):
        return sub.add_parser(name, help=help, description=help,
                              parents=[P[p] for p in parents], formatter_class=_Help, **kw)

    hydro = command("hydro", "hydrodynamic coefficients")
    hsub = hydro.add_subparsers(dest="hydro_command", required=True, parser_class=_Parser,
                                metavar="SUBCOMMAND")
    hc = hsub.add_parser("compute", help="solve radiation for the OC4 hull with Capytaine",
                         parents=[P["quiet"]], formatter_class=_Help)
    hc.add_argument("--out", default="oc4_capytaine.nc", help="output NetCDF path")
    hc.add_argument("--panel-size", type=float, default=1.5, help="column panel size (m)")
    hc.add_argument("--omega-min", type=float, default=0.05, help="lowest frequency (rad/s)")
    hc.add_argument("--omega-step", type=float, default=0.05,
                    help="frequency step up to 1.5 rad/s (rad/s; 0.1 rad/s above)")
    hc.add_argument("--omega-max", type=float, default=2.0, help="highest frequency (rad/s)")
    hc.add_argument("--jobs", type=int, default=1, help="parallel Capytaine processes")
    hc.add_argument("--no-pontoons", action="store_true", dest="no_pontoons",
                    help="columns only (the lower pontoons add ~4.5 %% to A33; default: "
                         "pontoons meshed)")
    hc.add_argument("--braces", action="store_true",
                    help="also panel the inclined cross braces (default: hydrostatics only)")
    hc.set_defaults(func=cmd_hydro_compute)

    bu = command("build", "build the FMUs", parents=("hydro", "quiet"))
    bu.add_argument("--out", default="build", metavar="DIR", help="output folder")
    bu.add_argument("--native", action="store_true",
                    help="build the native C FMUs into DIR/native instead (default: Python "
                         "FMUs)")
    bu.add_argument("--fmi", type=int, choices=(2, 3), default=2,
                    help="FMI version of the native FMUs: 3 writes FMI 3.0 co-simulation "
                         "FMUs of the same models into DIR/native-fmi3 (only with --native; "
                         "default 2)")
    bu.add_argument("--config", nargs="+", choices=CONFIGS,
                    help="build only these platform FMUs (default: all three and "
                         "HarmonicForce)")
    bu.add_argument("--network", action="append", dest="networks", metavar="FILE",
                    help="build the platform FMU of this damper network file (TOML, README "
                         "'Damper networks'), named Semisub<Name in CamelCase>; repeatable, "
                         "with or instead of --config")
    bu.set_defaults(func=cmd_build)

    mo = command("modes", "natural periods and damping ratios of the linear model",
                 parents=("config", "mass_ratio", "dampers", "params", "omega", "model", "hydro",
                          "json"))
    mo.set_defaults(func=cmd_modes)

    de = command("decay", "one free decay and its RMS",
                 parents=("config", "test", "mass_ratio", "dampers", "params", "omega", "model",
                          "backend", "hydro", "json", "quiet"))
    de.add_argument("--csv", metavar="FILE",
                    help="write the time series (time_s, surge_m, heave_m, pitch_deg and the "
                         "strokes stroke_2_m..stroke_4_m with dampers) of the physics core's "
                         "simulation of the same model")
    de.set_defaults(func=cmd_decay)

    se = command("sea", "standard deviations in a JONSWAP sea, frequency domain (linearised "
                 "model; drag by stochastic equivalent linearisation)",
                 parents=("config", "mass_ratio", "dampers", "params", "omega", "model", "hydro", "json"))
    se.add_argument("--hs", type=float, required=True, help="significant wave height (m)")
    se.add_argument("--tp", type=float, required=True, help="peak period (s)")
    se.add_argument("--gamma", type=float, default=3.3, help="JONSWAP peak enhancement, [1, 7]")
    se.add_argument("--rao", metavar="FILE",
                    help="also write the response amplitude operators as CSV: per frequency "
                         "(omega_rad_s, period_s) the surge, heave (m per m of wave amplitude) "
                         "and pitch (deg per m) magnitude and phase (deg, lead over the wave "
                         "elevation at x = 0), at the CG (_cg_) and at the still-water "
                         "reference point (_swl_); with drag at this sea's linearisation")
    se.set_defaults(func=cmd_sea)

    op = command("optimize", "optimal damper parameters by pattern search",
                 parents=("damped", "test_decay", "mass_ratio_required", "omega", "model",
                          "backend", "hydro", "sea_design", "json", "quiet"))
    op.add_argument("--objective", choices=("decay", "sea"), default="decay",
                    help="decay: the RMS of a free decay (--test); sea: heave and pitch "
                         "standard deviations in a JONSWAP sea (--hs, --tp), frequency domain")
    op.add_argument("--hs", type=float, help="significant wave height (m), with --objective sea")
    op.add_argument("--tp", type=float, help="peak period (s), with --objective sea")
    op.add_argument("--gamma", type=float, default=3.3, help="JONSWAP peak enhancement")
    op.add_argument("--cross-check", dest="cross_check", action="store_true",
                    help="confirm the optimum with differential evolution (default: off)")
    op.set_defaults(func=cmd_optimize)

    st = command("study", "the mass-ratio study (resumable)",
                 parents=("model", "backend", "hydro", "json", "quiet"))
    st.add_argument("--omega-heave", type=float, dest="omega_heave", metavar="W",
                    help="coefficient frequency of the heave test (rad/s; default: the "
                         "baseline heave resonance)")
    st.add_argument("--omega-pitch", type=float, dest="omega_pitch", metavar="W",
                    help="coefficient frequency of the pitch test (rad/s; default: the "
                         "baseline pitch resonance)")
    st.add_argument("--mass-ratios", type=float, nargs="*", dest="mass_ratios", metavar="MU",
                    help="mass ratios, each in (0, 0.5] (default: 0.01 0.03 0.05 0.07)")
    st.add_argument("--out", default="results", metavar="DIR",
                    help="output folder (one study per folder; rerun to resume)")
    st.add_argument("--network", action="append", dest="networks", metavar="FILE",
                    help="also study this damper network file (TOML, README 'Damper "
                         "networks') in the same cells after the TMD and TID; repeatable")
    st.add_argument("--workers", type=int, metavar="N",
                    help="local worker processes (default: 1)")
    st.add_argument("--scheduler", metavar="ADDRESS",
                    help="run the cells on a Dask cluster (tcp://host:port; default: local)")
    st.add_argument("--verify", action=argparse.BooleanOptionalAction, default=None,
                    help="re-run every optimum through the Python FMU (default: on for "
                         "linear models, off with drag or MoorDyn, whose RMS already comes "
                         "from a time simulation)")
    st.add_argument("--preset", choices=("lambert-zuo-2023",),
                    help="the reference study: coefficient frequencies calibrated against its "
                         "published tables (cached in --out), paper model, and a side-by-side "
                         "table published vs ours in report.md")
    st.set_defaults(func=cmd_study)

    dg = command("design", "one damper set for a scatter diagram of sea states "
                 "(probability-weighted sea objective), or the heave-pitch Pareto front",
                 parents=("damped", "mass_ratio_required", "model", "hydro", "sea_design",
                          "json", "quiet"))
    dg.add_argument("--scatter", metavar="FILE",
                    help="CSV of sea states: columns hs (m, > 0), tp (s), probability "
                         "(gamma optional)")
    dg.add_argument("--pareto", action="store_true",
                    help="instead: the front of heave std vs pitch std for one sea (--hs, --tp), "
                         "written to --out as pareto_<config>.csv and pareto_<config>.png")
    dg.add_argument("--hs", type=float, help="significant wave height (m), with --pareto")
    dg.add_argument("--tp", type=float, help="peak period (s), with --pareto")
    dg.add_argument("--points", type=int, default=9, help="weights on the front (with --pareto)")
    dg.add_argument("--out", metavar="DIR",
                    help="output folder: --pareto writes pareto_<config>.csv and .png there "
                         "(default: design); --scatter writes design_<config>.json, the result "
                         "as --json prints it (default: none written)")
    dg.set_defaults(func=cmd_design)

    ca = command("calibrate", "the coefficient frequency that reproduces the reference "
                 "study's published reductions", parents=("test", "hydro", "json", "quiet"))
    ca.add_argument("--target", metavar="FILE",
                    help="results CSV (test, config, mass_ratio, rms, unit, reduction_pct) "
                         "instead of the published tables")
    ca.set_defaults(func=cmd_calibrate)

    from harness.cli_system import add_parsers  # system, cosim: harness/cli_system.py

    add_parsers(sub)
    return top


def cmd_calibrate(args) -> int:
    from harness.calibrate import calibrate, read_table

    read_table(args.test, args.target)  # a bad target is refused before any work
    progress = None if args.quiet else (lambda m: print(m, file=sys.stderr))
    res = calibrate(args.test, args.target, hydro=args.hydro, progress=progress)
    lo, hi = res["sharpness"]["within_1pp_rad_s"]
    unit = res["baseline_rms"]["unit"]
    lines = [f"{args.test}: coefficient frequency omega = {res['omega_rad_s']:.4f} rad/s "
             f"(RMS residual {res['rms_residual_pp']:.3f} pp; within 1 pp of it for "
             f"{lo:.4f}-{hi:.4f} rad/s)",
             f"  baseline RMS: published {res['baseline_rms']['published']} {unit}, ours "
             f"{res['baseline_rms']['ours']:.4g} {unit}"]
    for config, cells in res["residual_pp"].items():
        lines.append(f"  {config.upper()} residual (ours - published, pp): " + ", ".join(
            f"mu {mu}: {v:+.2f}" for mu, v in cells.items()))
    lines += [f"  note: {s}" for s in res["consistency"]]
    _emit(res, args.json, lines)
    return 0


def _preset_frequencies(args, out: Path) -> dict:
    """Calibrated coefficient frequencies of the reference study (cached in ``out``)."""
    from harness.calibrate import calibrate, write_json

    out.mkdir(parents=True, exist_ok=True)
    omegas = {}
    for test in ("heave", "pitch"):
        path = out / f"calibration_{test}.json"
        if path.exists():
            res = json.loads(path.read_text())
        else:
            if not args.quiet:
                print(f"floatdamp: calibrating the {test} coefficient frequency against "
                      "Lambert and Zuo (2023)", file=sys.stderr)
            res = calibrate(test, hydro=args.hydro, progress=None if args.quiet else (
                lambda m: print(m, file=sys.stderr)))
            write_json(res, path)
        omegas[test] = res["omega_rad_s"]
    return omegas


def _append_side_by_side(out: Path, rows) -> None:
    from harness.calibrate import CITATION, read_table, side_by_side

    tables = {t: read_table(t) for t in ("heave", "pitch")}
    cal = {t: json.loads((out / f"calibration_{t}.json").read_text()) for t in tables}
    lines = ["", "## The reference study, side by side", "",
             f"Published: {CITATION} (shipped as `harness/data/lambert_zuo_2023.csv`). "
             "Coefficient frequencies calibrated with `floatdamp calibrate`: heave "
             f"{cal['heave']['omega_rad_s']:.4f} rad/s, pitch "
             f"{cal['pitch']['omega_rad_s']:.4f} rad/s.", "",
             side_by_side(rows, tables), ""]
    for t in tables:
        lines += [f"* {s}" for s in cal[t]["consistency"]]
    with open(out / "report.md", "a") as fh:
        fh.write("\n".join(lines) + "\n")


def _resolve_network(args) -> None:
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
            _refuse("--param", text, "NAME=VALUE (a damper parameter's name and its value)")
        if name in params:
            _refuse(f"--param {name}", text, "one value per parameter (given twice)")
        try:
            params[name] = float(value)
        except ValueError:
            _refuse(f"--param {name}", value.strip(), "a real number")
    if hasattr(args, "param"):
        args.params = params


def main(argv=None) -> int:
    from floatdamp.errors import FloatdampInputError
    from floatdamp.mechanics.networks import NetworkFileError
    from harness.fmu_runner import FMURunError

    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return 2
    try:
        _resolve_network(args)
        validate(args)
        return args.func(args)
    except NetworkFileError as exc:
        return _fail(str(exc))
    except FloatdampInputError as exc:
        flag = FIELD_FLAGS.get(exc.field, exc.field)
        return _fail(f"{flag} = {exc.value!r} is not allowed: expected {exc.allowed}")
    except FMURunError as exc:
        return _fail("the FMU refused the run: " + " ".join(str(exc).split())[:300])
    except OSError as exc:
        return _fail(" ".join(str(exc).split()))
    except KeyboardInterrupt:
        print("floatdamp: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
