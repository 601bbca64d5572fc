"""Run a floating-turbine system (``floatdamp.harness.system.ssp``) in libcosim, or in an fmpy master loop.

Engines:

* ``libcosim`` (OSP, through libcosimpy): an ``.ssp`` archive is loaded by libcosim's own SSP
  loader (``CosimExecution.from_ssp_file`` with the step given), an
  ``OspSystemStructure.xml`` by its OSP loader (``from_osp_config_file``; the file's
  ``BaseStepSize`` is replaced by the step given in a temporary copy whose FMU sources are
  made absolute). libcosim's fixed-step algorithm couples the FMUs Jacobi-style: in every
  step each FMU advances with the inputs transferred at the previous communication point.
  The steps are taken, and the signals read after each from a last-value observer, by one C
  loop (``data/cosim_recorder.c``, compiled once into the kernels' cache) over libcosimc's
  own functions.
* ``fmpy``: the same FMUs, the same parameter values (read from the same file by the same
  rules: a component takes the names of its bound parameter set that its FMU has) and the
  same sequence as libcosim 0.10's ``fixed_step_algorithm``: set start values, setup and
  enter initialisation mode, N rounds (N = number of FMUs) of "set the transferred inputs,
  read the outputs, transfer", exit initialisation mode (inputs set first), transfer; then per
  step "set the transferred inputs, doStep(t, h), read the outputs", transfer. Times are
  integer nanoseconds converted as libcosim does: ``t = ns / 1e9`` and the step size as
  the difference of the converted end and start points (libcosim ``to_double_duration``,
  include/cosim/time.hpp), so ``h`` differs from the nominal step by up to ~1e-13 s (18
  distinct values over an hour of 0.025 s steps). With the same conversion the two engines
  agree bit for bit (measured: paper and oc4 models); this is the reference against which
  the libcosim run is tested.

Signals (:data:`SIGNALS`), sampled after every step, ``t = h, 2h, ..., T``: platform
``surge``, ``heave`` (m), ``pitch`` (deg; the FMU's output is rad), ``hub_velocity`` (m/s),
rotor ``thrust`` (N), ``rotor_speed`` (rpm), ``blade_pitch`` (deg), ``generator_power`` (W),
the damper strokes ``stroke_2..4`` (m) when the platform has dampers, ``wind_speed`` (m/s)
and ``wave_elevation`` (m) when the platform FMU has it, and the structural loads where the
platform FMU has them: ``tower_base_moment`` (N m), ``fairlead_tension_1..3`` (N),
``damper_force_2..4`` (N). Statistics: ``mean``, ``std``
(population), ``min``, ``max`` of the samples with ``t >= transient``.

Process: :func:`run` steps the engine in a child process of its own
(``python -m floatdamp.harness.system.cosim``) whose temporary folder (``TMPDIR``: libcosim's and fmpy's
unpacked FMUs, the loaded archive) belongs to the call and is removed whatever the child did.
libcosim terminates its process when an FMU fails inside its worker threads (``std::terminate``,
status 134), and Python FMUs share the host's interpreter, so any engine failure (an exception,
an abort, a crash) becomes one RuntimeError with the engine's own message here. The child dies
with its caller (:mod:`floatdamp.harness.procs`) and reports its progress, which ``floatdamp cosim``
prints on stderr.

Communication step: at most :data:`MAX_STEP`. libcosim's fixed-step coupling holds the rotor
thrust (on the platform) and the hub velocity and wind (on the rotor) over each step, so the
aerodynamic damping of the platform and ROSCO's feedback see the motion one step late; the
rotor itself calls ROSCO every DISCON ``DT`` (0.0125 s) whatever the step. Measured on the
paper TMD system (native FMU, 12 m/s, TI 0.1, JONSWAP Hs 2 m, Tp 10 s, 1200 s, statistics after
200 s) against a step of 0.0125 s (one controller sample): platform pitch std -0.6 % at
0.025 s, -0.8 % at 0.05 s, -4.1 % at 0.1 s, -10.6 % at 0.2 s, -43 % at 1 s; thrust std -0.3,
-1.9, -4.1, -8.3, -27 %; rotor-speed std -0.8, -1.8, -3.8, -7.8, -31 %. 0.05 s (four
controller samples, 60 steps per period of the shortest wave of the hydrodynamic data,
2 rad/s) keeps every std within 2 %.

CSV columns carry their units: ``time_s``, ``surge_m``, ``pitch_deg``,
``hub_velocity_m_per_s``, ``thrust_N``, ``rotor_speed_rpm``, ... (:data:`CSV_COLUMNS`).
"""
from __future__ import annotations

from dataclasses import dataclass, field
import contextlib
import csv
import gc
import math
import os
from pathlib import Path
import signal
import subprocess
import sys
import tempfile
import time as _time
import zipfile
from xml.etree import ElementTree as ET

import numpy as np

from floatdamp.errors import FloatdampInputError, check_range
from floatdamp.harness.system.ssp import (COMPONENTS, NS, OSP_NS, PLATFORM, ROTOR, SSD_FILE, WIND,
                         fmu_variables, ssv_parameters)
from floatdamp.harness import DATA

#: (signal, component, FMU variable, factor to the reported unit, required)
SIGNALS = (
    ("surge", PLATFORM, "surge", 1.0, True),
    ("heave", PLATFORM, "heave", 1.0, True),
    ("pitch", PLATFORM, "pitch", 180.0 / math.pi, True),
    ("hub_velocity", PLATFORM, "hub_velocity", 1.0, True),
    ("thrust", ROTOR, "thrust", 1.0, True),
    ("rotor_speed", ROTOR, "rotor_speed", 1.0, True),
    ("blade_pitch", ROTOR, "blade_pitch", 1.0, True),
    ("generator_power", ROTOR, "generator_power", 1.0, True),
    ("stroke_2", PLATFORM, "stroke_2", 1.0, False),
    ("stroke_3", PLATFORM, "stroke_3", 1.0, False),
    ("stroke_4", PLATFORM, "stroke_4", 1.0, False),
    ("wind_speed", WIND, "wind_speed", 1.0, False),
    ("wave_elevation", PLATFORM, "wave_elevation", 1.0, False),
    # structural loads (platform FMU outputs where it has them; floatdamp.harness.system.loadcase's fatigue)
    ("tower_base_moment", PLATFORM, "tower_base_moment", 1.0, False),
    ("fairlead_tension_1", PLATFORM, "fairlead_tension_1", 1.0, False),
    ("fairlead_tension_2", PLATFORM, "fairlead_tension_2", 1.0, False),
    ("fairlead_tension_3", PLATFORM, "fairlead_tension_3", 1.0, False),
    ("damper_force_2", PLATFORM, "damper_force_2", 1.0, False),
    ("damper_force_3", PLATFORM, "damper_force_3", 1.0, False),
    ("damper_force_4", PLATFORM, "damper_force_4", 1.0, False),
)
UNITS = {"surge": "m", "heave": "m", "pitch": "deg", "hub_velocity": "m/s", "thrust": "N",
         "rotor_speed": "rpm", "blade_pitch": "deg", "generator_power": "W",
         "stroke_2": "m", "stroke_3": "m", "stroke_4": "m", "wind_speed": "m/s",
         "wave_elevation": "m", "tower_base_moment": "N m",
         **{f"fairlead_tension_{i}": "N" for i in (1, 2, 3)},
         **{f"damper_force_{i}": "N" for i in (2, 3, 4)}}
#: CSV column of each signal (and of the time), the unit in the name.
_UNIT_SUFFIX = {"m": "m", "deg": "deg", "m/s": "m_per_s", "N": "N", "rpm": "rpm", "W": "W",
                "s": "s", "N m": "N_m"}
CSV_COLUMNS = {"time": "time_s", **{n: f"{n}_{_UNIT_SUFFIX[u]}" for n, u in UNITS.items()}}
DEFAULT_TRANSIENT = 600.0
ENGINES = ("libcosim", "fmpy")
#: Largest communication step (s): see the module docstring for why and the measured errors.
MAX_STEP = 0.05


# --------------------------------------------------------------------------- system files
@dataclass
class Component:
    fmu: Path
    values: dict = field(default_factory=dict)   # name -> (type, python value)


@dataclass
class System:
    """A loaded system: components (FMUs unpacked or referenced), values, connections."""

    path: Path
    kind: str                                   # "ssp" or "osp"
    components: dict
    connections: list
    workdir: tempfile.TemporaryDirectory | None = None

    def close(self):
        if self.workdir is not None:
            self.workdir.cleanup()
            self.workdir = None


def _value(kind: str, text: str):
    if kind == "Real":
        return float(text)
    if kind == "Integer":
        return int(text)
    if kind == "Boolean":
        return text.strip().lower() in ("true", "1")
    raise ValueError(f"unsupported parameter type {kind}")


def load_system(path) -> System:
    """Read an ``.ssp`` archive or an ``OspSystemStructure.xml`` (FloatdampInputError if it is
    neither, or lacks a component or connection the floating turbine needs)."""
    path = Path(path)
    if not path.is_file():
        raise FloatdampInputError("--system", str(path), "an existing .ssp or OSP .xml file")
    if path.suffix == ".ssp":
        system = _load_ssp(path)
    elif path.suffix == ".xml":
        system = _load_osp(path)
    else:
        raise FloatdampInputError("--system", str(path), "a .ssp archive or an "
                                  "OspSystemStructure.xml")
    missing = [c for c in COMPONENTS if c not in system.components]
    if missing:
        system.close()
        raise FloatdampInputError("--system", str(path),
                                  f"a system with the components {', '.join(COMPONENTS)} "
                                  f"(missing {', '.join(missing)})")
    return system


def _load_ssp(path: Path) -> System:
    work = tempfile.TemporaryDirectory(prefix=_tmp_prefix())
    root_dir = Path(work.name)
    try:
        with zipfile.ZipFile(path) as z:
            z.extractall(root_dir)
        root = ET.parse(root_dir / SSD_FILE).getroot()
    except (zipfile.BadZipFile, KeyError, OSError, ET.ParseError) as exc:
        work.cleanup()
        raise FloatdampInputError("--system", str(path),
                                  f"an SSP archive with a {SSD_FILE} ({exc})") from None
    q = lambda p, t: f"{{{NS[p]}}}{t}"  # noqa: E731
    comps = {}
    for el in root.iter(q("ssd", "Component")):
        fmu = root_dir / el.get("source")
        names = {v.name: v for v in fmu_variables(fmu).values()}
        values = {}
        for b in el.iter(q("ssd", "ParameterBinding")):
            if b.get("source"):
                params = ssv_parameters((root_dir / b.get("source")).read_bytes())
                for name, (kind, text, _unit) in params.items():
                    if name in names and names[name].causality in ("parameter", "input"):
                        values[name] = (kind, _value(kind, text))
        comps[el.get("name")] = Component(fmu, values)
    conns = [(c.get("startElement"), c.get("startConnector"), c.get("endElement"),
              c.get("endConnector")) for c in root.iter(q("ssd", "Connection"))]
    return System(path, "ssp", comps, conns, work)


def _load_osp(path: Path) -> System:
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as exc:
        raise FloatdampInputError("--system", str(path), f"well-formed XML ({exc})") from None
    q = lambda t: f"{{{OSP_NS}}}{t}"  # noqa: E731
    if root.tag != q("OspSystemStructure"):
        raise FloatdampInputError("--system", str(path), "an OspSystemStructure.xml")
    comps = {}
    for sim in root.iter(q("Simulator")):
        values = {}
        for iv in sim.iter(q("InitialValue")):
            t = next(iter(iv))
            kind = t.tag.split("}")[1]
            values[iv.get("variable")] = (kind, _value(kind, t.get("value")))
        comps[sim.get("name")] = Component((path.parent / sim.get("source")).resolve(), values)
    conns = []
    for vc in root.iter(q("VariableConnection")):
        a, b = list(vc.iter(q("Variable")))
        conns.append((a.get("simulator"), a.get("name"), b.get("simulator"), b.get("name")))
    return System(path, "osp", comps, conns)


def signals_of(system: System) -> list[tuple]:
    """The :data:`SIGNALS` this system has (required ones checked)."""
    out = []
    names = {c: set(fmu_variables(system.components[c].fmu)) for c in COMPONENTS}
    for sig in SIGNALS:
        name, comp, var, _f, required = sig
        has = var in names[comp]
        if required and not has:
            raise FloatdampInputError("--system", str(system.path),
                                      f"a {comp} FMU with the output {var}")
        if has:
            out.append(sig)
    return out


# --------------------------------------------------------------------------- run settings
def steps_for(stop_time: float, step: float) -> int:
    """Number of steps of ``step`` (s) to ``stop_time`` (s); the stop time must be a whole
    number of steps (FloatdampInputError otherwise)."""
    step = check_step(step)
    stop_time = check_range("--stop-time", stop_time, 0.0, 1.0e7, lo_open=True)
    n = round(stop_time / step)
    if n < 1 or abs(n * step - stop_time) > 1e-6 * step:
        raise FloatdampInputError("--stop-time", stop_time,
                                  f"a whole number of steps of {step:g} s")
    if round(step * 1e9) < 1 or abs(round(step * 1e9) - step * 1e9) > 1e-3:
        raise FloatdampInputError("--step", step, "a whole number of nanoseconds")
    return n


def check_step(step: float, field: str = "--step") -> float:
    """A communication step in (0, MAX_STEP] s (module docstring: the coupling's error)."""
    try:
        return check_range(field, step, 0.0, MAX_STEP, lo_open=True)
    except FloatdampInputError:
        raise FloatdampInputError(
            field, step, f"(0, {MAX_STEP:g}] s (thrust and hub velocity are held over a "
            "step: coarser steps change the pitch and thrust std by more than 2 %)") from None


def check_transient(transient: float, stop_time: float) -> float:
    return check_range("--transient", transient, 0.0, stop_time, hi_open=True)


# --------------------------------------------------------------------------- results
@dataclass
class Result:
    time: np.ndarray                 # (n,) s, after each step
    series: dict                     # signal -> (n,) in the reported unit
    engine: str
    wall_time: float                 # s, stepping only (after loading)

    def statistics(self, transient: float) -> dict:
        """signal -> {mean, std, min, max} over the samples with t >= transient."""
        keep = self.time >= transient - 1e-9
        if not keep.any():
            raise FloatdampInputError("--transient", transient, "less than the stop time")
        out = {}
        for name, y in self.series.items():
            y = y[keep]
            out[name] = {"mean": float(np.mean(y)), "std": float(np.std(y)),
                         "min": float(np.min(y)), "max": float(np.max(y))}
        return out

    def write_csv(self, path) -> None:
        """Columns :data:`CSV_COLUMNS` (``time_s`` and every signal in its reported unit,
        pitch in deg), full double precision; written atomically."""
        from floatdamp.harness.files import atomic_path

        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        names = list(self.series)
        with atomic_path(path) as tmp, open(tmp, "w", newline="") as f:
            w = csv.writer(f)
            w.writerow([CSV_COLUMNS["time"]] + [CSV_COLUMNS[n] for n in names])
            cols = [self.time] + [self.series[n] for n in names]
            for row in zip(*cols):
                w.writerow([repr(float(v)) for v in row])


def read_csv(path) -> tuple[np.ndarray, dict]:
    """(time, {signal: values}) of a CSV written by :meth:`Result.write_csv` (signal names
    without the unit; files of older versions, with bare column names, read the same)."""
    signal_of = {col: name for name, col in CSV_COLUMNS.items()}
    with open(path, newline="") as f:
        head = next(csv.reader(f))
        data = np.loadtxt(f, delimiter=",", ndmin=2)  # numpy's C parser: 1.6x csv's
    return data[:, 0], {signal_of.get(n, n): data[:, i + 1] for i, n in enumerate(head[1:])}


def run(system_path, stop_time: float, step: float, engine: str = "libcosim",
        progress=None) -> Result:
    """Run a system file to ``stop_time`` with communication step ``step`` (s), the engine
    in a child process (module docstring). ``progress(simulated_s, stop_time_s, wall_s)``
    is called as the run goes. FloatdampInputError for bad input (checked here, before the
    child starts), RuntimeError with the engine's message for any failure of the run."""
    if engine not in ENGINES:
        raise FloatdampInputError("--engine", engine, "one of " + ", ".join(ENGINES))
    n = steps_for(stop_time, step)
    system = load_system(system_path)
    try:
        signals_of(system)
    finally:
        system.close()
    return _run_child(Path(system_path).resolve(), stop_time, step, n, engine, progress)


def _run_child(path: Path, stop_time: float, step: float, n: int, engine: str,
               progress) -> Result:
    from floatdamp.harness.procs import child_kwargs

    _sweep_stale()
    with tempfile.TemporaryDirectory(prefix=_tmp_prefix()) as tmp:
        out = Path(tmp) / "result.npz"
        env = dict(os.environ, TMPDIR=tmp)
        if engine == "libcosim":
            env = _pinned_pool_env(env)
        kw = child_kwargs(env)
        with open(Path(tmp) / "stderr.txt", "w+") as err:
            proc = subprocess.Popen(
                [sys.executable, "-m", "floatdamp.harness.system.cosim", str(path), repr(stop_time),
                 repr(step), engine, str(out)], stdout=subprocess.PIPE, stderr=err,
                stdin=subprocess.DEVNULL, text=True, **kw)
            try:
                for line in proc.stdout:
                    parts = line.split()
                    if progress is not None and len(parts) == 4 and parts[0] == "progress":
                        k, _n, wall = int(parts[1]), int(parts[2]), float(parts[3])
                        progress(k * step, stop_time, wall)
                rc = proc.wait()
            finally:
                if proc.poll() is None:  # interrupted here: the child goes too
                    proc.kill()
                    proc.wait()
                proc.stdout.close()
            err.seek(0)
            message = _engine_message(err.read())
        if rc != 0 or not out.exists():
            how = (f"ended by {signal.Signals(-rc).name}" if rc < 0 else f"status {rc}")
            raise RuntimeError(f"the {engine} run of {path.name} failed ({how}): {message}")
        with np.load(out) as z:
            names = [str(x) for x in z["names"]]
            return Result(z["time"], {nm: z["data"][:, j] for j, nm in enumerate(names)},
                          engine, float(z["wall"]))


_AFFINITY_SHIM = DATA / "affinity_nprocs.c"


def _pinned_pool_env(env: dict) -> dict:
    """``env`` for the libcosim child: when this process may run on fewer CPUs than are
    online (pinned, e.g. ``taskset -c 0``), with ``get_nprocs()`` made to count the allowed
    ones (``data/affinity_nprocs.c``, compiled once into the kernels' cache and preloaded),
    so that libcosim sizes its thread pool to the CPUs it has. Unchanged otherwise, or
    without gcc."""
    from floatdamp.engine.kernels import KernelBuildError, compiled_library

    allowed = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else None
    if allowed is None or allowed >= (os.cpu_count() or 1):
        return env
    try:
        lib = compiled_library("floatdamp_affinity_nprocs", _AFFINITY_SHIM,
                               what="the CPU count shim")
    except KernelBuildError:
        return env
    preload = " ".join(x for x in (str(lib), env.get("LD_PRELOAD", "")) if x)
    return dict(env, LD_PRELOAD=preload)


_TMP_PREFIX = "floatdamp_cosim_"


def _tmp_prefix() -> str:
    """Temporary folders carry the pid of their process (:func:`_sweep_stale`)."""
    return f"{_TMP_PREFIX}{os.getpid()}_"


def _sweep_stale() -> None:
    """Remove the temporary folders of cosim processes that no longer exist (killed with
    SIGKILL, they could not remove their own; each folder is named after its pid)."""
    import re
    import shutil

    pattern = re.compile(re.escape(_TMP_PREFIX) + r"(\d+)_")
    for entry in Path(tempfile.gettempdir()).glob(_TMP_PREFIX + "*"):
        m = pattern.match(entry.name)
        if not m or not entry.is_dir():
            continue
        try:
            os.kill(int(m.group(1)), 0)
            continue  # alive (or a pid in use again): not ours to touch
        except ProcessLookupError:
            shutil.rmtree(entry, ignore_errors=True)
        except (PermissionError, OverflowError):
            continue


#: Line prefix of the engine child's own error report on stderr.
_ERROR_TAG = "floatdamp-engine-error: "


def _engine_message(stderr: str) -> str:
    """The one line that says why an engine child failed: its own report, else the C++
    exception libcosim terminated with, else libcosim's last error log, else the last line."""
    lines = [ln.strip() for ln in stderr.splitlines() if ln.strip()]
    for tag in (_ERROR_TAG, "what():"):
        hits = [ln.split(tag, 1)[1].strip() for ln in lines if tag in ln]
        if hits:
            return " ".join(hits[-1].split())[:400]
    errors = [ln for ln in lines if "[error]" in ln]
    if errors:
        return " ".join(errors[-1].split("]")[-1].split())[:400]
    return " ".join(lines[-1].split())[:400] if lines else "no message"


def _child_main(argv) -> int:
    """The engine child: ``SYSTEM STOP STEP ENGINE OUT.npz``; progress lines on stdout."""
    from floatdamp.harness.procs import watch_parent

    watch_parent()
    path, stop_time, step, engine, out = argv
    stop_time, step = float(stop_time), float(step)
    n = steps_for(stop_time, step)

    def progress(k, wall):
        print(f"progress {k} {n} {wall:.3f}", flush=True)

    try:
        system = load_system(path)
        try:
            sigs = signals_of(system)
            run_engine = _run_libcosim if engine == "libcosim" else _run_fmpy
            result = run_engine(system, sigs, n, step, progress)
        finally:
            system.close()
    except Exception as exc:  # noqa: BLE001 - reported to the parent as one line
        msg = " ".join(str(exc).split()) or type(exc).__name__
        print(_ERROR_TAG + msg, file=sys.stderr, flush=True)
        return 1
    names = list(result.series)
    data = np.column_stack([result.series[nm] for nm in names])
    tmp = out + ".part"
    with open(tmp, "wb") as fh:
        np.savez(fh, time=result.time, names=np.array(names), data=data,
                 wall=np.array(result.wall_time))
    os.replace(tmp, out)
    return 0


def _chunks(n: int):
    """Step counts of the progress chunks of an n-step run (about 1 % each)."""
    size = max(1, -(-n // 100))
    done = 0
    while done < n:
        k = min(size, n - done)
        done += k
        yield k, done


# --------------------------------------------------------------------------- libcosim
def _osp_copy(system: System, step: float, folder: Path) -> Path:
    """The OSP file with ``BaseStepSize`` = step and absolute FMU sources, in ``folder``."""
    tree = ET.parse(system.path)
    root = tree.getroot()
    q = lambda t: f"{{{OSP_NS}}}{t}"  # noqa: E731
    base = root.find(q("BaseStepSize"))
    if base is None:
        base = ET.Element(q("BaseStepSize"))
        children = list(root)
        pos = next(i for i, c in enumerate(children) if c.tag not in (q("StartTime"),
                                                                       q("EndTime")))
        root.insert(pos, base)
    base.text = repr(float(step))
    for sim in root.iter(q("Simulator")):
        sim.set("source", system.components[sim.get("name")].fmu.as_uri())
    ET.register_namespace("", OSP_NS)
    out = folder / "OspSystemStructure.xml"
    tree.write(out, encoding="UTF-8", xml_declaration=True)
    return out


@contextlib.contextmanager
def _heap_frozen():
    """The objects alive before the stepping left out of the garbage collector's passes
    while it runs: the modules loaded by then (numpy, scipy, fmpy, lxml) are most of the
    heap, and a full pass over them took about 50 ms of the stepping, a few times an hour."""
    gc.freeze()
    try:
        yield
    finally:
        gc.unfreeze()


_RECORDER = DATA / "cosim_recorder.c"


def _recorder():
    """``fd_cosim_record`` of ``data/cosim_recorder.c`` (compiled once into the kernels'
    cache), its signature declared."""
    import ctypes as ct

    from floatdamp.engine.kernels import compiled_library

    lib = ct.CDLL(str(compiled_library("floatdamp_cosim_recorder", _RECORDER,
                                       what="the libcosim engine's stepping loop")))
    fn = lib.fd_cosim_record
    ints = np.ctypeslib.ndpointer(dtype=np.int32, flags="C_CONTIGUOUS")
    fn.restype = ct.c_long
    fn.argtypes = [ct.c_void_p, ct.c_void_p, ct.c_void_p, ct.c_void_p, ct.c_int, ints, ints,
                   np.ctypeslib.ndpointer(dtype=np.uint32, flags="C_CONTIGUOUS"), ct.c_int,
                   ct.c_long, ct.c_void_p]
    return fn


def _run_libcosim(system: System, sigs, n: int, step: float, progress=None) -> Result:
    import ctypes as ct

    from libcosimpy.CosimEnums import CosimExecutionState
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy._internal import get_last_error_message, libcosimc

    # libcosim warns for every name of the shared parameter set that a component does not
    # have (floatdamp.harness.system.ssp explains the binding); errors are still reported.
    log_output_level(CosimLogLevel.ERROR)
    record = _recorder()
    h_ns = int(round(step * 1e9))
    with tempfile.TemporaryDirectory(prefix="floatdamp_osp_") as tmp:
        try:
            if system.kind == "ssp":
                ex = CosimExecution.from_ssp_file(str(system.path), step_size=h_ns)
            else:
                ex = CosimExecution.from_osp_config_file(str(_osp_copy(system, step, Path(tmp))))
        except AssertionError as exc:
            raise RuntimeError(f"libcosim could not load {system.path}: {exc} "
                               f"{get_last_error_message()}") from None
        index = {c: ex.slave_index_from_instance_name(c) for c in COMPONENTS}
        refs = {c: {v.name.decode(): v.reference for v in ex.slave_variables(index[c])}
                for c in COMPONENTS}
        # one last-value observer, read after every step by data/cosim_recorder.c, each
        # component's signals in one call
        observer = CosimObserver.create_last_value()
        ex.add_observer(observer)
        columns = sorted(sigs, key=lambda s: COMPONENTS.index(s[1]))  # grouped by component
        groups = list(dict.fromkeys(s[1] for s in columns))
        slaves = np.array([index[c] for c in groups], np.int32)
        counts = np.array([[s[1] for s in columns].count(c) for c in groups], np.int32)
        var_refs = np.array([refs[comp][var] for _n, comp, var, _f, _r in columns], np.uint32)
        data = np.empty((n, len(columns)))
        lib = libcosimc()
        step_fn = ct.cast(lib.cosim_execution_step, ct.c_void_p)
        get_fn = ct.cast(lib.cosim_observer_slave_get_real, ct.c_void_p)
        ex_ptr = getattr(ex, "_CosimExecution__ptr", None)  # where libcosimpy 0.0.6 keeps it
        if ex_ptr is None:
            raise RuntimeError("this libcosimpy keeps its execution elsewhere than 0.0.6 does: "
                               "install libcosimpy 0.0.6")
        ex_ptr = ct.cast(ex_ptr, ct.c_void_p)
        obs_ptr = ct.cast(observer.ptr(), ct.c_void_p)
        t0 = _time.perf_counter()
        with _heap_frozen():
            for k, done in _chunks(n):  # the same n steps, in pieces so that progress is seen
                start = done - k
                got = record(ex_ptr, obs_ptr, step_fn, get_fn, len(groups), slaves, counts,
                             var_refs, len(columns), k, data[start:].ctypes.data)
                failed = CosimExecutionState(ex.status().state) == CosimExecutionState.ERROR
                if got != k or failed:
                    what = (f"step {start + got + 1} failed" if 0 <= got < k else
                            f"reports an error after step {done}" if got == k else
                            f"signals could not be read after step {start - got}")
                    raise RuntimeError(f"libcosim {what}: {get_last_error_message()}")
                if progress is not None:
                    progress(done, _time.perf_counter() - t0)
        wall = _time.perf_counter() - t0
        end_ns = ex.status().current_time
        del observer, ex
    if end_ns != n * h_ns:
        raise RuntimeError(f"libcosim ended at {end_ns} ns after {n} steps of {h_ns} ns")
    column = {s[0]: j for j, s in enumerate(columns)}
    series = {name: data[:, column[name]] * factor for name, _c, _v, factor, _r in sigs}
    time_ns = np.arange(1, n + 1, dtype=np.int64) * h_ns  # libcosim's time: steps x step
    return Result(time_ns / 1e9, series, "libcosim", wall)


# --------------------------------------------------------------------------- fmpy
class _Slave:
    """One FMU in the fmpy master loop, with libcosim's set/get caches."""

    def __init__(self, name: str, comp: Component, tmp: Path):
        from fmpy import extract, read_model_description
        from fmpy.fmi2 import FMU2Slave

        self.name = name
        self.md = read_model_description(str(comp.fmu), validate=False)
        self.vars = {v.name: v for v in self.md.modelVariables}
        folder = extract(str(comp.fmu), unzipdir=str(tmp / name))
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=folder,
                             modelIdentifier=self.md.coSimulation.modelIdentifier,
                             instanceName=name)
        self.values = comp.values
        self.messages = []         # the FMU's log messages of status warning and worse
        self.callbacks = self._callbacks()
        self.pending = {}          # input vr -> value, set before the next call
        self.outputs = {}          # vr -> last value read
        self.exposed = set()       # vrs read after every call

    def _callbacks(self):
        from floatdamp.harness.evaluation.fmu_runner import _callbacks, register_logger

        register_logger(self.name, self)
        return _callbacks()

    def log_message(self, status: int, text: str) -> None:
        if status >= 1:
            self.messages.append(text)

    def call(self, what: str, fn, *args, **kwargs):
        """An FMI call; RuntimeError with the FMU's last messages if it fails."""
        from fmpy.fmi1 import FMICallException

        try:
            status = fn(*args, **kwargs)
        except FMICallException as exc:
            raise RuntimeError(f"{self.name}: {what} failed ({exc}): "
                               + " | ".join(self.messages[-3:])) from None
        if status not in (0, 1, None):  # fmi2Warning goes on, as in libcosim
            raise RuntimeError(f"{self.name}: {what} returned status {status}: "
                               + " | ".join(self.messages[-3:]))
        return status

    def vr(self, name: str) -> int:
        return self.vars[name].valueReference

    def set_start_values(self):
        for name, (kind, value) in self.values.items():
            vr = [self.vr(name)]
            if kind == "Real":
                self.call(f"setting {name}", self.fmu.setReal, vr, [float(value)])
            elif kind == "Integer":
                self.call(f"setting {name}", self.fmu.setInteger, vr, [int(value)])
            else:
                self.call(f"setting {name}", self.fmu.setBoolean, vr, [bool(value)])

    def apply_inputs(self):
        if self.pending:
            vrs = list(self.pending)
            self.fmu.setReal(vrs, [self.pending[v] for v in vrs])
            self.pending = {}

    def read(self):
        vrs = sorted(self.exposed)
        if vrs:
            self.outputs.update(zip(vrs, self.fmu.getReal(vrs)))


def _run_fmpy(system: System, sigs, n: int, step: float, progress=None) -> Result:
    with tempfile.TemporaryDirectory(prefix="floatdamp_fmpy_") as tmp:
        slaves = {c: _Slave(c, system.components[c], Path(tmp)) for c in COMPONENTS}
        links = []
        for a, out, b, inp in system.connections:
            sa, sb = slaves[a], slaves[b]
            sa.exposed.add(sa.vr(out))
            links.append((sa, sa.vr(out), sb, sb.vr(inp)))
        observed = []
        for name, comp, var, factor, _r in sigs:
            s = slaves[comp]
            s.exposed.add(s.vr(var))
            observed.append((name, s, s.vr(var), factor))

        def transfer():
            for sa, vo, sb, vi in links:
                sb.pending[vi] = sa.outputs[vo]

        try:
            for s in slaves.values():
                s.fmu.instantiate(visible=False, callbacks=s.callbacks, loggingOn=False)
            for s in slaves.values():
                s.set_start_values()
            for s in slaves.values():
                s.call("setupExperiment", s.fmu.setupExperiment, startTime=0.0)
                s.call("enterInitializationMode", s.fmu.enterInitializationMode)
                s.read()
            for _ in range(len(slaves)):
                for s in slaves.values():
                    s.apply_inputs()
                    s.read()
                transfer()
            for s in slaves.values():
                s.apply_inputs()
                s.call("exitInitializationMode", s.fmu.exitInitializationMode)
                s.read()
            transfer()
            h_ns = int(round(step * 1e9))
            data = np.empty((n, len(observed)))
            t0 = _time.perf_counter()
            report = {done for _k, done in _chunks(n)}
            with _heap_frozen():
                for k in range(n):
                    if progress is not None and k in report:
                        progress(k, _time.perf_counter() - t0)
                    t = (k * h_ns) / 1e9
                    h = ((k + 1) * h_ns) / 1e9 - t  # libcosim: end point minus start point
                    for s in slaves.values():
                        s.apply_inputs()
                        s.call(f"doStep at t = {t:g} s", s.fmu.doStep,
                               currentCommunicationPoint=t, communicationStepSize=h)
                        s.read()
                    transfer()
                    for j, (_name, s, vr, factor) in enumerate(observed):
                        data[k, j] = s.outputs[vr] * factor
            wall = _time.perf_counter() - t0
            if progress is not None:
                progress(n, wall)
            for s in slaves.values():
                s.fmu.terminate()
        finally:
            for s in slaves.values():
                try:
                    s.fmu.freeInstance()
                except Exception:  # noqa: BLE001 - best effort after a failure
                    pass
    time = np.arange(1, n + 1, dtype=np.int64) * int(round(step * 1e9)) / 1e9
    return Result(time, {name: data[:, j] for j, (name, *_r) in enumerate(observed)},
                  "fmpy", wall)


__all__ = ["SIGNALS", "UNITS", "CSV_COLUMNS", "DEFAULT_TRANSIENT", "ENGINES", "MAX_STEP",
           "System", "Result", "load_system", "run", "read_csv", "steps_for", "check_step",
           "check_transient", "signals_of"]


if __name__ == "__main__":
    sys.exit(_child_main(sys.argv[1:]))
