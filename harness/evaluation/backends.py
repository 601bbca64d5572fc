"""Objective backends: the protocol's free-decay RMS, by FMU co-simulation or in closed form.

* ``exact``: the RMS from the generated linear model in closed form
  (:mod:`floatdamp.dynamics.exact`), no time stepping, accurate over the whole accepted range
  of the damper values;
* ``fmu``: every evaluation runs the Python FMU through fmpy (250 s, 0.01 s steps, linear
  model), one cached instance per FMU and process, reset between runs;
* ``native``: as ``fmu``, with the native C FMUs (``<build dir>/native``);
* ``core``: the physics core's time simulation, stepped by the same C engine in this
  process (:mod:`floatdamp.harness.evaluation.engine`), with no build folder.

They agree to 1e-6 relative on the same parameters (a test checks it). RMS values are SI
(m for heave, rad for pitch).

FMU folders. A folder holds the FMUs of one floatdamp version and one hydrodynamic dataset
(the FMUs carry a build tag of both). A backend never overwrites FMUs it did not build
itself: missing FMUs are built (and the build says so); FMUs built by ``floatdamp build`` or
copied in by hand that do not match the version or the ``hydro`` data are refused with a
message naming the data they were built from. Each folder's ``floatdamp-build.json`` records
who built each FMU (``auto``), from which dataset, and its SHA-256.
"""
from __future__ import annotations

import hashlib
import json
import math
import sys
import threading
import zipfile
from functools import lru_cache
from pathlib import Path

import numpy as np

from floatdamp.dynamics.exact import FreeDecayRMS
from floatdamp.dynamics.protocol import DT, DURATION, Trajectory, decay_initial_offsets, decay_rms
from floatdamp.engine.variables import MODEL_NAMES, model_name
from floatdamp.errors import FloatdampInputError, check_choice

BACKENDS = ("exact", "core", "fmu", "native")
#: Backend of every command when none is given: the closed form (no FMU build needed).
DEFAULT_BACKEND = "exact"
DEFAULT_BUILD = Path("build")
MANIFEST = "floatdamp-build.json"
#: Relative agreement required between a co-simulation backend and the exact RMS.
AGREEMENT = 1e-6


def hydro_label(hydro) -> str | None:
    """How a hydro argument is recorded: its path, or None for the shipped dataset."""
    if hydro is None:
        return None
    if isinstance(hydro, (str, Path)):
        return str(Path(hydro).resolve())
    return f"<{type(hydro).__name__}>"


class ExactBackend:
    """Closed-form RMS. ``options``: further model arguments (see FreeDecayRMS)."""

    name = "exact"

    def __init__(self, hydro=None, options: dict | None = None):
        self.hydro = hydro
        self.options = dict(options or {})
        self._cache = {}

    def objective(self, config, test, mass_ratio, omega):
        """A callable ``params -> rms`` for one cell (cached)."""
        key = (config, test, mass_ratio, omega)
        if key not in self._cache:
            self._cache[key] = FreeDecayRMS(config, test, mass_ratio=mass_ratio, omega=omega,
                                            hydro=self.hydro, **self.options)
        return self._cache[key]

    def rms(self, config, test, mass_ratio, omega, params=None) -> float:
        return self.objective(config, test, mass_ratio, omega)(params or {})

    def trajectory(self, config, test, mass_ratio, omega, params=None, dt=DT):
        """The decay whose sum of squares the closed form is (its exact linear step)."""
        from floatdamp.dynamics.exact import linear_decay

        model = self.objective(config, test, mass_ratio, omega).model(params or {})
        return linear_decay(model, test, DURATION, dt)

    def damper_signals(self, config, test, mass_ratio, omega, params=None) -> dict:
        """The decay's strokes and damper forces: the closed form has no time history, so
        the engine's exact (matrix-exponential) linear step gives them."""
        return CoreBackend(self.hydro, self.options).damper_signals(config, test, mass_ratio,
                                                                    omega, params)


class FMUBackend:
    """Evaluate through the Python FMUs in ``build_dir`` (built by ``floatdamp build``);
    ``hydro`` is the dataset they must carry (default: the shipped one)."""

    name = "fmu"
    native = False

    def __init__(self, build_dir=DEFAULT_BUILD, hydro=None, options=None):
        self.build_dir = Path(build_dir)
        self.hydro = hydro
        self.options = dict(options or {})

    def fmu_path(self, config) -> Path:
        return self.build_dir / f"{model_name(config)}.fmu"

    def runner(self, config):
        # one instance per thread: an FMU instance steps one run at a time (threaded Dask
        # workers run several cells in one process)
        return _runner(str(self.fmu_path(config).resolve()), threading.get_ident())

    def objective(self, config, test, mass_ratio, omega):
        return lambda params=None: self.rms(config, test, mass_ratio, omega, params)

    def rms(self, config, test, mass_ratio, omega, params=None) -> float:
        from floatdamp.harness.evaluation.fmu_runner import rms

        out = self._decay_outputs(config, test, mass_ratio, omega, params, (test,))
        return rms(out[:, 0])

    def _decay_outputs(self, config, test, mass_ratio, omega, params, names):
        """(N, len(names)) outputs after each step of the protocol's decay."""
        start = decay_start(config, test, mass_ratio, omega, self.options, params)
        return self.runner(config).run(start, int(round(DURATION / DT)), DT, outputs=names)

    def damper_signals(self, config, test, mass_ratio, omega, params=None) -> dict:
        """``strokes`` and ``damper_forces`` (N, 3) of columns 2, 3, 4 over the decay (m, N),
        the FMU's own outputs after each step."""
        names = [f"{kind}_{i}" for kind in ("stroke", "damper_force") for i in (2, 3, 4)]
        out = self._decay_outputs(config, test, mass_ratio, omega, params, names)
        return {"strokes": out[:, :3], "damper_forces": out[:, 3:]}

    def velocity_rms(self, config, test, mass_ratio, omega, params=None):
        """(3,) RMS of the surge, heave and pitch velocities over the decay (m/s, rad/s)."""
        import numpy as np

        out = self._decay_outputs(config, test, mass_ratio, omega, params,
                                  ["surge_velocity", "heave_velocity", "pitch_velocity"])
        return np.sqrt(np.mean(out ** 2, axis=0))


class NativeBackend(FMUBackend):
    """As :class:`FMUBackend`, with the native C FMUs in ``build_dir`` itself."""

    name = "native"
    native = True


@lru_cache(maxsize=None)
def _runner(path: str, thread: int):
    from floatdamp.harness.evaluation.fmu_runner import FMURunner

    return FMURunner(path, instance_name=Path(path).stem)


def native_dir(build_dir) -> Path:
    """Where the native FMUs of a build folder are: ``build_dir/native`` (as ``floatdamp
    build --native --out build_dir`` writes them), or ``build_dir`` itself when it holds
    native FMUs already."""
    d = Path(build_dir)
    if not (d / "native").is_dir() and any(_tag_of(d / f"{n}.fmu", True) for n in
                                           MODEL_NAMES.values()):
        return d
    return d / "native"


def make_backend(name: str, build_dir=None, hydro=None, options=None):
    """A backend by name; ``build_dir`` is the FMU folder (``build/`` by default; the native
    FMUs are in its ``native`` subfolder)."""
    check_choice("backend", name, BACKENDS)
    if name == "exact":
        return ExactBackend(hydro, options)
    if name == "core":
        return CoreBackend(hydro, options)
    if name == "fmu":
        return FMUBackend(build_dir or DEFAULT_BUILD, hydro, options)
    return NativeBackend(native_dir(build_dir or DEFAULT_BUILD), hydro, options)


def _mooring_code(mooring) -> int:
    from floatdamp.dynamics.model import MOORING_MODELS

    if isinstance(mooring, bool):
        mooring = "linear" if mooring else "none"
    return MOORING_MODELS.index(mooring)


def _radiation_code(radiation) -> int:
    from floatdamp.dynamics.model import RADIATION_MODELS

    return RADIATION_MODELS.index(radiation)


#: the model options the platform FMUs take as parameters: option -> (parameter, its value)
FMU_OPTIONS = {"radiation": ("radiation_model", _radiation_code),
               "drag": ("viscous_drag", bool),
               "mooring": ("mooring_model", _mooring_code),
               "ballast_compensation": ("ballast_compensation", bool)}


def fmu_parameters(options: dict, config: str) -> dict:
    """FMU parameter values of the model options (:data:`FMU_OPTIONS`; others are not FMU
    parameters); ballast compensation only where there are dampers, and only when on."""
    out = {FMU_OPTIONS[k][0]: FMU_OPTIONS[k][1](v) for k, v in options.items()
           if k in FMU_OPTIONS}
    if config == "baseline" or not out.get("ballast_compensation"):
        out.pop("ballast_compensation", None)
    return out


def decay_start(config, test, mass_ratio, omega, options, params) -> dict:
    """The start values of an FMU for the protocol's decay: the test's offset, the
    coefficients' frequency, the mass ratio (with dampers), the model options and the
    damper values."""
    start = dict(decay_initial_offsets(test), hydro_omega=omega)
    if config != "baseline":
        start["mass_ratio"] = mass_ratio
    start.update(fmu_parameters(options, config))
    start.update(params or {})
    return start


class CoreBackend:
    """The physics core's time simulation (the linear exact or the nonlinear DOPRI5 path,
    as the model needs; the reference for models without a closed form: drag, MoorDyn),
    stepped by the one time-domain engine in C (:mod:`floatdamp.harness.evaluation.engine`:
    the native Semisub's compiled model, in this process). A model the engine cannot step
    (no C compiler, options or values its FMU does not take) is refused with one line."""

    name = "core"

    def __init__(self, hydro=None, options: dict | None = None):
        self.hydro = hydro
        self.options = dict(options or {})
        self._engines = {}

    def objective(self, config, test, mass_ratio, omega):
        return lambda params=None: self.rms(config, test, mass_ratio, omega, params)

    def model(self, config, mass_ratio, omega, params=None):
        from floatdamp.dynamics.model import SemisubModel

        return SemisubModel(config, mass_ratio=mass_ratio if config != "baseline" else None,
                            omega=omega, hydro=self.hydro, params=params, **self.options)

    def engine(self, config):
        """The C engine of ``config`` (FloatdampInputError when it cannot run here)."""
        from floatdamp.harness.evaluation import engine

        engine.check_runnable(self.options, FMU_OPTIONS)
        if config not in self._engines:
            self._engines[config] = engine.Engine(config, self.hydro,
                                                  expected_tag(True, self.hydro, config))
        return self._engines[config]

    def _engine_decay(self, config, test, mass_ratio, omega, params, outputs=(), dt=DT):
        """The decay through the engine: ``(model, outputs, full states)``."""
        from floatdamp.harness.evaluation.engine import EngineRefusal, full_state
        from floatdamp.harness.evaluation.fmu_runner import FMURunError

        model = self.model(config, mass_ratio, omega, params)  # validates the values
        eng = self.engine(config)
        start = decay_start(config, test, model.mass_ratio, omega, self.options, model.damper)
        try:
            Y, S = eng.run(start, int(round(DURATION / dt)), dt, outputs)
        except FMURunError as exc:
            if "is not allowed" not in str(exc):
                raise
            # a value the core's model accepts beyond the FMU's range (e.g. an inerter of
            # 1e-300 kg, the massless-node limit, which the exact backend takes)
            raise EngineRefusal(str(exc)) from None
        return model, Y, full_state(model, S)

    def trajectory(self, config, test, mass_ratio, omega, params=None, dt=DT):
        """The protocol's decay (``dt``: its sample step, the protocol's by default)."""
        model, _, y = self._engine_decay(config, test, mass_ratio, omega, params, (), dt)
        return Trajectory(dt * np.arange(1, len(y) + 1), y, tuple(model.coordinate_names))

    def rms(self, config, test, mass_ratio, omega, params=None) -> float:
        self.last_trajectory = self.trajectory(config, test, mass_ratio, omega, params)
        return decay_rms(self.last_trajectory, test)

    def velocity_rms(self, config, test, mass_ratio, omega, params=None):
        """(3,) RMS of the surge, heave and pitch velocities over the decay (m/s, rad/s)."""
        traj = self.trajectory(config, test, mass_ratio, omega, params)
        n = len(traj.names)
        return np.sqrt(np.mean(traj.y[:, n:n + 3] ** 2, axis=0))

    def damper_signals(self, config, test, mass_ratio, omega, params=None) -> dict:
        """``strokes`` (N, 3) and ``damper_forces`` of columns 2, 3, 4 over the decay (m, N):
        the engine's outputs after each step."""
        names = [f"{kind}_{i}" for kind in ("stroke", "damper_force") for i in (2, 3, 4)]
        _, out, y = self._engine_decay(config, test, mass_ratio, omega, params,
                                       names if config != "baseline" else ())
        if config == "baseline":  # no damper: none moves, none pulls
            return {"strokes": np.zeros((len(y), 3)), "damper_forces": np.zeros((len(y), 3))}
        return {"strokes": out[:, :3], "damper_forces": out[:, 3:]}


def decay_columns(traj, dampers: bool) -> dict:
    """A decay's time series by column name, each naming its unit: SI, pitch in degrees
    (the user-facing edge), and the strokes of columns 2-4 with dampers."""
    import numpy as np

    cols = {"time_s": traj.t, "surge_m": traj.surge, "heave_m": traj.heave,
            "pitch_deg": np.degrees(traj.pitch)}
    if dampers:
        s = traj.strokes()
        cols.update({f"stroke_{i}_m": s[:, j] for j, i in enumerate((2, 3, 4))})
    return cols


# ---------------------------------------------------------------- build tags and manifest
def _tag_of(path: Path, native: bool) -> str | None:
    """The build tag inside an FMU (None when it is not a floatdamp FMU of that kind)."""
    try:
        with zipfile.ZipFile(path) as z:
            if native:
                return z.read("documentation/floatdamp_tag.txt").decode().strip()
            module = z.read("resources/slavemodule.txt").decode().strip()
    except (OSError, KeyError, zipfile.BadZipFile):
        return None
    return module.rsplit("_", 1)[-1]


def expected_tag(native: bool, hydro=None, config: str = "baseline") -> str:
    """The tag of FMUs of ``config`` built now from ``hydro`` (None: the shipped dataset);
    a network file's FMUs also carry a hash of the file's network."""
    from floatdamp.mechanics.networks import tag_suffix

    if native:
        from floatdamp.harness.fmus.native import native_tag

        return native_tag(hydro) + tag_suffix(config)
    from floatdamp.harness.fmus.build import core_tag

    return core_tag(hydro) + tag_suffix(config)


def fmu_is_current(path: Path, native: bool, hydro=None, config: str = "baseline") -> bool:
    """True when the FMU at ``path`` was built from this floatdamp (core, FMU sources), the
    ``hydro`` data and ``config``'s network: a stale FMU would silently give other numbers."""
    return _tag_of(Path(path), native) == expected_tag(native, hydro, config)


def _sha256(path: Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def read_manifest(folder) -> dict:
    try:
        return json.loads((Path(folder) / MANIFEST).read_text()).get("fmus", {})
    except (OSError, ValueError, AttributeError):
        return {}


def record_build(folder, paths, *, auto: bool, hydro=None) -> None:
    """Record who built ``paths`` (``auto``: a backend, else ``floatdamp build``) and from
    which dataset, in the folder's manifest."""
    import floatdamp

    from floatdamp.harness import files

    folder = Path(folder)
    with files.folder_lock(folder):  # read-modify-write: one process at a time
        fmus = read_manifest(folder)
        for p in paths:
            p = Path(p)
            fmus[p.name] = {"auto": bool(auto), "hydro": hydro_label(hydro),
                            "floatdamp": floatdamp.__version__, "sha256": _sha256(p)}
        files.write_text(folder / MANIFEST,
                         json.dumps({"fmus": fmus}, indent=2, sort_keys=True) + "\n")


def _origin(entry: dict | None) -> str:
    if entry is None:
        return f"elsewhere (no record in {MANIFEST})"
    who = "floatdamp build" if not entry.get("auto") else "an earlier run"
    data = entry.get("hydro") or "the shipped data"
    return f"by {who} with floatdamp {entry.get('floatdamp', '?')} from {data}"


def _build_out(folder: Path, native: bool) -> Path:
    """The ``floatdamp build --out`` that writes a backend's FMU folder."""
    return folder.parent if native and folder.name == "native" else folder


def check_build_dir(folder, field: str = "build_dir") -> Path:
    """A usable FMU folder: absent (it will be created) or a directory."""
    folder = Path(folder)
    if folder.exists() and not folder.is_dir():
        raise FloatdampInputError(field, str(folder), "a folder for the FMUs (it is a file)")
    return folder


def ensure_fmus(backend, configs=None, progress=None) -> list[Path]:
    """Build the FMUs a backend needs when they are missing; returns the paths built.

    FMUs present but built from another floatdamp or other hydro data are rebuilt only when
    this module built them itself (``auto`` in the manifest, file unchanged since); any
    other mismatch raises FloatdampInputError (field ``build_dir``) saying what they were
    built from. ``progress``: a callable for the one-line notice (default: stderr).
    """
    if backend.name in ("exact", "core"):
        return []
    folder = check_build_dir(backend.build_dir)
    native, hydro = backend.native, backend.hydro
    configs = tuple(configs or MODEL_NAMES)
    manifest = read_manifest(folder)
    todo = []
    for config in configs:
        path = backend.fmu_path(config)
        if not path.exists():
            todo.append(config)
            continue
        if _tag_of(path, native) == expected_tag(native, hydro, config):
            continue
        entry = manifest.get(path.name)
        ours = entry is not None and entry.get("auto") and entry.get("sha256") == _sha256(path)
        if not ours:
            data = hydro_label(hydro) or "the shipped data"
            raise FloatdampInputError(
                "build_dir", str(folder),
                f"FMUs built from this floatdamp and {data}: {path.name} there was built "
                f"{_origin(entry)}; pass the --hydro it was built with, rebuild it with "
                f"`floatdamp build --out {_build_out(folder, native)}"
                f"{' --native' if native else ''}`, or use another --build-dir")
        todo.append(config)
    if not todo:
        return []
    say = progress or (lambda msg: print(msg, file=sys.stderr, flush=True))
    kind = "native" if native else "Python"
    say(f"floatdamp: building the {kind} FMUs {', '.join(model_name(c) for c in todo)} "
        f"into {folder} (first use; about {20 if native else 25} s each)")
    _runner.cache_clear()
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise FloatdampInputError("build_dir", str(folder),
                                  f"a folder that can be created ({exc.strerror})") from None
    if native:
        from floatdamp.harness.fmus.native import build_native_all

        paths = build_native_all(folder, configs=todo, hydro=hydro, progress=None)
    else:
        from floatdamp.harness.fmus.build import build_all

        paths = build_all(folder, configs=todo, hydro=hydro, progress=None)
    record_build(folder, paths, auto=True, hydro=hydro)
    return paths


def agrees_with_exact(backend, config, test, mass_ratio, omega, params, value,
                      hydro=None) -> tuple[bool, float]:
    """Whether a co-simulation RMS ``value`` matches the exact one to :data:`AGREEMENT`
    (the FMUs step the linear model with a matrix exponential, which loses accuracy for
    extremely stiff dampers); returns ``(agrees, exact_rms)``."""
    exact = ExactBackend(hydro).rms(config, test, mass_ratio, omega, params)
    return bool(math.isclose(value, exact, rel_tol=AGREEMENT)), exact
