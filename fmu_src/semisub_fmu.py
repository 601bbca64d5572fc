"""pythonfmu source of the Semisub FMUs (FMI 2.0 co-simulation).

``floatdamp build`` writes one script per configuration from this file, with a unique module
name and a private, uniquely named copy of the physics core, because all Python FMUs in a
process share one interpreter and one ``sys.modules``. It replaces the ``CORE_PACKAGE`` and
``STATE_TAG`` lines and appends the concrete class (``SemisubBaseline``, ``SemisubTMD``,
``SemisubTID``).

Error handling: pythonfmu 0.7 turns any Python exception into ``fmi2Fatal`` and keeps
dangling pointers afterwards, and it returns ``fmi2OK`` from every call that does not raise
(``fmi2Discard`` from a ``do_step`` that returns False). So no method here lets an exception
escape: a refusal is logged at ``fmi2Error`` level with a message naming the variable and its
range, and the FMU's guard library (``fmu_src/native/pythonfmu_guard.c``, the FMU's binary in
front of pythonfmu's) returns ``fmi2Error`` for every call during which the slave logged an
error. The guard also validates value references, types, FMU-state pointers, serialised
states, the call sequence and the communication points before Python sees them.

A refused value keeps the old one and blocks ``exitInitializationMode`` and ``doStep`` until a
valid value is set (as the native FMUs). Outputs keep their last valid values, never NaN: a
step or tunable change that would make an output non-finite is rolled back and refused. A
nonlinear communication step does at most :data:`MAX_EVALUATIONS` right-hand-side
evaluations and no step is longer than ``cosim.MAX_STEP`` (refused at once), so one
``doStep`` has bounded work. numpy's floating-point warnings go to the FMI logger (status
warning), never to the host's standard error.
"""
import importlib
import json
import math
from xml.etree.ElementTree import Element, SubElement

from pythonfmu import (Boolean, DefaultExperiment, Fmi2Causality, Fmi2Initial, Fmi2Slave,
                       Fmi2Variability, Integer, Real)
from pythonfmu.enums import Fmi2Status

CORE_PACKAGE = "floatdamp"  # floatdamp build: replaced by the FMU's private core copy
STATE_TAG = "floatdamp-dev"  # floatdamp build: replaced by "<model>-<core tag>"

cosim = importlib.import_module(CORE_PACKAGE + ".engine.cosim")
value_range = importlib.import_module(CORE_PACKAGE + ".engine.variables").value_range
# The core imports these on demand; import them now, while the FMU's resources are where
# this instance unpacked them: a host that frees the FMU and loads it again in the same
# process gets a fresh folder, but Python keeps the package pointing at the first one.
for _sub in ("hydrodynamics.drag", "hydrodynamics.mooring", "hydrodynamics.radiation"):
    importlib.import_module(f"{CORE_PACKAGE}.{_sub}")
StepFailure = importlib.import_module(CORE_PACKAGE + ".mechanics.integrate").StepFailure
fp_warnings_logged = importlib.import_module(CORE_PACKAGE + ".aero").fp_warnings_logged
core_version = importlib.import_module(CORE_PACKAGE).__version__

#: right-hand-side evaluations allowed in one nonlinear communication step (7 per
#: Dormand-Prince sub-step; 30000 take 1-3 s here). The native FMUs allow 100000 sub-steps.
MAX_EVALUATIONS = 30000

_CAUSALITY = {"parameter": Fmi2Causality.parameter, "input": Fmi2Causality.input,
              "output": Fmi2Causality.output}
_VARIABILITY = {"fixed": Fmi2Variability.fixed, "tunable": Fmi2Variability.tunable,
                "continuous": Fmi2Variability.continuous}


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


def _finite(values) -> bool:
    return all(math.isfinite(x) for x in values)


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
        self.engine = cosim.PlatformStepper(self.config)
        self._start = 0.0
        self._getters = {int: {}, float: {}, bool: {}}  # type -> {vr: getter}
        self._setters = {int: {}, float: {}, bool: {}}
        for var in self.engine.variables.values():
            self._register(var)

    def _register(self, var):
        name = var.name
        kind = {"Boolean": bool, "Integer": int}.get(var.type, float)
        kwargs = dict(causality=_CAUSALITY[var.causality],
                      variability=_VARIABILITY[var.variability], description=var.description,
                      getter=self._getter(name), setter=lambda value, n=name: self._set(n, value))
        if var.causality == "output":
            kwargs["initial"] = Fmi2Initial.calculated
        extra = value_range(var, self.engine.hydro.frequency_range)
        if kind is bool:
            sv = Boolean(name, **kwargs)
        elif kind is int:
            sv = _Integer(name, extra, **kwargs)
        else:
            sv = _Real(name, {"unit": var.unit, **extra}, **kwargs)
        self.register_variable(sv)
        self._getters[kind][sv.value_reference] = sv.getter
        if var.causality != "output":
            self._setters[kind][sv.value_reference] = sv.setter

    def _getter(self, name):
        # through self.engine at call time: setFMUstate may swap the engine object
        if self.engine.variables[name].causality == "output":
            i = self.engine.output_names.index(name)
            return lambda: self.engine.outputs[i]
        return lambda: self.engine.values[name]

    def _error(self, msg):
        self.log(_safe_message(msg), Fmi2Status.error)

    def _fp(self, what):
        return fp_warnings_logged(lambda text: self.log(_safe_message(text), Fmi2Status.warning),
                                  what)

    # ---------------------------------------------------------------- values
    def _set(self, name, value):
        with self._fp(f"setting {name}"):
            self._set_checked(name, value)

    def _set_checked(self, name, value):
        try:
            e = self.engine
            var = e.variables[name]
            running = e.model is not None
            if running and var.causality == "parameter" and var.variability == "fixed":
                if value == e.values[name]:
                    return  # re-setting the current value changes nothing
                self._error(f"{name} is a fixed parameter: set it before "
                            f"exitInitializationMode (the value {e.values[name]!r} is kept)")
                return
            old = e.values[name]
            msg = e.set(name, value)
            if msg is None and running and var.variability == "tunable" and not _finite(
                    e.outputs):
                e.set(name, old)
                msg = (f"{name} = {value!r} is refused: the outputs would not be finite; the "
                       f"value {old!r} is kept")
                e.errors[name] = msg
            if msg is not None:
                self._error(msg)
        except Exception as exc:  # never let an exception reach pythonfmu (it turns fatal)
            self._error(f"setting {name} failed: {exc!r}")

    def _get(self, kind, vrs):
        getters = self._getters[kind]
        try:
            return [kind(getters[vr]()) for vr in vrs]
        except KeyError as exc:
            self._error(f"no {kind.__name__} variable with value reference {exc.args[0]}")
        except Exception as exc:
            self._error(f"get failed: {exc!r}")
        return [kind(0)] * len(vrs)

    def _put(self, kind, vrs, values):
        setters = self._setters[kind]
        for vr, value in zip(vrs, values):
            setter = setters.get(vr)
            if setter is None:
                self._error(f"no settable {kind.__name__} variable with value reference {vr}")
            else:
                setter(value)

    def get_real(self, vrs):
        return self._get(float, vrs)

    def get_integer(self, vrs):
        return self._get(int, vrs)

    def get_boolean(self, vrs):
        return self._get(bool, vrs)

    def get_string(self, vrs):
        self._error(f"{self.modelName} has no String variables")
        return [""] * len(vrs)

    def set_real(self, vrs, values):
        self._put(float, vrs, values)

    def set_integer(self, vrs, values):
        self._put(int, vrs, values)

    def set_boolean(self, vrs, values):
        self._put(bool, vrs, values)

    def set_string(self, vrs, values):
        if len(vrs):
            self._error(f"{self.modelName} has no String variables")

    # ---------------------------------------------------------------- FMI calls
    def setup_experiment(self, start_time, stop_time=None, tolerance=None):
        self._start = float(start_time)

    def exit_initialization_mode(self):
        with self._fp("exitInitializationMode"):
            self._exit_initialization_mode()

    def _exit_initialization_mode(self):
        try:
            msg = self.engine.initialize(self._start)
            if msg is None and not _finite(self.engine.outputs):
                self.engine.model = None
                msg = "the outputs are not finite at the initial state for these parameters"
        except Exception as exc:
            self.engine.model = None
            msg = f"{exc!r}"
        if msg is not None:
            self._error(f"initialisation failed: {msg}")
            return
        text = getattr(self.engine.mooring, "messages", "")
        if text:  # MoorDyn's banner and Init's warnings (the native FMUs log them too)
            self.log(_safe_message(f"MoorDyn: {text}"), Fmi2Status.ok)

    def do_step(self, current_time, step_size):
        try:
            e = self.engine
            with self._fp("doStep"):
                if e.model is None or not e.nonlinear:
                    msg = e.step(current_time, step_size)  # the linear path checks its outputs
                else:
                    msg = self._bounded_nonlinear_step(current_time, step_size)
        except Exception as exc:
            msg = f"doStep failed: {exc!r}"
        if msg is not None:
            self._error(msg)
            return False
        return True

    def _bounded_nonlinear_step(self, t, dt):
        """One nonlinear step with at most MAX_EVALUATIONS right-hand-side evaluations; a
        step that fails or would give non-finite outputs leaves no trace (the engine takes
        back its own state and the mooring's, see ``MoorDynMooring.mark``)."""
        e = self.engine
        model = e.model
        saved = (list(e.x), e.h, e.time, list(e.outputs))
        budget = [MAX_EVALUATIONS]
        rhs = type(model).state_derivative

        def counted(y, u):
            budget[0] -= 1
            if budget[0] < 0:
                raise StepFailure(f"more than {MAX_EVALUATIONS} right-hand-side evaluations "
                                  "in one communication step (use a shorter step)")
            return rhs(model, y, u)

        model.state_derivative = counted  # instance attribute: shadows the method
        try:
            msg = e.step(t, dt)
        finally:
            del model.state_derivative
        if msg is not None and e.model is model:
            import numpy as np

            e.x, e.h, e.time, e.outputs = np.array(saved[0]), saved[1], saved[2], saved[3]
        return msg

    def terminate(self):
        try:
            self.engine.close_mooring()
        except Exception as exc:
            self._error(f"terminate: {exc!r}")

    # ---------------------------------------------------------------- FMU state
    def _get_fmu_state(self):
        try:
            return {"tag": STATE_TAG, "engine": self.engine.get_state()}
        except Exception as exc:
            self._error(f"getFMUstate failed: {exc!r}")
            return {"invalid": f"getFMUstate failed: {exc!r}"}

    def _set_fmu_state(self, state):
        with self._fp("setFMUstate"):
            self._restore(state)

    def _restore(self, state):
        try:
            msg = self._check_state(state)
            if msg is None:
                trial = cosim.PlatformStepper(self.config, hydro=self.engine.hydro)
                try:
                    trial.set_state(state["engine"])
                    msg = self._check_restored(trial, state["engine"])
                except Exception as exc:
                    msg = f"it cannot be simulated ({exc!r})"
                if msg is None:
                    self.engine.close_mooring()
                    self.engine = trial
                    return
                trial.close_mooring()
        except Exception as exc:
            msg = f"{exc!r}"
        self._error(f"setFMUstate: the FMU state is not valid: {msg}; the instance is unchanged")

    def _check_state(self, state):
        """None if ``state`` is a well-formed state of this model, else why not."""
        if not isinstance(state, dict) or state.get("tag") != STATE_TAG:
            why = state.get("invalid") if isinstance(state, dict) else None
            return why or f"not a state of {self.modelName} ({STATE_TAG})"
        eng = state.get("engine")
        keys = {"values", "errors", "time", "h", "initialized", "y"}
        if not isinstance(eng, dict) or not keys <= set(eng):
            return "the engine state does not have the expected fields"
        values, variables = eng["values"], self.engine.variables
        if not isinstance(values, dict) or set(values) != set(variables):
            return "the variables do not match this model"
        for name, value in values.items():
            var = variables[name]
            want = {"Boolean": (bool,), "Integer": (int,)}.get(var.type, (int, float))
            if not isinstance(value, want) or (var.type != "Boolean" and isinstance(value, bool)):
                return f"{name} = {value!r} is not a {var.type}"
            if var.causality == "output":
                if not math.isfinite(value):
                    return f"output {name} = {value!r} is not finite"
            elif (msg := self.engine.check(name, value)) is not None:
                return msg
        errors = eng["errors"]
        if not isinstance(errors, dict) or not all(
                isinstance(k, str) and isinstance(v, str) and (k in variables or k == "parameters")
                for k, v in errors.items()):
            return "the refusal records are not valid"
        for key in ("time", "h"):
            if not isinstance(eng[key], (int, float)) or isinstance(eng[key], bool) or (
                    not math.isfinite(eng[key])):
                return f"{key} = {eng[key]!r} is not a finite number"
        if not eng["h"] > 0:
            return f"h = {eng['h']!r} is not positive"
        if not isinstance(eng["initialized"], bool):
            return "the initialisation flag is not a Boolean"
        y = eng["y"]
        if eng["initialized"]:
            if not isinstance(y, list) or not all(
                    isinstance(x, (int, float)) and not isinstance(x, bool) for x in y) or (
                    not _finite(y)):
                return "the mechanical state is not a list of finite numbers"
        elif y is not None:
            return "an uninitialised state carries a mechanical state"
        if eng.get("mooring") is not None and not isinstance(eng["mooring"], str):
            return "the MoorDyn state is not text"
        tensions = eng.get("tensions")
        if tensions is not None and not (
                isinstance(tensions, list) and len(tensions) == 3 and all(
                    isinstance(x, (int, float)) and not isinstance(x, bool) and x >= 0
                    for x in tensions) and _finite(tensions)):
            return "the fairlead tensions are not three finite numbers >= 0"
        return None  # other fields: PlatformStepper.set_state on a trial engine decides

    @staticmethod
    def _check_restored(trial, eng):
        if trial.model is None:
            return None if not eng["initialized"] else "the model could not be built"
        if len(trial.full_state()) != len(eng["y"]):
            return f"the mechanical state has {len(eng['y'])} entries, the model needs " \
                   f"{len(trial.full_state())}"
        if not _finite(trial.outputs):
            return "its outputs are not finite"
        return None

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
        root = super().to_xml(model_options)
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
