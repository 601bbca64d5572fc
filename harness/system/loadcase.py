"""Load cases: the floating turbine with no damper, the TMD and the TID in the same wind and
sea, over several seeds, and what the dampers change.

One case is a configuration and a seed: the SSP system of :mod:`floatdamp.harness.system.ssp` (Wind,
Rotor5MW, platform) with ``wind_seed = wave_seed = seed``, run by libcosim in a process of
its own (``python -m floatdamp.harness.cli --as-child cosim``), so that a crash in one case cannot take
the others down. The FMUs are built once into ``DIR/fmus``. Every case writes
``DIR/cases/<config>_seed<N>.json`` (statistics) and ``.csv`` (time series) when it ends;
a rerun of the same command skips the cases already there (resume), and a rerun with other
settings is refused (``DIR/loadcase_settings.json``). Cases run on local processes
(``workers``) or on a Dask cluster (``scheduler``, whose workers must see ``DIR``).

Everything is checked before ``DIR`` is touched: the settings, every case's system (wind, sea,
damper values against the FMUs' declared ranges), ROSCO's installation and the cluster's
address. ``DIR`` is locked for the run as a study folder is (:class:`floatdamp.harness.study.run.StudyFolder`),
so a second run into it is refused. Every file is written under a unique temporary name and
renamed into place, and every process of a run (pool workers, each case's ``cosim`` and its
engine) dies with its parent (:mod:`floatdamp.harness.procs`): after a kill or Ctrl-C nothing keeps
running, and a rerun never shares a file with a process of the run before.

Measuring the sea, not the start:

* every case starts at its mean operating point (``start="equilibrium"``: the platform at
  the static response to the steady thrust of the mean wind, the rotor at ROSCO's steady
  operating point; :mod:`floatdamp.harness.system.ssp`);
* default transient (:func:`default_transient`): :data:`TRANSIENT_EFOLDINGS` = 3 e-folding
  times ``1 / (zeta omega_n)`` of the least-damped thrust-driven mode (surge and pitch
  holding most of its kinetic energy) of the linearised model of each configuration with the
  rotor's quasi-steady aerodynamic damping ``dT/dV`` at the hub (frozen rotor speed and blade
  pitch), the longest over the three configurations, at most half the duration. The paper
  model at 11.4 m/s: surge mode 115 s, zeta 5.8 %, e-folding 313 s, so 940 s (450 s for a
  900 s case);
* in waves the platform also starts in its linear steady-state response to the sea
  (``wave_steady_start``, :mod:`floatdamp.harness.system.ssp`), so the sea does not switch on as a step;
* drift check (:func:`drift_check`): the std of surge, heave and pitch over the first and the
  second half of the window, means over the seeds, must agree within
  :data:`DRIFT_TOLERANCE` = 5 % of their mean, else a warning in the table and in
  ``loadcase.json`` (``warnings``, ``drift``). In waves the halves are compared after taking
  out the sea's own change between them: the record of a random sea is not the same in both
  halves (seed 1, Hs 2 m, Tp 10 s, 225 s halves: the elevation std differs by 22 %), so the
  second half's std is scaled by the ratio of the halves of the platform's linear
  steady-state response to the same sea (:func:`sea_halves`, no transient by construction);
  ``sea_change_pct`` is that reference's own change;
* damper values not given: the sea optimum of :func:`floatdamp.harness.design.sea_design.optimize_sea` for the
  case's sea state and mass ratio (still water: refused); the values used, and where they
  came from, are in ``loadcase.json`` (``load_case``, ``how``).

Results (``DIR``):

* ``loadcase.csv``: per configuration and signal (``unit`` column), the mean over seeds of the
  mean and of the standard deviation after the transient, the reduction of the standard
  deviation against the baseline (%), the drift check; per structural load its DEL
  (``del``, 1 Hz equivalent over the window, the seeds' damage summed), ``del_reduction_pct``
  against the baseline, the Woehler exponent and the extreme ``max_abs`` (largest |x| over
  the window and the seeds) of ``tower_base_moment``, ``fairlead_tension_1..3``,
  ``stroke_2..4`` and ``damper_force_2..4`` where the platform FMU has them;
* Woehler exponents (:data:`DEFAULT_WOHLER`, ``--wohler``): tower 4, lines 3, damper force 4;
* ``strokes.csv``: per damper configuration and column, stroke std and largest |stroke|;
* ``psd_pitch.png``, ``psd_heave.png`` (and ``psd.csv``): Welch spectra averaged over the
  seeds, baseline against the dampers, with the target wave spectrum and the natural
  frequencies marked and labelled (surge, heave, pitch of the baseline, each damper
  configuration's damper mode); Welch segments of ``min(window / 2, max(20 T_pitch, 256
  samples))`` (:func:`welch_segment`; the markers are the linear platform's, without the
  rotor, so the coupled pitch peak sits a little below its marker).
"""
from __future__ import annotations

import csv
import json
import math
import subprocess
import sys
from dataclasses import asdict, dataclass, replace
from pathlib import Path

import numpy as np

from floatdamp.errors import FloatdampInputError, check_range
from floatdamp.mechanics.networks import CONFIGS, NETWORKS
from floatdamp.harness import files as _files

SIGNALS = ("surge", "heave", "pitch", "hub_velocity", "thrust", "rotor_speed", "blade_pitch",
           "generator_power")
STROKES = ("stroke_2", "stroke_3", "stroke_4")
DEFAULT_STEP = 0.025
#: The flags of the damper values of each configuration (messages name what the user typed).
DAMPER_FLAGS = {c: {f"--{n}": f"--{c}-{n}" for n in ("k", "c", "b", "kd")} for c in NETWORKS}
#: e-folding times of the slowest thrust-driven platform mode in the default transient
#: (an amplitude left of e^-3 = 5 %): see :func:`default_transient`.
TRANSIENT_EFOLDINGS = 3.0
#: Drift check: the std of each of DRIFT_SIGNALS over the first and the second half of the
#: window must agree within this fraction of their mean, else a warning.
DRIFT_TOLERANCE = 0.05
DRIFT_SIGNALS = ("surge", "heave", "pitch")
#: Fatigue signals: FMU output prefix -> Woehler group (:data:`DEFAULT_WOHLER`).
FATIGUE_GROUPS = {"tower_base_moment": "tower", "fairlead_tension": "lines",
                  "damper_force": "damper"}
#: Woehler exponents by group: tower and lines from floatdamp.harness.system.fatigue (m = 4 welded steel
#: tower base, m = 3 chain and wire); the damper's attachment is a welded steel detail as
#: the tower base (m = 4). ``--wohler tower=4,lines=3,damper=4`` overrides.
DEFAULT_WOHLER = {"tower": None, "lines": None, "damper": 4.0}
#: Extremes reported (largest |x| over the window and the seeds).
EXTREME_PREFIXES = ("tower_base_moment", "fairlead_tension", "stroke", "damper_force")


@dataclass(frozen=True)
class LoadCase:
    """The operating condition and the run settings (SI units; seeds 1..seeds)."""

    wind: float
    ti: float
    hs: float
    tp: float
    duration: float
    seeds: int
    transient: float | None = None  # None: default_transient (rule stated there)
    step: float = DEFAULT_STEP
    model: str = "paper"
    native: bool = False
    mass_ratio: float | None = None
    tmd: dict | None = None   # {"k", "c"}; None: the sea optimum for (hs, tp)
    tid: dict | None = None   # {"k", "c", "b", "kd"}
    mooring: str | None = None
    start: str = "equilibrium"
    controller: str | None = None
    peak_shaving: bool = True
    rotor: str = "operating"
    wohler: dict | None = None  # group -> m; None: DEFAULT_WOHLER

    def checked(self) -> "LoadCase":
        duration = check_range("--duration", self.duration, 0.0, 1e6, lo_open=True)
        transient = self.transient
        if transient is not None:
            transient = check_range("--transient", transient, 0.0, duration, hi_open=True)
        wohler = wohler_exponents(self.wohler)
        seeds = self.seeds
        if isinstance(seeds, bool) or not float(seeds).is_integer() or not 1 <= seeds <= 1000:
            raise FloatdampInputError("--seeds", seeds, "an integer in [1, 1000]")
        from floatdamp.harness.system.cosim import check_step

        step = check_step(self.step)
        if abs(duration / step - round(duration / step)) > 1e-6 * duration / step:
            raise FloatdampInputError("--duration", duration, f"a multiple of the step {step:g} s")
        out = replace(self, duration=duration, transient=transient, seeds=int(seeds), step=step,
                      wohler=wohler)
        for config in CONFIGS:  # every system spec checks (wind, sea, dampers) before any run
            try:
                out.spec(config, 1).checked()
            except FloatdampInputError as exc:
                flag = DAMPER_FLAGS.get(config, {}).get(exc.field, exc.field)
                raise FloatdampInputError(flag, exc.value, exc.allowed) from None
        return out

    def spec(self, config: str, seed: int):
        from floatdamp.harness.system.ssp import SystemSpec

        damper = {}
        if config != "baseline":
            damper = dict(getattr(self, config) or {})
            if self.mass_ratio is not None:
                damper["mass_ratio"] = self.mass_ratio
        return SystemSpec(config, native=self.native, model=self.model, mooring=self.mooring,
                          wind=self.wind, ti=self.ti, wind_seed=seed, hs=self.hs, tp=self.tp,
                          wave_seed=seed, start=self.start, **damper, **operation_fields(self))


def operation_fields(obj) -> dict:
    """The SystemSpec fields of the turbine's operation (``controller``, ``peak_shaving``,
    ``rotor``) that ``obj`` sets; a value other than the default is refused, naming its flag,
    while SystemSpec does not have the field yet."""
    from dataclasses import fields

    from floatdamp.harness.system.ssp import SystemSpec

    have = {f.name for f in fields(SystemSpec)}
    out = {}
    for name, flag, default in (("controller", "--controller", None),
                                ("peak_shaving", "--peak-shaving", True),
                                ("rotor", "--rotor", "operating")):
        value = getattr(obj, name)
        if name in have:
            out[name] = value
        elif value != default:
            raise FloatdampInputError(flag, value, f"{default!r} (this SystemSpec has no "
                                      f"{name} field yet)")
    return out


def wohler_exponents(given: dict | None) -> dict:
    """Group -> Woehler exponent, the defaults (:data:`DEFAULT_WOHLER`) updated by ``given``
    (``--wohler``: each > 0)."""
    from floatdamp.harness.system.fatigue import WOHLER_EXPONENTS

    out = {"tower": WOHLER_EXPONENTS["tower_base_moment"],
           "lines": WOHLER_EXPONENTS["fairlead_tension"], "damper": DEFAULT_WOHLER["damper"]}
    for group, m in (given or {}).items():
        if group not in out:
            raise FloatdampInputError("--wohler", f"{group}={m}", "GROUP=M with GROUP one of "
                                      + ", ".join(out))
        try:
            mf = float(m)
        except (TypeError, ValueError):
            mf = float("nan")
        if not (math.isfinite(mf) and 0 < mf <= 20):
            raise FloatdampInputError("--wohler", f"{group}={m}", "an exponent in (0, 20]")
        out[group] = mf
    return out


def parse_wohler(text: str) -> dict:
    """``"tower=4,lines=3"`` -> {"tower": "4", "lines": "3"} (checked by wohler_exponents)."""
    out = {}
    for part in filter(None, (p.strip() for p in str(text).split(","))):
        if "=" not in part:
            raise FloatdampInputError("--wohler", text, "GROUP=M[,GROUP=M] (tower, lines, "
                                      "damper)")
        k, v = part.split("=", 1)
        out[k.strip()] = v.strip()
    return out


# ---------------------------------------------------------------- operating point, transient
def aero_damping(wind: float, rotor: str = "operating", peak_shaving: bool = True) -> float:
    """Quasi-steady aerodynamic damping of the hub's fore-aft motion (N s/m): dT/dV at
    ROSCO's steady operating point with rotor speed and blade pitch frozen (the slowest
    platform modes are slower than the pitch loop's reaction only in part, so this is the
    damping the rotor gives before its controller answers). 0 for a parked or idling
    rotor (feathered)."""
    if rotor != "operating":
        return 0.0
    from floatdamp.harness.system.ssp import steady_rotor

    r, omega, pitch = steady_rotor(wind, peak_shaving)
    dv = 0.05
    return float((r.loads(omega, pitch, wind + dv)[0] - r.loads(omega, pitch, wind - dv)[0])
                 / (2 * dv))


def slowest_mode(lc: "LoadCase", config: str) -> dict:
    """The least-damped thrust-driven mode of ``config`` (surge and pitch holding most of
    its kinetic energy) of the linearised model with the rotor's aerodynamic damping at the
    hub: period (s), damping ratio, e-folding time ``1 / (zeta omega_n)`` (s)."""
    import numpy as np

    from floatdamp.dynamics.modes import mode_shares

    model = lc.spec(config, 1).checked().platform_model()
    lever = model.platform.hub_height - model.platform.zG
    u = np.array([1.0, 0.0, lever])
    extra = aero_damping(lc.wind, lc.rotor, lc.peak_shaving) * np.outer(u, u)
    from floatdamp.dynamics.model import SemisubModel, model_options

    opts = {k: v for k, v in model_options(lc.model, mooring=lc.spec(config, 1).checked()
                                           .mooring).items() if k not in ("drag",)}
    if opts.get("radiation") == "cummins":
        opts["radiation"] = "constant"
    kw = dict(model.damper)
    if config != "baseline":
        kw["mass_ratio"] = model.mass_ratio
    lin = SemisubModel(config, linearized=True, extra_damping=extra, **kw, **opts).linear()
    T, z, V = lin.modes()
    best = None
    for j in range(len(T)):
        sh = mode_shares(lin, V[:, j])
        if sh["surge"] + sh["pitch"] < 0.5:
            continue
        wn = 2 * math.pi / float(T[j])
        tau = math.inf if z[j] <= 0 else 1.0 / (float(z[j]) * wn)
        if best is None or tau > best["efolding_s"]:
            best = {"period_s": float(T[j]), "damping_ratio": float(z[j]), "efolding_s": tau,
                    "dof": max(("surge", "pitch"), key=lambda g: sh[g])}
    return best


def default_transient(lc: "LoadCase") -> tuple[float, dict]:
    """The default transient (s) and how it was found: :data:`TRANSIENT_EFOLDINGS`
    e-folding times of the slowest thrust-driven mode over the three configurations
    (:func:`slowest_mode`), at most half the duration (so the window keeps half the run;
    the drift check says whether it settled)."""
    modes = {c: slowest_mode(lc, c) for c in CONFIGS}
    tau = max(m["efolding_s"] for m in modes.values())
    want = TRANSIENT_EFOLDINGS * tau
    transient = min(want, lc.duration / 2)
    step = lc.step
    transient = math.floor(transient / step + 1e-9) * step
    rule = {"efoldings": TRANSIENT_EFOLDINGS, "slowest_modes": modes,
            "wanted_s": want, "cap_s": lc.duration / 2, "transient_s": transient,
            "aero_damping_N_s_per_m": aero_damping(lc.wind, lc.rotor, lc.peak_shaving)}
    return transient, rule


def sea_optimum(lc: "LoadCase", config: str, progress=print) -> dict:
    """The damper values of the ``sea`` optimiser (:func:`floatdamp.harness.design.sea_design.optimize_sea`)
    for the case's sea state and mass ratio (FloatdampInputError in still water: there is no
    sea to tune for, give the values)."""
    from floatdamp.dynamics.model import DEFAULT_PARAMETERS
    from floatdamp.harness.design.sea_design import SeaState, optimize_sea

    if not lc.hs > 0:
        raise FloatdampInputError(f"--{config}-k", None, f"the {config.upper()} values "
                                  "(--" + config + "-k ... or --study) in still water "
                                  "(--hs 0): the sea optimum needs a sea state")
    mu = DEFAULT_PARAMETERS["mass_ratio"] if lc.mass_ratio is None else lc.mass_ratio
    progress(f"tuning the {config} for the sea (Hs {lc.hs:g} m, Tp {lc.tp:g} s, mass ratio "
             f"{mu:g}; floatdamp optimize --objective sea)")
    mooring = lc.spec(config, 1).checked().mooring
    res = optimize_sea(config, mu, [SeaState(lc.hs, lc.tp)], model=lc.model,
                       options={"mooring": mooring})
    return {k: float(v) for k, v in res["parameters"].items()}


def dampers_from_study(path, mass_ratio: float, test: str = "pitch") -> dict:
    """``{"tmd": {...}, "tid": {...}}`` damper values of a ``study.csv`` row for
    ``mass_ratio`` and ``test`` (FloatdampInputError when there is none)."""
    from floatdamp.harness.results import PARAMETER_KEYS
    from floatdamp.harness.study.run import read_rows

    rows = read_rows(Path(path))
    if not rows:
        raise FloatdampInputError("--study", str(path), "a study.csv written by floatdamp study")
    out = {}
    for config in ("tmd", "tid"):
        match = [r for r in rows if r["config"] == config and r["test"] == test
                 and math.isclose(float(r["mass_ratio"]), mass_ratio, rel_tol=1e-9)]
        if not match:
            have = sorted({float(r["mass_ratio"]) for r in rows if r["config"] == config})
            raise FloatdampInputError("--mass-ratio", mass_ratio,
                                      f"a mass ratio of the study's {config} {test} rows {have}")
        r = match[0]
        names = ("k", "c") if config == "tmd" else ("k", "c", "b", "kd")
        out[config] = {n: float(r[PARAMETER_KEYS[n]]) for n in names}
    return out


# ---------------------------------------------------------------- one case
def case_name(config: str, seed: int) -> str:
    return f"{config}_seed{seed}"


def run_case(ssp_path: str, json_path: str, csv_path: str, duration: float, step: float,
             transient: float) -> dict:
    """Run one system in its own process; writes ``json_path`` (atomically) last."""
    cmd = [sys.executable, "-m", "floatdamp.harness.cli", "--as-child", "cosim", "--system", ssp_path,
           "--stop-time", repr(duration), "--step", repr(step), "--transient", repr(transient),
           "--csv", csv_path, "--json"]
    from floatdamp.harness.procs import child_kwargs

    # the child dies with this process (a killed worker leaves no case running), and a
    # Ctrl-C here stops it at once; its CSV and this JSON go in by atomic rename
    proc = subprocess.Popen(cmd + ["--quiet"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            stdin=subprocess.DEVNULL, text=True, **child_kwargs())
    try:
        stdout, stderr = proc.communicate()
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    if proc.returncode != 0:
        raise RuntimeError(f"{Path(ssp_path).parent.name}: cosim failed ({proc.returncode}): "
                           + " ".join(stderr.split())[-600:])
    res = json.loads(stdout)
    _files.write_text(json_path, json.dumps(res, indent=1))
    return res


# ---------------------------------------------------------------- the load case
def _settings(lc: LoadCase) -> dict:
    d = asdict(lc)
    d.pop("seeds")  # more seeds later extend the same load case
    return json.loads(json.dumps(d))


SETTINGS_FILE = "loadcase_settings.json"


def resolve(lc: LoadCase, out: Path | None = None, progress=print) -> tuple[LoadCase, dict]:
    """The load case with every default made concrete: damper values (the sea optimum where
    none are given) and the transient (:func:`default_transient`); and how each was found.
    A folder that already holds this load case gives them back (no new optimisation)."""
    given = _settings(lc)
    if out is not None and (Path(out) / SETTINGS_FILE).exists():
        try:
            old = json.loads((Path(out) / SETTINGS_FILE).read_text())
        except (OSError, ValueError):
            old = {}
        if old.get("given") == given:
            used = old["used"]
            return replace(lc, tmd=used["tmd"], tid=used["tid"],
                           transient=used["transient"]), old["how"]
    how = {"dampers": {}, "transient": "given"}
    values = {}
    for config in ("tmd", "tid"):
        if getattr(lc, config) is None:
            values[config] = sea_optimum(lc, config, progress)
            how["dampers"][config] = "sea optimum (floatdamp.harness.design.sea_design.optimize_sea)"
        else:
            values[config] = dict(getattr(lc, config))
            how["dampers"][config] = "given"
    res = replace(lc, **values)
    if lc.transient is None:
        transient, rule = default_transient(res)
        res = replace(res, transient=transient)
        how["transient"] = rule
    return res.checked(), how


def _check_folder_settings(out: Path, given: dict) -> None:
    settings = Path(out) / SETTINGS_FILE
    if settings.exists():
        try:
            old = json.loads(settings.read_text()).get("given")
        except (OSError, ValueError, AttributeError):
            old = None
        if old != given:
            raise FloatdampInputError("--out", str(out), "a folder of this load case (it holds "
                                      "cases of other settings: use another --out)")


def prepare(lc: LoadCase, out: Path, progress=print, given: dict | None = None,
            how: dict | None = None, fmu_dir: Path | None = None) -> dict:
    """Build the FMUs once (``fmu_dir``, default ``DIR/fmus``) and write one SSP system per
    case (``DIR/systems/<case>/``); returns case name -> ssp path. ``given``: the settings
    as the user gave them (:func:`resolve`), compared with the folder's."""
    from floatdamp.harness.system.ssp import PLATFORM, ROTOR, WIND, write_system

    settings = out / SETTINGS_FILE
    mine = {"given": _settings(lc) if given is None else given, "used": _settings(lc),
            "how": how or {}}
    mine = json.loads(json.dumps(mine))
    _check_folder_settings(out, mine["given"])
    if not settings.exists():
        _files.write_text(settings, json.dumps(mine, indent=1))
    fmu_dir = out / "fmus" if fmu_dir is None else Path(fmu_dir)
    systems, fmus = {}, {}
    for config in CONFIGS:
        for seed in range(1, lc.seeds + 1):
            name = case_name(config, seed)
            ssp = out / "systems" / name / "FloatingTurbine.ssp"
            systems[name] = ssp
            if ssp.exists():
                continue
            if not fmus:
                fmus.update(_build_shared(fmu_dir, progress))
            if config not in fmus:
                fmus[config] = _build_platform(lc, config, fmu_dir, progress)
            progress(f"writing the system of case {name}")
            write_system(lc.spec(config, seed), ssp,
                         fmus={WIND: fmus[WIND], ROTOR: fmus[ROTOR], PLATFORM: fmus[config]})
    return systems


def _build_shared(fmu_dir: Path, progress) -> dict:
    """Wind and Rotor5MW FMUs in ``fmu_dir`` (built once per folder and run)."""
    from floatdamp.harness.system.ssp import ROTOR, WIND
    from floatdamp.harness.fmus.turbine_build import build_rotor_fmu, build_wind_fmu

    out = {}
    for comp, fn, what in ((WIND, build_wind_fmu, "Wind"),
                           (ROTOR, build_rotor_fmu, "Rotor5MW (NREL 5 MW + ROSCO)")):
        done = fmu_dir / f".{comp}.built"  # written after the FMU: a killed build is redone
        if done.exists() and (fmu_dir / done.read_text()).exists():
            out[comp] = fmu_dir / done.read_text()
            continue
        progress(f"building the {what} FMU into {fmu_dir}")
        out[comp] = fn(fmu_dir)
        _files.write_text(done, Path(out[comp]).name)
    return out


def _build_platform(lc: LoadCase, config: str, fmu_dir: Path, progress) -> Path:
    mark = fmu_dir / f".{config}_{'native' if lc.native else 'python'}.built"
    if mark.exists() and (fmu_dir / mark.read_text()).exists():
        return fmu_dir / mark.read_text()
    kind = "native C" if lc.native else "Python"
    progress(f"building the {kind} {config} platform FMU into {fmu_dir} (about "
             f"{20 if lc.native else 5} s)")
    if lc.native:
        from floatdamp.harness.fmus.native import build_native_fmu as build_platform
    else:
        from floatdamp.harness.fmus.build import build_fmu as build_platform
    path = build_platform(config, fmu_dir)
    _files.write_text(mark, Path(path).name)
    return path


def check_environment() -> None:
    """What every case needs beyond the settings: ROSCO's controller (FileNotFoundError
    naming the command that installs it)."""
    from floatdamp.aero.rotor import installed_rosco_files

    installed_rosco_files()


def run(lc: LoadCase, out, workers: int = 1, scheduler: str | None = None,
        progress=print) -> dict:
    """Run (or resume) the load case into ``out``; returns the summary (also written).

    Every input is checked, the dampers tuned and the cluster connected before ``out`` is
    created or locked (a refused run leaves nothing); KeyboardInterrupt stops every case in
    progress."""
    from floatdamp.harness.study.run import StudyFolder, _executor, check_scheduler

    given = _settings(lc.checked())
    lc = lc.checked()
    check_environment()
    if scheduler:
        check_scheduler(scheduler, field="--scheduler")
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise FloatdampInputError("--out", str(out), "a folder (it is a file)")
    _check_folder_settings(out, given)  # before any tuning: a refusal costs nothing
    used, how = resolve(lc, out, progress)
    pool = _executor(workers, scheduler, field="--scheduler")
    try:
        with StudyFolder(out, field="--out", what="load case"):
            systems = prepare(used, out, progress, given=given, how=how)
            run_cases(pool, [(used, out, systems)], workers, scheduler, progress)
            result = summarise(used, out, how)
    except BaseException:
        pool.close(abort=True)
        raise
    pool.close()
    return result


def run_cases(pool, jobs, workers, scheduler, progress) -> None:
    """Run every case of ``jobs`` [(load case, folder, systems of :func:`prepare`)] not
    already in its folder's ``cases/`` on ``pool`` (one pool for all: a design load set's
    wind speeds share the workers)."""
    futures, total, done_before = {}, 0, 0
    todo = []
    for lc, out, systems in jobs:
        cases = out / "cases"
        cases.mkdir(exist_ok=True)
        for part in cases.glob(".*.part"):  # a killed run's temporaries (its processes are gone)
            part.unlink(missing_ok=True)
        total += len(systems)
        for name in systems:
            if (cases / f"{name}.json").exists():
                done_before += 1
            else:
                todo.append((lc, out, systems, name))
    if done_before:
        where = jobs[0][1] / "cases" if len(jobs) == 1 else "their folders"
        progress(f"{done_before} of {total} cases already in {where}")
    if todo:
        where = f"the Dask cluster {scheduler}" if scheduler else (
            f"{workers} worker processes" if workers > 1 else "this process")
        progress(f"running {len(todo)} cases of {todo[0][0].duration:g} s on {where}")
    for lc, out, systems, n in todo:
        cases = out / "cases"
        fut = pool.submit(run_case, str(systems[n].resolve()),
                          str((cases / f"{n}.json").resolve()),
                          str((cases / f"{n}.csv").resolve()), lc.duration, lc.step,
                          lc.transient)
        futures[fut] = (out, n)
    for k, fut in enumerate(pool.as_completed(list(futures)), 1):
        res = fut.result()
        out, name = futures[fut]
        label = name if len(jobs) == 1 else f"{out.name}/{name}"
        progress(f"case {k}/{len(todo)} {label}: pitch std "
                 f"{res['statistics']['pitch']['std']:.4g} deg, "
                 f"{res['wall_time_s']:.1f} s")


# ---------------------------------------------------------------- the summary
def _read_case(out: Path, name: str) -> dict:
    return json.loads((out / "cases" / f"{name}.json").read_text())


def fatigue_signals(names) -> dict:
    """Signal -> Woehler group of the fatigue signals among ``names`` (FMU outputs)."""
    out = {}
    for name in names:
        for prefix, group in FATIGUE_GROUPS.items():
            if name == prefix or name.startswith(prefix + "_"):
                out[name] = group
    return out


def case_loads(lc: LoadCase, csv_path, wohler: dict | None = None, record=None) -> dict:
    """From one case's CSV (window ``t >= transient``): per fatigue signal its DEL (1 Hz
    equivalent over the window, :func:`floatdamp.harness.system.fatigue.damage_equivalent_load`) and its
    Woehler exponent; per extreme signal the largest |x|; per drift signal the std of the
    first and the second half of the window."""
    from floatdamp.harness.system.cosim import read_csv
    from floatdamp.harness.system.fatigue import damage_equivalent_load

    wohler = wohler_exponents(wohler if wohler is not None else lc.wohler)
    t, series = record if record is not None else read_csv(csv_path)  # record: read_csv's
    keep = t >= lc.transient - 1e-9
    window = float(lc.duration - lc.transient)
    dels = {}
    for name, group in fatigue_signals(series).items():
        m = wohler[group]
        dels[name] = {"del": damage_equivalent_load(series[name][keep], m, window),
                      "wohler_exponent": m}
    extremes = {n: float(np.max(np.abs(series[n][keep]))) for n in series
                if n.startswith(EXTREME_PREFIXES)}
    tk = t[keep]
    half = lc.transient + window / 2
    drift = {}
    for sig in DRIFT_SIGNALS:
        y = series[sig][keep]
        drift[sig] = (float(np.std(y[tk < half])), float(np.std(y[tk >= half])))
    return {"del": dels, "max_abs": extremes, "halves_std": drift}


def sea_halves(lc: "LoadCase", config: str, seed: int) -> dict | None:
    """Per drift signal the std over the two halves of the window of the platform's linear
    steady-state response to the case's sea record (:func:`floatdamp.dynamics.spectral.
    sea_record`, drag linearised for the sea, sampled at 0.25 s: the sea's components lie
    below 3.1 rad/s); None in still water. It has no start transient, so the ratio of its
    halves is the sea's own change between them."""
    if lc.hs == 0:
        return None
    from floatdamp.dynamics.spectral import sea_record

    spec = lc.spec(config, seed).checked()
    t = np.arange(lc.transient, lc.duration, 0.25)
    y = sea_record(config, hs=spec.hs, tp=spec.tp, seed=spec.wave_seed, times=t,
                   **spec.platform_options())
    half = lc.transient + (lc.duration - lc.transient) / 2
    return {sig: (float(np.std(y[t < half, i])), float(np.std(y[t >= half, i])))
            for i, sig in enumerate(DRIFT_SIGNALS)}  # surge, heave, pitch of the CG


def drift_check(halves: list[tuple], sea: list[tuple] | None = None) -> dict:
    """First- and second-half std (means over the seeds) and whether they agree within
    :data:`DRIFT_TOLERANCE` of their mean. ``sea``: the halves of :func:`sea_halves` per
    seed; the second half is then compared after scaling it by the sea's ratio of the first
    half to the second (``change_pct`` is that corrected change, ``sea_change_pct`` the
    sea's own)."""
    a = float(np.mean([h[0] for h in halves]))
    b = float(np.mean([h[1] for h in halves]))
    out = {"first_half_std": a, "second_half_std": b}
    if sea:
        a_ref = float(np.mean([h[0] for h in sea]))
        b_ref = float(np.mean([h[1] for h in sea]))
        if a_ref > 0 and b_ref > 0:
            out["sea_change_pct"] = 200.0 * (b_ref - a_ref) / (a_ref + b_ref)
            b = b * a_ref / b_ref
    mean = 0.5 * (a + b)
    out["change_pct"] = 100.0 * (b - a) / mean if mean > 0 else 0.0
    out["ok"] = abs(b - a) <= DRIFT_TOLERANCE * mean
    return out


def summarise(lc: LoadCase, out: Path, how: dict | None = None) -> dict:
    """Write loadcase.csv, loads.csv, strokes.csv, psd.csv and the PSD figures from the
    cases; returns the summary written to loadcase.json."""
    from floatdamp.harness.system.fatigue import lifetime_del

    stats = {c: [_read_case(out, case_name(c, s))["statistics"] for s in range(1, lc.seeds + 1)]
             for c in CONFIGS}
    from floatdamp.harness.system.cosim import read_csv

    # each case's record read once (a one-hour case is 50 MB of CSV) for loads and spectra
    records = {(c, s): read_csv(out / "cases" / f"{case_name(c, s)}.csv")
               for c in CONFIGS for s in range(1, lc.seeds + 1)}
    loads = {c: [case_loads(lc, None, record=records[c, s]) for s in range(1, lc.seeds + 1)]
             for c in CONFIGS}
    table = {}
    for c in CONFIGS:
        table[c] = {sig: {"mean": float(np.mean([st[sig]["mean"] for st in stats[c]])),
                          "std": float(np.mean([st[sig]["std"] for st in stats[c]]))}
                    for sig in SIGNALS}
    for c in CONFIGS:
        for sig in SIGNALS:
            base = table["baseline"][sig]["std"]
            table[c][sig]["std_reduction_pct"] = (
                100.0 * (1.0 - table[c][sig]["std"] / base) if base > 0 else float("nan"))
    # fatigue: the seeds' damage summed (equal durations), i.e. lifetime_del with equal
    # weights; reductions against the baseline's DEL of the same signal
    fatigue = {}
    for c in CONFIGS:
        fatigue[c] = {}
        names = set.intersection(*(set(ld["del"]) for ld in loads[c]))
        for name in sorted(names):
            m = loads[c][0]["del"][name]["wohler_exponent"]
            d = lifetime_del([ld["del"][name]["del"] for ld in loads[c]],
                             np.ones(lc.seeds), m)
            fatigue[c][name] = {"del": d, "wohler_exponent": m}
    for c in CONFIGS:
        for name, f in fatigue[c].items():
            base = fatigue["baseline"].get(name, {}).get("del")
            f["del_reduction_pct"] = (100.0 * (1.0 - f["del"] / base) if base else None)
    extremes = {c: {n: float(max(ld["max_abs"][n] for ld in loads[c]))
                    for n in set.intersection(*(set(ld["max_abs"]) for ld in loads[c]))}
                for c in CONFIGS}
    seas = {c: [sea_halves(lc, c, s) for s in range(1, lc.seeds + 1)] for c in CONFIGS}
    drift = {c: {sig: drift_check([ld["halves_std"][sig] for ld in loads[c]],
                                  [h[sig] for h in seas[c] if h is not None] or None)
                 for sig in DRIFT_SIGNALS} for c in CONFIGS}
    warnings = [f"{c} {sig}: std {d['first_half_std']:.4g} over the first half of the window, "
                f"{d['second_half_std']:.4g} over the second ({d['change_pct']:+.1f} %"
                + (f" after the sea's own {d['sea_change_pct']:+.1f} %" if "sea_change_pct" in d
                   else "") + f", beyond {100 * DRIFT_TOLERANCE:g} %): not settled or too "
                "short a window"
                for c in CONFIGS for sig, d in drift[c].items() if not d["ok"]]
    from floatdamp.harness.system.cosim import UNITS

    with _files.atomic_path(out / "loadcase.csv") as tmp, open(tmp, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["config", "signal", "unit", "mean", "std", "std_reduction_pct", "del",
                    "del_reduction_pct", "wohler_exponent", "max_abs", "drift_change_pct",
                    "drift_ok", "seeds"])
        rows = []
        for c in CONFIGS:
            for sig in SIGNALS:
                t = table[c][sig]
                d = drift[c].get(sig)
                rows.append([c, sig, UNITS[sig], repr(t["mean"]), repr(t["std"]),
                             f"{t['std_reduction_pct']:.3f}", "", "", "", "",
                             f"{d['change_pct']:.3f}" if d else "",
                             str(d["ok"]) if d else "", lc.seeds])
            for name in sorted(set(fatigue[c]) | set(extremes[c])):
                fa = fatigue[c].get(name, {})
                red = fa.get("del_reduction_pct")
                rows.append([c, name, UNITS.get(name, ""), "", "", "",
                             repr(fa["del"]) if fa else "",
                             f"{red:.3f}" if red is not None else "",
                             f"{fa['wohler_exponent']:g}" if fa else "",
                             repr(extremes[c][name]) if name in extremes[c] else "", "", "",
                             lc.seeds])
        w.writerows(rows)
    strokes = {}
    with _files.atomic_path(out / "strokes.csv") as tmp, open(tmp, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["config", "column", "std_m", "max_abs_m"])
        for c in ("tmd", "tid"):
            strokes[c] = {}
            for sig in STROKES:
                std = float(np.mean([st[sig]["std"] for st in stats[c]]))
                peak = float(max(max(abs(st[sig]["min"]), abs(st[sig]["max"])) for st in stats[c]))
                strokes[c][sig] = {"std_m": std, "max_abs_m": peak}
                w.writerow([c, sig[-1], repr(std), repr(peak)])
    psd = _spectra(lc, out, records)
    figures = _figures(lc, out, psd)
    summary = {"load_case": asdict(lc), "how": how or {}, "statistics": table,
               "fatigue": fatigue, "max_abs": extremes,
               "units": {n: UNITS.get(n, "") for n in
                         set(SIGNALS) | {k for c in CONFIGS for k in extremes[c]}},
               "drift": drift, "drift_tolerance": DRIFT_TOLERANCE, "warnings": warnings,
               "strokes": strokes, "figures": [str(p) for p in figures]}
    _files.write_text(out / "loadcase.json", json.dumps(summary, indent=1))
    return summary


def _spectra(lc: LoadCase, out: Path, records: dict | None = None) -> dict:
    """config -> {"omega": (n,), "pitch": (n,), "heave": (n,)} Welch PSDs (per rad/s; deg^2
    s/rad and m^2 s/rad), averaged over the seeds; also written to psd.csv."""
    from scipy.signal import welch

    from floatdamp.harness.system.cosim import read_csv

    res = {}
    for c in CONFIGS:
        acc = {}
        for s in range(1, lc.seeds + 1):
            t, series = (records[c, s] if records is not None else
                         read_csv(out / "cases" / f"{case_name(c, s)}.csv"))
            keep = t >= lc.transient - 1e-9
            dt = float(np.median(np.diff(t)))
            n = int(keep.sum())
            nper = welch_segment(n, dt, _pitch_period(lc))
            for sig in ("pitch", "heave"):
                f, p = welch(series[sig][keep], fs=1.0 / dt, nperseg=nper)
                acc.setdefault(sig, []).append(p / (2 * math.pi))
            acc["omega"] = 2 * math.pi * f
        res[c] = {"omega": acc["omega"], **{k: np.mean(v, axis=0) for k, v in acc.items()
                                            if k != "omega"}}
    with _files.atomic_path(out / "psd.csv") as tmp, open(tmp, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["omega_rad_s"] + [f"{c}_{s}" for c in CONFIGS for s in ("pitch", "heave")])
        for i, om in enumerate(res["baseline"]["omega"]):
            w.writerow([repr(float(om))] + [repr(float(res[c][s][i])) for c in CONFIGS
                                             for s in ("pitch", "heave")])
    return res


#: Welch segments: at least this many pitch periods long (a resolution of 1/20 of the pitch
#: frequency, so its resonance peak stands apart from its marker), and at most half the
#: window (three half-overlapping segments to average).
WELCH_PITCH_PERIODS = 20
WELCH_MIN_SEGMENTS_WINDOW = 2


def welch_segment(n: int, dt: float, pitch_period_s: float) -> int:
    """Samples per Welch segment for a window of ``n`` samples of ``dt`` s (rule above:
    ``min(n / 2, max(20 T_pitch / dt, 256))``, at least 16, at most n)."""
    want = max(256, int(round(WELCH_PITCH_PERIODS * pitch_period_s / dt)))
    return int(max(16, min(n, want, n // WELCH_MIN_SEGMENTS_WINDOW)))


def _pitch_period(lc: LoadCase) -> float:
    return next(m for m in _marked_modes(lc) if m[0] == "pitch")[1]


_MODES_CACHE: dict = {}


def _marked_modes(lc: LoadCase) -> list[tuple[str, float]]:
    """(label, period s) of the natural frequencies the figures mark: the baseline's surge,
    heave and pitch modes (named by the coordinate holding most of their kinetic energy) and
    each damper configuration's damper modes (the mode of largest damper share)."""
    from floatdamp.dynamics.modes import mode_shares

    key = (lc.model, lc.mooring, json.dumps(lc.tmd, sort_keys=True),
           json.dumps(lc.tid, sort_keys=True), lc.mass_ratio)
    if key in _MODES_CACHE:
        return _MODES_CACHE[key]
    marks = []
    for config in CONFIGS:
        model = lc.spec(config, 1).checked().platform_model()
        from floatdamp.dynamics.model import SemisubModel, model_options

        opts = {k: v for k, v in model_options(lc.model, mooring=model.mooring).items()
                if k != "drag"}
        if opts.get("radiation") == "cummins":
            opts["radiation"] = "constant"
        kw = dict(model.damper)
        if config != "baseline":
            kw["mass_ratio"] = model.mass_ratio
        lin = SemisubModel(config, linearized=True, **kw, **opts).linear()
        T, _z, V = lin.modes()
        shares = [mode_shares(lin, V[:, j]) for j in range(len(T))]
        if config == "baseline":
            for dof in ("surge", "heave", "pitch"):
                j = max(range(len(T)), key=lambda i: shares[i][dof])
                marks.append((dof, float(T[j])))
        else:
            j = max(range(len(T)), key=lambda i: shares[i]["damper"])
            marks.append((f"damper ({config.upper()})", float(T[j])))
    _MODES_CACHE[key] = marks
    return marks


def _figures(lc: LoadCase, out: Path, psd: dict) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from floatdamp.hydrodynamics.waves import JONSWAP_GAMMA, jonswap

    marks = _marked_modes(lc)
    seg_s = None
    paths = []
    for sig, unit in (("pitch", r"deg$^2$ s/rad"), ("heave", r"m$^2$ s/rad")):
        fig, ax = plt.subplots(figsize=(7.5, 4.6))
        for c, style in zip(CONFIGS, ("k-", "C0-", "C3--")):
            w = psd[c]["omega"]
            m = (w > 0.01) & (w < 2.0)
            ax.semilogy(w[m], psd[c][sig][m], style, lw=1.2, label=c)
            seg_s = 2 * math.pi / w[1] if len(w) > 1 else None
        trans = ax.get_xaxis_transform()  # x in data, y in axes fraction
        for k, (label, period) in enumerate(sorted(marks, key=lambda m: -m[1])):
            wn = 2 * math.pi / period
            if wn < 2.0:
                ax.axvline(wn, color="0.55", lw=0.8, ls=":")
                # staggered so that close markers (the two dampers) stay readable
                ax.text(wn + 0.01, 0.97 - 0.09 * (k % 3), f"{label} {wn:.3g} rad/s",
                        transform=trans, va="top", ha="left", fontsize=7, color="0.3")
        ax.set_xlabel(r"$\omega$ (rad/s)")
        ax.set_ylabel(f"{sig} PSD ({unit})")
        sea = (f"JONSWAP $H_s$ = {lc.hs:g} m, $T_p$ = {lc.tp:g} s" if lc.hs > 0
               else "still water")
        title = (f"{lc.model} model, {sea}; wind $U$ = {lc.wind:g} m/s, TI = {lc.ti:g}\n"
                 f"window {lc.transient:g}-{lc.duration:g} s, {lc.seeds} seed"
                 f"{'s' if lc.seeds > 1 else ''}, Welch segments {seg_s:.0f} s "
                 r"($\Delta\omega$ = " + f"{2 * math.pi / seg_s:.3g} rad/s)")
        if lc.hs > 0:
            ax2 = ax.twinx()
            w = np.linspace(0.05, 2.0, 400)
            ax2.plot(w, jonswap(w, lc.hs, lc.tp, JONSWAP_GAMMA), color="C2", lw=0.8,
                     alpha=0.7, label="wave spectrum")
            ax2.set_ylabel(r"wave spectrum (m$^2$ s/rad)", color="C2")
        ax.set_title(title, fontsize=9)
        ax.legend(loc="lower left", fontsize=8)
        fig.tight_layout()
        path = out / f"psd_{sig}.png"
        with _files.atomic_path(path) as tmp:
            fig.savefig(tmp, dpi=120, format="png")
        plt.close(fig)
        paths.append(path)
    return paths
