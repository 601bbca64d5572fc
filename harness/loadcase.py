"""Load cases: the floating turbine with no damper, the TMD and the TID in the same wind and
sea, over several seeds, and what the dampers change.

One case is a configuration and a seed: the SSP system of :mod:`harness.ssp` (Wind,
Rotor5MW, platform) with ``wind_seed = wave_seed = seed``, run by libcosim in a process of
its own (``python -m harness.cli_system cosim``), so that a crash in one case cannot take
the others down. The FMUs are built once into ``DIR/fmus``. Every case writes
``DIR/cases/<config>_seed<N>.json`` (statistics) and ``.csv`` (time series) when it ends;
a rerun of the same command skips the cases already there (resume), and a rerun with other
settings is refused (``DIR/loadcase_settings.json``). Cases run on local processes
(``workers``) or on a Dask cluster (``scheduler``, whose workers must see ``DIR``).

Everything is checked before ``DIR`` is touched: the settings, every case's system (wind, sea,
damper values against the FMUs' declared ranges), ROSCO's installation and the cluster's
address. ``DIR`` is locked for the run as a study folder is (:class:`harness.study.StudyFolder`),
so a second run into it is refused. Every file is written under a unique temporary name and
renamed into place, and every process of a run (pool workers, each case's ``cosim`` and its
engine) dies with its parent (:mod:`harness.procs`): after a kill or Ctrl-C nothing keeps
running, and a rerun never shares a file with a process of the run before.

Results (``DIR``):

* ``loadcase.csv``: per configuration and signal, the mean over seeds of the mean and of
  the standard deviation after the transient, and the reduction of the standard deviation
  against the baseline (%);
* ``strokes.csv``: per damper configuration and column, stroke std and largest |stroke|;
* ``psd_pitch.png``, ``psd_heave.png`` (and ``psd.csv``): Welch spectra averaged over the
  seeds, baseline against the dampers, with the target wave spectrum and the baseline's
  natural frequencies marked.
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
from harness import files as _files

CONFIGS = ("baseline", "tmd", "tid")
SIGNALS = ("surge", "heave", "pitch", "hub_velocity", "thrust", "rotor_speed", "blade_pitch",
           "generator_power")
STROKES = ("stroke_2", "stroke_3", "stroke_4")
DEFAULT_STEP = 0.025
#: The flags of the damper values of each configuration (messages name what the user typed).
DAMPER_FLAGS = {c: {f"--{n}": f"--{c}-{n}" for n in ("k", "c", "b", "kd")} for c in ("tmd", "tid")}
DEFAULT_TRANSIENT = 600.0


@dataclass(frozen=True)
class LoadCase:
    """The operating condition and the run settings (SI units; seeds 1..seeds)."""

    wind: float
    ti: float
    hs: float
    tp: float
    duration: float
    seeds: int
    transient: float | None = None  # None: min(600 s, duration / 5)
    step: float = DEFAULT_STEP
    model: str = "paper"
    native: bool = False
    mass_ratio: float | None = None
    tmd: dict | None = None   # {"k", "c"}; None: the core's defaults
    tid: dict | None = None   # {"k", "c", "b", "kd"}

    def checked(self) -> "LoadCase":
        duration = check_range("--duration", self.duration, 0.0, 1e6, lo_open=True)
        transient = (min(DEFAULT_TRANSIENT, duration / 5) if self.transient is None
                     else self.transient)
        transient = check_range("--transient", transient, 0.0, duration, hi_open=True)
        seeds = self.seeds
        if isinstance(seeds, bool) or not float(seeds).is_integer() or not 1 <= seeds <= 1000:
            raise FloatdampInputError("--seeds", seeds, "an integer in [1, 1000]")
        from harness.cosim_system import check_step

        step = check_step(self.step)
        if abs(duration / step - round(duration / step)) > 1e-6 * duration / step:
            raise FloatdampInputError("--duration", duration, f"a multiple of the step {step:g} s")
        out = replace(self, duration=duration, transient=transient, seeds=int(seeds), step=step)
        for config in CONFIGS:  # every system spec checks (wind, sea, dampers) before any run
            try:
                out.spec(config, 1).checked()
            except FloatdampInputError as exc:
                flag = DAMPER_FLAGS.get(config, {}).get(exc.field, exc.field)
                raise FloatdampInputError(flag, exc.value, exc.allowed) from None
        return out

    def spec(self, config: str, seed: int):
        from harness.ssp import SystemSpec

        damper = {}
        if config != "baseline":
            damper = dict(getattr(self, config) or {})
            if self.mass_ratio is not None:
                damper["mass_ratio"] = self.mass_ratio
        return SystemSpec(config, native=self.native, model=self.model, wind=self.wind,
                          ti=self.ti, wind_seed=seed, hs=self.hs, tp=self.tp, wave_seed=seed,
                          **damper)


def dampers_from_study(path, mass_ratio: float, test: str = "pitch") -> dict:
    """``{"tmd": {...}, "tid": {...}}`` damper values of a ``study.csv`` row for
    ``mass_ratio`` and ``test`` (FloatdampInputError when there is none)."""
    from harness.study import PARAMETER_KEYS, read_rows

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
    cmd = [sys.executable, "-m", "harness.cli_system", "cosim", "--system", ssp_path,
           "--stop-time", repr(duration), "--step", repr(step), "--transient", repr(transient),
           "--csv", csv_path, "--json"]
    from harness.procs import child_kwargs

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
    return d


def prepare(lc: LoadCase, out: Path, progress=print) -> dict:
    """Build the FMUs once (``DIR/fmus``) and write one SSP system per case
    (``DIR/systems/<case>/``); returns case name -> ssp path."""
    from harness.ssp import PLATFORM, ROTOR, WIND, write_system
    from harness.turbine_build import build_rotor_fmu, build_wind_fmu

    settings = out / "loadcase_settings.json"
    mine = json.loads(json.dumps(_settings(lc)))
    if settings.exists():
        if json.loads(settings.read_text()) != mine:
            raise FloatdampInputError("--out", str(out), "a folder of this load case (it holds "
                                      "cases of other settings: use another --out)")
    else:
        _files.write_text(settings, json.dumps(mine, indent=1))
    fmu_dir = out / "fmus"
    systems, fmus = {}, {}
    for config in CONFIGS:
        for seed in range(1, lc.seeds + 1):
            name = case_name(config, seed)
            ssp = out / "systems" / name / "FloatingTurbine.ssp"
            systems[name] = ssp
            if ssp.exists():
                continue
            if not fmus:
                progress(f"building the Wind FMU into {fmu_dir}")
                fmus[WIND] = build_wind_fmu(fmu_dir)
                progress(f"building the Rotor5MW FMU (NREL 5 MW + ROSCO) into {fmu_dir}")
                fmus[ROTOR] = build_rotor_fmu(fmu_dir)
            if config not in fmus:
                kind = "native C" if lc.native else "Python"
                progress(f"building the {kind} {config} platform FMU into {fmu_dir} (about "
                         f"{20 if lc.native else 5} s)")
                if lc.native:
                    from harness.native import build_native_fmu as build_platform
                else:
                    from harness.build import build_fmu as build_platform
                fmus[config] = build_platform(config, fmu_dir)
            progress(f"writing the system of case {name}")
            write_system(lc.spec(config, seed), ssp,
                         fmus={WIND: fmus[WIND], ROTOR: fmus[ROTOR], PLATFORM: fmus[config]})
    return systems


def check_environment() -> None:
    """What every case needs beyond the settings: ROSCO's controller (FileNotFoundError
    naming the command that installs it)."""
    from floatdamp.aero.rotor import installed_rosco_files

    installed_rosco_files()


def run(lc: LoadCase, out, workers: int = 1, scheduler: str | None = None,
        progress=print) -> dict:
    """Run (or resume) the load case into ``out``; returns the summary (also written).

    Every input is checked and the cluster connected before ``out`` is created or locked
    (a refused run leaves nothing); KeyboardInterrupt stops every case in progress."""
    from harness.study import StudyFolder, _executor, check_scheduler

    lc = lc.checked()
    check_environment()
    if scheduler:
        check_scheduler(scheduler, field="--scheduler")
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise FloatdampInputError("--out", str(out), "a folder (it is a file)")
    pool = _executor(workers, scheduler, field="--scheduler")
    try:
        with StudyFolder(out, field="--out", what="load case"):
            result = _run_locked(lc, out, pool, workers, scheduler, progress)
    except BaseException:
        pool.close(abort=True)
        raise
    pool.close()
    return result


def _run_locked(lc: LoadCase, out: Path, pool, workers, scheduler, progress) -> dict:
    systems = prepare(lc, out, progress)
    cases = out / "cases"
    cases.mkdir(exist_ok=True)
    for part in cases.glob(".*.part"):  # a killed run's temporaries (its processes are gone)
        part.unlink(missing_ok=True)
    todo = [name for name in systems if not (cases / f"{name}.json").exists()]
    if len(todo) < len(systems):
        progress(f"{len(systems) - len(todo)} of {len(systems)} cases already in {cases}")
    if todo:
        where = f"the Dask cluster {scheduler}" if scheduler else (
            f"{workers} worker processes" if workers > 1 else "this process")
        progress(f"running {len(todo)} cases of {lc.duration:g} s on {where}")
    futures = {pool.submit(run_case, str(systems[n].resolve()),
                           str((cases / f"{n}.json").resolve()),
                           str((cases / f"{n}.csv").resolve()), lc.duration, lc.step,
                           lc.transient): n for n in todo}
    for k, fut in enumerate(pool.as_completed(list(futures)), 1):
        res = fut.result()
        name = futures[fut]
        progress(f"case {k}/{len(todo)} {name}: pitch std "
                 f"{res['statistics']['pitch']['std']:.4g} deg, "
                 f"{res['wall_time_s']:.1f} s")
    return summarise(lc, out)


# ---------------------------------------------------------------- the summary
def _read_case(out: Path, name: str) -> dict:
    return json.loads((out / "cases" / f"{name}.json").read_text())


def summarise(lc: LoadCase, out: Path) -> dict:
    """Write loadcase.csv, strokes.csv, psd.csv and the PSD figures from the cases."""
    stats = {c: [_read_case(out, case_name(c, s))["statistics"] for s in range(1, lc.seeds + 1)]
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
    with _files.atomic_path(out / "loadcase.csv") as tmp, open(tmp, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["config", "signal", "mean", "std", "std_reduction_pct", "seeds"])
        for c in CONFIGS:
            for sig in SIGNALS:
                t = table[c][sig]
                w.writerow([c, sig, repr(t["mean"]), repr(t["std"]),
                            f"{t['std_reduction_pct']:.3f}", lc.seeds])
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
    psd = _spectra(lc, out)
    figures = _figures(lc, out, psd)
    summary = {"load_case": asdict(lc), "statistics": table, "strokes": strokes,
               "figures": [str(p) for p in figures]}
    _files.write_text(out / "loadcase.json", json.dumps(summary, indent=1))
    return summary


def _spectra(lc: LoadCase, out: Path) -> dict:
    """config -> {"omega": (n,), "pitch": (n,), "heave": (n,)} Welch PSDs (per rad/s; deg^2
    s/rad and m^2 s/rad), averaged over the seeds; also written to psd.csv."""
    from scipy.signal import welch

    from harness.cosim_system import read_csv

    res = {}
    for c in CONFIGS:
        acc = {}
        for s in range(1, lc.seeds + 1):
            t, series = read_csv(out / "cases" / f"{case_name(c, s)}.csv")
            keep = t >= lc.transient - 1e-9
            dt = float(np.median(np.diff(t)))
            n = int(keep.sum())
            nper = min(n, max(256, int(round(200.0 / dt))))  # ~200 s segments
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


def _figures(lc: LoadCase, out: Path, psd: dict) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from floatdamp.dynamics.model import model_options
    from floatdamp.dynamics.modes import natural_modes
    from floatdamp.hydrodynamics.waves import JONSWAP_GAMMA, jonswap

    opts = model_options(lc.model, mooring="linear")
    modes = natural_modes("baseline", radiation=opts.get("radiation"),
                          mooring="linear")
    omegas_n = [2 * math.pi / T for T in modes["periods_s"]]
    paths = []
    for sig, unit in (("pitch", "deg^2 s/rad"), ("heave", "m^2 s/rad")):
        fig, ax = plt.subplots(figsize=(7, 4.2))
        for c, style in zip(CONFIGS, ("k-", "C0-", "C3--")):
            w = psd[c]["omega"]
            m = (w > 0.01) & (w < 2.0)
            ax.semilogy(w[m], psd[c][sig][m], style, lw=1.2, label=c)
        for wn in omegas_n:
            if wn < 2.0:
                ax.axvline(wn, color="0.6", lw=0.8, ls=":")
        ax.set_xlabel("omega (rad/s)")
        ax.set_ylabel(f"{sig} PSD ({unit})")
        title = f"U = {lc.wind:g} m/s, TI = {lc.ti:g}"
        if lc.hs > 0:
            title += f", JONSWAP Hs = {lc.hs:g} m, Tp = {lc.tp:g} s"
            ax2 = ax.twinx()
            w = np.linspace(0.05, 2.0, 400)
            ax2.plot(w, jonswap(w, lc.hs, lc.tp, JONSWAP_GAMMA), color="C2", lw=0.8,
                     alpha=0.7, label="wave spectrum")
            ax2.set_ylabel("wave spectrum (m^2 s/rad)", color="C2")
        ax.set_title(title + f" ({lc.seeds} seeds; dotted: natural frequencies)", fontsize=9)
        ax.legend(loc="upper right", fontsize=8)
        fig.tight_layout()
        path = out / f"psd_{sig}.png"
        with _files.atomic_path(path) as tmp:
            fig.savefig(tmp, dpi=120, format="png")
        plt.close(fig)
        paths.append(path)
    return paths
