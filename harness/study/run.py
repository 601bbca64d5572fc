"""The mass-ratio study: both decay tests, both dampers, several mass ratios.

Cells are ``(test, config, mass_ratio)``. TMD cells run first; each TID cell starts from the
TMD optimum of its own test and mass ratio. Every finished cell is appended to
``study.csv`` at once, so an interrupted run loses nothing and a rerun of the same command
computes only the missing cells. Cells run on local processes (``workers``) or on a Dask
distributed cluster (``scheduler``); the results do not depend on where they ran. Every
optimum is re-run through the Python FMU (``rms_fmu``) unless ``verify`` is off.

One output folder holds one study: one backend, one hydrodynamic dataset and one
coefficient frequency per test. A run that does not match the cells already in
``study.csv`` is refused; a lock (``.floatdamp-study.lock``, ``flock``) keeps two runs from
writing into one folder at once. Cells at other mass ratios from earlier runs stay in
``study.csv``; the report says which they are.

Units (one convention for every file and JSON the harness writes): a column or key that
holds a number with a fixed unit names it (``omega_rad_s``, ``k_N_per_m``, ``c_N_s_per_m``,
``b_kg``, ``kd_N_per_m``, ``reduction_pct``, ``period_s``); the RMS values, whose unit
depends on the test, are in ``rms_unit``: m for heave, deg for pitch (SI inside, degrees
only for what people read). Mass ratios and damping ratios are dimensionless.

Default coefficient frequencies: the study did not publish the frequency of its constant
coefficients. We take, for each test, the baseline's self-consistent natural frequency of
the mode that test excites (the frequency at which the free decay oscillates, so added mass
and radiation damping are right where the motion is): heave 0.363 rad/s, pitch 0.238 rad/s
for the shipped data (:func:`floatdamp.dynamics.modes.resonant_omega`).
"""
from __future__ import annotations

import csv
import hashlib
import math
import os
import signal
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from floatdamp.errors import FloatdampInputError
from floatdamp.harness.results import (PARAMETER_KEYS, RMS_UNIT, TESTS, model_label,  # noqa: F401
                                      parameters_of, rms_units)

#: Damper parameters (FMU variable names, SI) -> file columns / JSON keys with their unit.
#: What a designer checks of each optimum (floatdamp.harness.design.metrics), from its decay.
DESIGN_COLUMNS = ("stroke_max_m", "stroke_rms_m", "damper_force_max_N", "tuned_period_s",
                  "tuned_damping_ratio", "rms_change_k_minus_10_pct", "rms_change_k_plus_10_pct")
COLUMNS = ("test", "config", "mass_ratio", "omega_rad_s", "rms_unit", "rms", "baseline_rms",
           "reduction_pct", *PARAMETER_KEYS.values(), "rms_fmu", "evaluations", "on_bound",
           "backend", "model", "hydro", *DESIGN_COLUMNS)
TEXT_COLUMNS = ("test", "config", "rms_unit", "on_bound", "backend", "model", "hydro")
DEFAULT_MASS_RATIOS = (0.01, 0.03, 0.05, 0.07)
CONFIGS = ("tmd", "tid")
LOCK_NAME = ".floatdamp-study.lock"


@dataclass(frozen=True)
class Cell:
    test: str
    config: str
    mass_ratio: float
    omega: float
    network: str = ""  # a network file's text, registered where the cell runs

    @property
    def key(self):
        return (self.test, self.config, round(self.mass_ratio, 10))


def row_key(row) -> tuple:
    return (row["test"], row["config"], round(row["mass_ratio"], 10))


def default_omegas(hydro=None) -> dict:
    from floatdamp.dynamics.modes import resonant_omega

    return {"heave": resonant_omega("heave", hydro=hydro),
            "pitch": resonant_omega("pitch", hydro=hydro)}


def hydro_id(hydro=None) -> str:
    """Short content hash of a hydrodynamic dataset (the shipped one for None)."""
    from floatdamp.hydrodynamics.hydro import as_table

    t = as_table(hydro)
    h = hashlib.sha256()
    for arr in (t.omega, t.A, t.B, t.K, t.reference_point):
        h.update(np.ascontiguousarray(arr, float).tobytes())
    return h.hexdigest()[:12]


def study_columns(configs=CONFIGS) -> tuple[str, ...]:
    """The columns of a study.csv of ``configs``: :data:`COLUMNS`, with the parameters of
    network files after the built-ins' (each ``<name>_<unit>``)."""
    from floatdamp.dynamics.model import TUNABLES

    own = tuple(dict.fromkeys(PARAMETER_KEYS[n] for c in configs for n in TUNABLES[c]
                              if n not in PARAMETER_KEYS.keys()))
    if not own:
        return COLUMNS
    at = COLUMNS.index("rms_fmu")
    return COLUMNS[:at] + own + COLUMNS[at:]


def _unit(name: str) -> str:
    from floatdamp.mechanics.networks import unit_of

    return unit_of(name)


def parameter_columns(params: dict) -> dict:
    """Damper parameters as unit-named keys (NaN for the built-ins' a damper does not
    have)."""
    out = {col: math.nan for col in PARAMETER_KEYS.values()}
    out.update({PARAMETER_KEYS[n]: float(v) for n, v in params.items()})
    return out


# ---------------------------------------------------------------- one cell (runs anywhere)
def run_cell(cell: Cell, backend_name: str, build_dir: str | None, tmd_start: dict | None,
             baseline_rms: float, verify_dir: str | None, hydro=None,
             hydro_key: str = "", options: dict | None = None) -> dict:
    """Optimise one cell, verify it through the FMU and take its design metrics; returns a
    CSV row (file units)."""
    from floatdamp.harness.evaluation.backends import FMUBackend, make_backend
    from floatdamp.harness.design.metrics import optimum_metrics
    from floatdamp.harness.design.optimize import on_bounds, optimize_cell, search_bounds

    if cell.network:
        from floatdamp.mechanics.networks import parse_network, register

        register(parse_network(cell.network, f"{cell.config}.toml"))
    backend = make_backend(backend_name, build_dir, hydro, options)
    opt = optimize_cell(cell.config, cell.test, cell.mass_ratio, cell.omega, backend,
                        hydro=hydro, tmd_start=tmd_start, baseline_rms=baseline_rms)
    fmu = math.nan
    if verify_dir is not None:
        be = backend if backend.name == "fmu" else FMUBackend(verify_dir, hydro, options)
        fmu = be.rms(cell.config, cell.test, cell.mass_ratio, cell.omega, opt.parameters)
    u = lambda v: rms_units(cell.test, v)  # noqa: E731
    d = optimum_metrics(cell.config, cell.test, cell.mass_ratio, cell.omega, opt.parameters,
                        options=options, hydro=hydro, backend=backend,
                        rms=lambda p: backend.rms(cell.config, cell.test, cell.mass_ratio,
                                                  cell.omega, p))
    design = {"stroke_max_m": d["stroke_max_m"], "stroke_rms_m": d["stroke_rms_m"],
              "damper_force_max_N": d["damper_force_max_N"],
              "tuned_period_s": d["tuned_mode"]["period_s"],
              "tuned_damping_ratio": d["tuned_mode"]["damping_ratio"],
              # the tuning spring's (k; a network file's own, floatdamp.harness.design.metrics)
              "rms_change_k_minus_10_pct": list(d["mistuning_rms_change_pct"].values())[0],
              "rms_change_k_plus_10_pct": list(d["mistuning_rms_change_pct"].values())[1]}
    return {"test": cell.test, "config": cell.config, "mass_ratio": cell.mass_ratio,
            "omega_rad_s": cell.omega, "rms_unit": RMS_UNIT[cell.test], "rms": u(opt.rms),
            "baseline_rms": u(opt.baseline_rms), "reduction_pct": opt.reduction_pct,
            **parameter_columns(opt.parameters), "rms_fmu": u(fmu),
            "evaluations": opt.evaluations,
            "on_bound": ";".join(on_bounds(opt.parameters, search_bounds(
                cell.mass_ratio, config=cell.config))),
            "backend": backend.name, "model": model_label(options), "hydro": hydro_key,
            **design}


# ---------------------------------------------------------------- results file
def read_rows(path: Path, columns=COLUMNS) -> list[dict]:
    """The rows of a ``study.csv`` (file units, the ``columns`` of its configurations,
    :func:`study_columns`); a foreign header is refused."""
    path = Path(path)
    if not path.exists():
        return []
    rows = []
    with open(path, newline="") as fh:
        reader = csv.DictReader(fh)
        if tuple(reader.fieldnames or ()) != tuple(columns):
            raise FloatdampInputError("out", str(path.parent),
                                      "a folder without a study.csv of another format "
                                      f"({path} has other columns, e.g. from an older "
                                      "floatdamp or other --network files); use another "
                                      "--out")
        for r in reader:
            if None in r.values():  # a line cut short by a crash: ignored, recomputed
                continue
            rows.append({k: (r[k] if k in TEXT_COLUMNS else
                             int(r[k]) if k == "evaluations" else float(r[k]))
                         for k in columns})
    return rows


def _cut_partial_line(path: Path) -> None:
    """Remove a last line without newline (a write cut short by a crash)."""
    if not path.exists():
        return
    data = path.read_bytes()
    if data and not data.endswith(b"\n"):
        with open(path, "r+b") as fh:
            fh.truncate(data.rfind(b"\n") + 1)


def append_row(path: Path, row: dict, columns=COLUMNS) -> None:
    """Append one row (header first for a new file), flushed to disk; Ctrl-C is held off
    while the line is written so that it is never cut in two."""
    masked = hasattr(signal, "pthread_sigmask")
    if masked:
        old = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        new = not path.exists()
        with open(path, "a", newline="") as fh:
            w = csv.writer(fh)
            if new:
                w.writerow(columns)
            w.writerow([row[c] if c in TEXT_COLUMNS else
                        str(int(row[c])) if c == "evaluations" else
                        repr(float(row.get(c, math.nan))) for c in columns])
            fh.flush()
            os.fsync(fh.fileno())
    finally:
        if masked:
            signal.pthread_sigmask(signal.SIG_SETMASK, old)


def sort_rows(rows, configs=CONFIGS):
    order = {(t, c): i for i, (t, c) in enumerate((t, c) for t in TESTS for c in configs)}
    return sorted(rows, key=lambda r: (order[(r["test"], r["config"])], r["mass_ratio"]))


def rewrite_sorted(path: Path, configs=CONFIGS) -> list[dict]:
    """Rewrite ``study.csv`` in canonical order (atomic replace); returns the rows."""
    from floatdamp.harness.files import atomic_path

    columns = study_columns(configs)
    rows = sort_rows(read_rows(path, columns), configs)
    with atomic_path(path) as tmp:
        tmp.unlink()  # append_row writes the header into a new file
        for r in rows:
            append_row(tmp, r, columns)
    return rows


# ---------------------------------------------------------------- the output folder
class StudyFolder:
    """The ``--out`` folder held for one run: created if needed, locked against a second
    run, and removed again when a refused run leaves nothing in it. ``field`` and ``what``
    name the folder in messages (a ``loadcase`` folder is held the same way)."""

    def __init__(self, out, field: str = "out", what: str = "study"):
        self.path = Path(out)
        self.field, self.what = field, what
        self.created = False
        self._fh = None

    def __enter__(self):
        import fcntl

        p = self.path
        if p.exists() and not p.is_dir():
            raise FloatdampInputError(self.field, str(p), "a folder (it is a file)")
        try:
            if not p.exists():
                p.mkdir(parents=True)
                self.created = True
            self._fh = open(p / LOCK_NAME, "a+")
        except OSError as exc:
            self._cleanup()
            raise FloatdampInputError(self.field, str(p),
                                      f"a folder that can be written ({exc.strerror})") from None
        try:
            fcntl.flock(self._fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            self._fh.seek(0)
            pid = self._fh.read().strip() or "?"
            self._fh.close()
            self._fh = None
            raise FloatdampInputError(self.field, str(p), f"a folder no other {self.what} is "
                                      f"writing to (process {pid} holds its lock)") from None
        self._fh.seek(0)
        self._fh.truncate()
        self._fh.write(f"{os.getpid()}\n")
        self._fh.flush()
        return self

    def __exit__(self, exc_type, exc, tb):
        # the lock file goes while the lock is still held: whoever opens it afterwards
        # makes a new one
        (self.path / LOCK_NAME).unlink(missing_ok=True)
        self._fh.close()
        self._fh = None
        if exc_type is not None and not isinstance(exc, KeyboardInterrupt):
            self._cleanup()
        return False

    def _cleanup(self):
        if self.created:
            try:
                (self.path / LOCK_NAME).unlink(missing_ok=True)
                self.path.rmdir()  # only when empty
            except OSError:
                pass


# ---------------------------------------------------------------- executors
class _LocalPool:
    """Local worker processes that die with this one (:func:`floatdamp.harness.procs.worker_init`:
    a study or load case killed with SIGKILL leaves no worker running) and ignore Ctrl-C
    (this process stops them)."""

    def __init__(self, workers: int):
        import concurrent.futures as cf
        import multiprocessing as mp

        from floatdamp.harness.procs import worker_init

        self.pool = cf.ProcessPoolExecutor(max_workers=workers,
                                           mp_context=mp.get_context("spawn"),
                                           initializer=worker_init, initargs=(os.getpid(),))

    def submit(self, fn, *args):
        return self.pool.submit(fn, *args)

    def as_completed(self, futures):
        import concurrent.futures as cf

        return cf.as_completed(futures)

    def close(self, abort: bool = False):
        if abort:  # stop cells in progress too (interrupt): their rows are not written
            procs = list(getattr(self.pool, "_processes", {}).values())
            self.pool.shutdown(wait=False, cancel_futures=True)
            for proc in procs:
                proc.terminate()
            for proc in procs:
                proc.join(5)
        else:
            self.pool.shutdown(cancel_futures=True)


class _Serial:
    class _Done:
        def __init__(self, value):
            self._value = value

        def result(self):
            return self._value

    def submit(self, fn, *args):
        return self._Done(fn(*args))

    def as_completed(self, futures):
        return iter(futures)

    def close(self, abort: bool = False):
        pass


class _DaskPool:
    def __init__(self, address: str, field: str = "scheduler"):
        from distributed import Client

        check_scheduler(address, field=field)
        try:
            self.client = Client(address, timeout=f"{CONNECT_TIMEOUT_S:g}s")
        except Exception as exc:  # refused, timed out, or not speaking Dask at all
            reason = " ".join(str(exc).split())[:120] or type(exc).__name__
            raise FloatdampInputError(field, address, "the address of a running Dask "
                                      f"scheduler (connecting failed: {reason})") from None

    def submit(self, fn, *args):
        return self.client.submit(fn, *args, pure=False)

    def as_completed(self, futures):
        from distributed import as_completed

        return as_completed(futures)

    def close(self, abort: bool = False):
        self.client.close()


#: Seconds to wait for a Dask scheduler to answer (a TCP connect, then Dask's handshake).
CONNECT_TIMEOUT_S = 2.0


def check_scheduler(address: str, timeout: float = CONNECT_TIMEOUT_S,
                    field: str = "scheduler") -> str:
    """Fail fast on an unreachable Dask scheduler: a TCP connection within ``timeout`` s
    (protocols other than tcp/tls are left to Dask)."""
    import asyncio
    import socket
    from urllib.parse import urlsplit

    parts = urlsplit(address if "://" in address else "tcp://" + address)
    if parts.scheme not in ("tcp", "tls"):
        return address
    try:
        host, port = parts.hostname, parts.port
    except ValueError:
        host, port = None, None
    if not host or not port:
        raise FloatdampInputError(field, address, "an address tcp://HOST:PORT")
    try:
        socket.create_connection((host, port), timeout=timeout).close()
    except OSError as exc:
        reason = (f"no answer within {timeout:g} s" if isinstance(exc, TimeoutError)
                  else (exc.strerror or type(exc).__name__).lower())
        raise FloatdampInputError(field, address,
                                  f"a reachable Dask scheduler ({reason})") from None
    # a port that accepts but never speaks Dask would hang distributed.Client for ever
    # (tls needs the cluster's security settings: left to Dask)
    if parts.scheme != "tcp":
        return address
    try:
        reply = asyncio.run(asyncio.wait_for(_dask_identity(address, timeout), timeout))
    except Exception as exc:  # noqa: BLE001 - timed out, closed, or another protocol
        reason = (f"no Dask answer within {timeout:g} s" if isinstance(exc, TimeoutError)
                  else " ".join(str(exc).split())[:120] or type(exc).__name__)
        raise FloatdampInputError(field, address,
                                  f"a running Dask scheduler ({reason})") from None
    if not isinstance(reply, dict) or reply.get("type") != "Scheduler":
        raise FloatdampInputError(field, address, "a running Dask scheduler (it answers, "
                                  "but not as one)")
    return address


async def _dask_identity(address: str, timeout: float):
    """The scheduler's reply to Dask's ``identity`` request."""
    from distributed.comm import connect

    comm = await connect(address, timeout=timeout)
    try:
        await comm.write({"op": "identity", "reply": True})
        return await comm.read()
    finally:
        await comm.close()


def _executor(workers: int, scheduler: str | None, field: str = "scheduler"):
    if scheduler:
        return _DaskPool(scheduler, field)
    if workers > 1:
        return _LocalPool(workers)
    return _Serial()


# ---------------------------------------------------------------- the study
def check_omega(field: str, omega, hydro=None) -> float:
    """A coefficient frequency inside the hydro data's range (rad/s)."""
    from floatdamp.errors import check_range
    from floatdamp.hydrodynamics.hydro import as_table

    lo, hi = as_table(hydro).frequency_range
    return check_range(field, omega, lo, hi)


def _check_existing(done: dict, omegas: dict, backend: str, hkey: str, csv_path: Path):
    """The cells already in study.csv must come from the same backend, data, frequencies."""
    for r in done.values():
        if r["backend"] != backend:
            raise FloatdampInputError("backend", backend, f"{r['backend']}, the backend of "
                                      f"the cells already in {csv_path} (or another --out)")
        if r["hydro"] != hkey:
            raise FloatdampInputError("hydro", hkey, f"the dataset of the cells already in "
                                      f"{csv_path} (hydro id {r['hydro']}), or another --out")
        t = r["test"]
        if not math.isclose(r["omega_rad_s"], omegas[t], rel_tol=1e-9):
            raise FloatdampInputError(f"omega_{t}", omegas[t], f"{r['omega_rad_s']!r}, the "
                                      f"frequency of the {t} cells already in {csv_path} "
                                      "(or another --out)")


def run_study(out_dir, *, mass_ratios=DEFAULT_MASS_RATIOS, omega_heave=None, omega_pitch=None,
              backend: str = "exact", workers: int = 1, scheduler: str | None = None,
              build_dir=None, hydro=None, verify: bool = True, report: bool = True,
              progress: bool = True, notice=None, options: dict | None = None,
              networks=()) -> list[dict]:
    """Run (or resume) the study into ``out_dir``; returns the rows of ``study.csv``.

    ``networks``: network files (:func:`floatdamp.mechanics.networks.load_network`) studied
    after the TMD and the TID, with the same cells.

    Input errors (FloatdampInputError, fields ``omega_heave``, ``omega_pitch``, ``backend``,
    ``hydro``, ``out``, ``build_dir``, ``scheduler``) are raised before any cell runs; a
    folder created for a refused run is removed again. KeyboardInterrupt stops the workers
    and propagates; the cells finished so far are in study.csv.
    """
    from floatdamp.harness.evaluation.backends import make_backend

    from floatdamp.mechanics.networks import load_network

    mass_ratios = [float(m) for m in mass_ratios]
    own = {}
    for path in networks:
        net = load_network(path)
        own[net.name] = Path(path).read_text(encoding="utf-8")
    configs = CONFIGS + tuple(own)
    columns = study_columns(configs)
    omegas = default_omegas(hydro)
    for t, w in (("heave", omega_heave), ("pitch", omega_pitch)):
        if w is not None:
            omegas[t] = check_omega(f"omega_{t}", w, hydro)
    be = make_backend(backend, build_dir, hydro, options)
    hkey = hydro_id(hydro)
    if scheduler:
        check_scheduler(scheduler)
    with StudyFolder(out_dir) as folder:
        out = folder.path
        csv_path = out / "study.csv"
        _cut_partial_line(csv_path)
        done = {row_key(r): r for r in read_rows(csv_path, columns)}
        _check_existing(done, omegas, be.name, hkey, csv_path)
        ex = _executor(workers, scheduler)  # connects to a cluster now: fail fast
        aborted = True
        try:
            _run_cells(ex, done, csv_path, be, omegas, mass_ratios, build_dir, hydro, hkey,
                       verify, progress, notice, options, own)
            aborted = False
        finally:
            ex.close(abort=aborted)
        rows = rewrite_sorted(csv_path, configs)
        write_netcdf(rows, out / "study.nc", configs)
        if report:
            from floatdamp.harness.study.report import write_report

            write_report(rows, out, mass_ratios=mass_ratios, hydro=hydro, options=options)
    return rows


def _run_cells(ex, done, csv_path, be, omegas, mass_ratios, build_dir, hydro, hkey, verify,
               progress, notice, options=None, own=None):
    """Build what is missing, then run the cells not in ``done``, appending each row.
    ``own``: {name: file text} of the network files studied after the TMD and TID."""
    from floatdamp.harness.evaluation.backends import DEFAULT_BUILD, FMUBackend, ensure_fmus

    own = own or {}
    configs = CONFIGS + tuple(own)
    columns = study_columns(configs)
    fmus = ("baseline",) + configs
    ensure_fmus(be, configs=fmus, progress=notice)
    verify_dir = None
    if verify:
        verify_be = be if be.name == "fmu" else FMUBackend(build_dir or DEFAULT_BUILD, hydro,
                                                           options)
        ensure_fmus(verify_be, configs=fmus, progress=notice)
        verify_dir = str(verify_be.build_dir)
    baseline = {t: be.rms("baseline", t, None, omegas[t]) for t in TESTS}
    cells = [Cell(t, c, mu, omegas[t], own.get(c, "")) for c in configs for t in TESTS
             for mu in mass_ratios]
    todo = [c for c in cells if c.key not in done]
    bar = _progress(len(cells), len(cells) - len(todo), progress)
    bdir = None if build_dir is None else str(build_dir)
    hpath = None if hydro is None else str(hydro)
    try:
        for config in configs:
            futures = {}
            for cell in (c for c in todo if c.config == config):
                start = None
                if config == "tid":
                    start = parameters_of(done[(cell.test, "tmd", round(cell.mass_ratio, 10))])
                fut = ex.submit(run_cell, cell, be.name, bdir, start, baseline[cell.test],
                                verify_dir, hpath, hkey, options)
                futures[fut] = cell
            for fut in ex.as_completed(list(futures)):
                row = fut.result()
                append_row(csv_path, row, columns)  # at once: nothing is lost on interrupt
                done[futures[fut].key] = row
                bar.update(1)
    finally:
        bar.close()


def _progress(total, initial, enabled):
    from tqdm import tqdm

    return tqdm(total=total, initial=initial, desc="study cells", unit="cell",
                disable=not enabled, file=sys.stderr)


#: CF-style (UDUNITS) units and long names of the study.nc variables.
NC_VARIABLES = {
    "rms": ("", "RMS of the decay with the optimised damper"),
    "baseline_rms": ("", "RMS of the decay without damper"),
    "rms_fmu": ("", "RMS of the optimum re-run through the Python FMU"),
    "reduction_pct": ("percent", "RMS reduction against the baseline"),
    "k": ("N m-1", "damper spring k"),
    "c": ("N s m-1", "damper dashpot c"),
    "b": ("kg", "inerter b"),
    "kd": ("N m-1", "series spring kd"),
    "omega": ("rad s-1", "frequency of the constant hydrodynamic coefficients"),
    "evaluations": ("1", "objective evaluations of the optimiser"),
    "stroke_max": ("m", "largest damper stroke of the optimum's decay, over the columns"),
    "stroke_rms": ("m", "RMS damper stroke of the optimum's decay, largest column"),
    "damper_force_max": ("N", "largest axial damper force on a column top in the decay"),
    "tuned_period": ("s", "period of the damper-tuned mode"),
    "tuned_damping_ratio": ("1", "damping ratio of the damper-tuned mode"),
    "rms_change_k_minus_10": ("percent", "RMS change with the spring k 10 % softer"),
    "rms_change_k_plus_10": ("percent", "RMS change with the spring k 10 % stiffer"),
}
NC_RMS_UNITS = {"heave": "m", "pitch": "degree"}


def write_netcdf(rows, path: Path, configs=CONFIGS) -> None:
    """``study.nc``: one variable per quantity, dims (config, mass_ratio) for the RMS values
    of each test (``heave_rms`` in m, ``pitch_rms`` in degree: one unit per variable), dims
    (test, config, mass_ratio) for the rest; CF ``units`` and ``long_name`` on each."""
    import xarray as xr

    tests = [t for t in TESTS if any(r["test"] == t for r in rows)]
    mus = sorted({r["mass_ratio"] for r in rows})
    from floatdamp.dynamics.model import TUNABLES

    shape = (len(tests), len(configs), len(mus))
    nc_variables = dict(NC_VARIABLES)
    cf_units = {"N/m": "N m-1", "N s/m": "N s m-1", "kg": "kg"}
    keys = dict(PARAMETER_KEYS)
    for n in dict.fromkeys(n for c in configs for n in TUNABLES[c]):
        if n not in keys:  # a network file's parameter
            var = n if n not in NC_VARIABLES else f"{n}_parameter"
            nc_variables[var] = (cf_units[_unit(n)], f"network parameter {n}")
            keys[var] = PARAMETER_KEYS[n]
    source = {"rms": "rms", "baseline_rms": "baseline_rms", "rms_fmu": "rms_fmu",
              "reduction_pct": "reduction_pct", "omega": "omega_rad_s",
              "evaluations": "evaluations", **keys,
              "stroke_max": "stroke_max_m", "stroke_rms": "stroke_rms_m",
              "damper_force_max": "damper_force_max_N", "tuned_period": "tuned_period_s",
              "tuned_damping_ratio": "tuned_damping_ratio",
              "rms_change_k_minus_10": "rms_change_k_minus_10_pct",
              "rms_change_k_plus_10": "rms_change_k_plus_10_pct"}
    data = {n: np.full(shape, np.nan) for n in nc_variables}
    for r in rows:
        i, j, m = tests.index(r["test"]), configs.index(r["config"]), mus.index(r["mass_ratio"])
        for n, col in source.items():
            data[n][i, j, m] = r[col]
    variables = {}
    for n, (units, long_name) in nc_variables.items():
        if n in ("rms", "baseline_rms", "rms_fmu"):
            for i, t in enumerate(tests):
                variables[f"{t}_{n}"] = (("config", "mass_ratio"), data[n][i],
                                         {"units": NC_RMS_UNITS[t],
                                          "long_name": f"{t} {long_name}"})
        else:
            variables[n] = (("test", "config", "mass_ratio"), data[n],
                            {"units": units, "long_name": long_name})
    ds = xr.Dataset(variables, coords={"test": tests, "config": list(configs),
                                       "mass_ratio": ("mass_ratio", mus,
                                                      {"units": "1", "long_name":
                                                       "total damper mass / platform mass"})})
    backends = sorted({r["backend"] for r in rows})
    ds.attrs.update(title="floatdamp mass-ratio study", Conventions="CF-1.8",
                    backend=", ".join(backends),
                    hydro=", ".join(sorted({r["hydro"] for r in rows})),
                    protocol="free decay 250 s, dt 0.01 s, heave 1 m / pitch 5 deg")
    from floatdamp.harness.files import atomic_path

    with atomic_path(path) as tmp:
        ds.to_netcdf(tmp)
