"""pythonfmu source of the Semisub FMUs (FMI 2.0 co-simulation).

``floatdamp build`` writes one script per configuration from this file, with a unique module
name and a private, uniquely named package (the compiled engine and its binding), because all
Python FMUs in a process share one interpreter and one ``sys.modules``. It replaces the
``CORE_PACKAGE`` and ``STATE_TAG`` lines and appends the concrete class (``SemisubBaseline``,
``SemisubTMD``, ``SemisubTID``).

The model is the one time-domain engine, in C: the FMU's package carries the native FMU of
this network and hydro data, unpacked, and :mod:`floatdamp.engine.compiled` (the standard
library only); each instance hands every value, step and FMU state to one instance of its
binary (made at the first call, not when pythonfmu reads the variables at build time). The
variables are the binary's, read from its modelDescription. The Python and the native FMUs
thus give the same numbers and declare the same interface; the checks, refusals and their
messages are the binary's. The FMU imports nothing beyond the standard library and
pythonfmu.

Error handling: pythonfmu 0.7 turns any Python exception into ``fmi2Fatal`` and keeps
dangling pointers afterwards, and it returns ``fmi2OK`` from every call that does not raise
(``fmi2Discard`` from a ``do_step`` that returns False). So no method here lets an exception
escape: each message of the binary is logged at its status, and the FMU's guard library
(``fmu_src/native/pythonfmu_guard.c``, the FMU's binary in front of pythonfmu's) returns
``fmi2Error`` for every call during which the slave logged an error. The guard also
validates value references, types, FMU-state pointers, serialised states, the call sequence
and the communication points before Python sees them.
"""
import base64
import importlib
import json
from pathlib import Path
from xml.etree.ElementTree import Element, SubElement

from pythonfmu import (Boolean, DefaultExperiment, Fmi2Causality, Fmi2Initial, Fmi2Slave,
                       Fmi2Variability, Integer, Real)
from pythonfmu.enums import Fmi2Status

CORE_PACKAGE = "floatdamp"  # floatdamp build: replaced by the FMU's private package
STATE_TAG = "floatdamp-dev"  # floatdamp build: replaced by "<model>-<core tag>"

_core = importlib.import_module(CORE_PACKAGE)
compiled = importlib.import_module(CORE_PACKAGE + ".engine.compiled")
core_version = _core.__version__
_declared = []  # the carried engine's variables, as its modelDescription declares them


def _variables():
    if not _declared:
        _declared.extend(compiled.declared_variables(
            compiled.engine_folder(Path(_core.__file__).parent)))
    return _declared

_CAUSALITY = {"parameter": Fmi2Causality.parameter, "input": Fmi2Causality.input,
              "output": Fmi2Causality.output}
_VARIABILITY = {"fixed": Fmi2Variability.fixed, "tunable": Fmi2Variability.tunable,
                "continuous": Fmi2Variability.continuous}
_STATUS = {compiled.OK: Fmi2Status.ok, compiled.WARNING: Fmi2Status.warning,
           compiled.DISCARD: Fmi2Status.discard, compiled.ERROR: Fmi2Status.error,
           compiled.FATAL: Fmi2Status.error}


class _Attributed:
    """A pythonfmu variable whose type element gets extra attributes (unit, min, max)."""

    def __init__(self, name, extra=None, **kwargs):
        super().__init__(name, **kwargs)
        self.extra = {k: v for k, v in (extra or {}).items() if v not in (None, "")}

    def to_xml(self):
        node = super().to_xml()
        child = node[0]
        for key, value in self.extra.items():
            child.set(key, str(value))
        return node


class _Real(_Attributed, Real):
    pass


class _Integer(_Attributed, Integer):
    pass


def _safe_message(msg):
    # pythonfmu passes the message to the FMI logger as its printf format string
    return str(msg).replace("%", "%%")


class SemisubSlave(Fmi2Slave):
    """Common implementation; the concrete classes set ``config``."""

    config = None
    author = "floatdamp developers"
    license = "Apache-2.0"
    version = core_version
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=250.0, step_size=0.01)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.description = (f"OC4 DeepCwind semisubmersible + NREL 5 MW ({self.config}), "
                            "surge/heave/pitch about the CG, floatdamp " + core_version)
        self._engine = None
        self._xml = False
        self._names = {}  # value reference -> variable name
        self._starts = {}
        for var in _variables():
            self._register(var)

    def _register(self, var):
        kind = {"Boolean": bool, "Integer": int}.get(var["type"], float)
        start = kind(0) if var["start"] is None else var["start"]
        kwargs = dict(causality=_CAUSALITY[var["causality"]],
                      variability=_VARIABILITY[var["variability"]],
                      description=var["description"], getter=lambda v=start: v,
                      setter=lambda value: None)
        if var["causality"] == "output":
            kwargs["initial"] = Fmi2Initial.calculated
            del kwargs["setter"]
        if kind is bool:
            sv = Boolean(var["name"], **kwargs)
        elif kind is int:
            sv = _Integer(var["name"], var["extra"], **kwargs)
        else:
            sv = _Real(var["name"], var["extra"], **kwargs)
        self.register_variable(sv)
        self._names[sv.value_reference] = var["name"]
        self._starts[sv.value_reference] = start

    @property
    def engine(self):
        """This instance's engine: one instance of the carried native binary."""
        if self._engine is None:
            # this instance's resources: a host that frees the FMU and loads it again gets
            # a fresh folder, while the imported core copy keeps pointing at the first one
            folder = compiled.engine_folder(Path(self.resources) / CORE_PACKAGE)
            self._engine = compiled.CompiledInstance(folder, self.instance_name, self._relay)
            self._to_c = {vr: self._engine.vr[name] for vr, name in self._names.items()}
        return self._engine

    def _relay(self, status, text):
        self.log(_safe_message(text), _STATUS.get(status, Fmi2Status.error))

    def _error(self, msg):
        self.log(_safe_message(msg), Fmi2Status.error)

    def _call(self, what, fn, *args):
        try:
            return fn(*args)
        except Exception as exc:  # never let an exception reach pythonfmu (it turns fatal)
            self._error(f"{what} failed: {exc!r}")
            return compiled.ERROR

    # ---------------------------------------------------------------- values
    def _get(self, kind, fmi_type, vrs):
        if self._xml:  # pythonfmu reading the start values at build time
            return [kind(self._starts[vr]) for vr in vrs]
        try:
            engine = self.engine
            to_c = self._to_c
            status, values = engine.get(fmi_type, [to_c[vr] for vr in vrs])
            if status <= compiled.WARNING:
                return values if kind is float else [kind(v) for v in values]
        except KeyError as exc:
            self._error(f"no {kind.__name__} variable with value reference {exc.args[0]}")
        except Exception as exc:
            self._error(f"get failed: {exc!r}")
        return [kind(0)] * len(vrs)

    def _put(self, kind, fmi_type, vrs, values):
        try:
            engine = self.engine
            engine.set(fmi_type, [self._to_c[vr] for vr in vrs], [kind(v) for v in values])
        except KeyError as exc:
            self._error(f"no settable {fmi_type} variable with value reference {exc.args[0]}")
        except Exception as exc:
            self._error(f"set failed: {exc!r}")

    def get_real(self, vrs):
        return self._get(float, "Real", vrs)

    def get_integer(self, vrs):
        return self._get(int, "Integer", vrs)

    def get_boolean(self, vrs):
        return self._get(bool, "Boolean", vrs)

    def get_string(self, vrs):
        self._error(f"{self.modelName} has no String variables")
        return [""] * len(vrs)

    def set_real(self, vrs, values):
        self._put(float, "Real", vrs, values)

    def set_integer(self, vrs, values):
        self._put(int, "Integer", vrs, values)

    def set_boolean(self, vrs, values):
        self._put(int, "Boolean", vrs, values)

    def set_string(self, vrs, values):
        if len(vrs):
            self._error(f"{self.modelName} has no String variables")

    # ---------------------------------------------------------------- FMI calls
    def setup_experiment(self, start_time, stop_time=None, tolerance=None):
        self._call("setupExperiment", lambda: self.engine.setup_experiment(start_time))

    def enter_initialization_mode(self):
        self._call("enterInitializationMode", lambda: self.engine.enter_initialization())

    def exit_initialization_mode(self):
        self._call("exitInitializationMode", lambda: self.engine.exit_initialization())

    def do_step(self, current_time, step_size):
        try:
            return self.engine.do_step(current_time, step_size) <= compiled.WARNING
        except Exception as exc:  # never let an exception reach pythonfmu (it turns fatal)
            self._error(f"doStep failed: {exc!r}")
            return False

    def terminate(self):
        self._call("terminate", lambda: self.engine.terminate())

    # ---------------------------------------------------------------- FMU state
    def _get_fmu_state(self):
        blob = self._call("getFMUstate", lambda: self.engine.serialized_state())
        if not isinstance(blob, bytes):
            return {"invalid": "getFMUstate failed: the engine refused it"}
        return {"tag": STATE_TAG, "engine": base64.b64encode(blob).decode("ascii")}

    def _set_fmu_state(self, state):
        msg = None
        if not isinstance(state, dict) or state.get("tag") != STATE_TAG:
            why = state.get("invalid") if isinstance(state, dict) else None
            msg = why or f"not a state of {self.modelName} ({STATE_TAG})"
        elif not isinstance(state.get("engine"), str):
            msg = "the engine state is not text"
        else:
            try:
                blob = base64.b64decode(state["engine"], validate=True)
            except Exception as exc:
                msg = f"the engine state is not base64 ({exc!r})"
        if msg is not None:
            self._error(f"setFMUstate: the FMU state is not valid: {msg}; the instance is "
                        "unchanged")
            return
        self._call("setFMUstate", lambda: self.engine.restore(blob))  # the binary checks it

    @staticmethod
    def _fmu_state_to_bytes(state):
        try:
            return json.dumps(state, allow_nan=False).encode("utf-8")
        except Exception:
            return b""  # the guard refuses an empty serialisation

    @staticmethod
    def _fmu_state_from_bytes(data):
        try:
            return json.loads(data.decode("utf-8"))
        except Exception as exc:  # never raise here: pythonfmu would turn it fatal
            return {"invalid": f"the bytes are not a serialised state ({exc!r})"}

    # ---------------------------------------------------------------- model description
    def to_xml(self, model_options=dict()):
        self._xml = True
        try:
            root = super().to_xml(model_options)
        finally:
            self._xml = False
        units = sorted({v.extra["unit"] for v in self.vars.values()
                        if isinstance(v, _Real) and v.extra.get("unit")})
        defs = Element("UnitDefinitions")
        for u in units:
            SubElement(defs, "Unit", name=u)
        root.insert(1, defs)  # right after <CoSimulation>
        structure = root.find("ModelStructure")
        initial = SubElement(structure, "InitialUnknowns")
        for i, v in enumerate(self.vars.values()):
            if v.causality == Fmi2Causality.output:
                SubElement(initial, "Unknown", index=str(i + 1))
        return root
