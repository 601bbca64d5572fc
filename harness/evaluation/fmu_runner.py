"""Free decays through fmpy: one extracted, instantiated FMU reused with ``reset``.

:class:`FMURunner` keeps the FMU unzipped and instantiated; each run sets the parameters in
initialisation mode, steps with a fixed communication step, reads the requested outputs
and resets. A failed call raises :class:`FMURunError` with the FMU's own logged message.

A run without inputs steps through the binary's run entry (:data:`RUN_ENTRY`, declared in
``fmu_src/native/frame.h``) when the binary has one (floatdamp's native FMUs): one call
takes every step, each as ``fmi2DoStep`` would, and records the outputs (and the model's
state, :meth:`FMURunner.run_with_state`), so the run costs the engine's time, not Python's
per step. Other FMUs are stepped by fmpy's ``doStep`` one step at a time.
"""
from __future__ import annotations

import itertools
import math
import shutil
import weakref
from ctypes import byref
from pathlib import Path

import numpy as np

# fmpy's variadic logger proxy keeps a single target function per process, so one module
# logger receives every FMU message and dispatches it by instance name. Every fmpy host in
# this process takes its callbacks from :func:`_callbacks` and registers here: re-pointing
# the proxy at a logger of its own would leave the others' messages to a freed callback.
_RUNNERS: "weakref.WeakValueDictionary[str, object]" = weakref.WeakValueDictionary()
_SINKS: list = []   # module-level callables (status, text) that receive every message
_COUNTER = itertools.count()
_CALLBACKS = None


def register_logger(instance_name: str, receiver) -> None:
    """Route the messages of ``instance_name`` to ``receiver.log_message(status, text)``
    (held weakly)."""
    _RUNNERS[instance_name] = receiver


def _dispatch(env, name, status, category, message):
    text = message.decode(errors="replace") if message else ""
    runner = _RUNNERS.get(name.decode(errors="replace") if name else "")
    if runner is not None:
        runner.log_message(status, text)
    for sink in _SINKS:
        sink(status, text)


def _callbacks():
    global _CALLBACKS
    if _CALLBACKS is None:
        from fmpy.fmi1 import calloc, free
        from fmpy.fmi2 import (fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                               fmi2CallbackFunctions, fmi2CallbackLoggerTYPE)
        from fmpy.logging import addLoggerProxy

        cbs = fmi2CallbackFunctions()
        cbs.logger = fmi2CallbackLoggerTYPE(_dispatch)
        cbs.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        cbs.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        addLoggerProxy(byref(cbs))
        _CALLBACKS = (cbs, cbs.logger)  # keep the ctypes objects alive
    return _CALLBACKS[0]


#: the native FMUs' exported run entry and its state's length (fmu_src/native/frame.h)
RUN_ENTRY = ("floatdamp_run", "floatdamp_state_length")


def _run_entry(dll):
    """The binary's :data:`RUN_ENTRY` functions, typed, or None when it has none."""
    import ctypes as ct

    try:
        run, length = (getattr(dll, name) for name in RUN_ENTRY)
    except AttributeError:
        return None
    run.argtypes = [ct.c_void_p, ct.c_double, ct.c_double, ct.c_long,
                    ct.POINTER(ct.c_uint), ct.c_size_t, ct.POINTER(ct.c_double),
                    ct.POINTER(ct.c_double), ct.c_size_t]
    run.restype = ct.c_long
    length.argtypes = [ct.c_void_p]
    length.restype = ct.c_size_t
    return run, length


class FMURunError(RuntimeError):
    """An FMU call failed; the message carries the FMU's log."""


class FMURunner:
    """A reusable FMU instance for repeated co-simulation runs.

    Args:
        fmu_path: path to the ``.fmu``.
        instance_name: FMI instance name.
        run_entry: step through the binary's :data:`RUN_ENTRY` where it has one (False:
            fmpy's ``doStep`` every step, as an FMI host steps it).
    """

    def __init__(self, fmu_path, instance_name: str = "floatdamp", run_entry: bool = True):
        from fmpy import extract, read_model_description
        from fmpy.fmi2 import FMU2Slave

        self.path = Path(fmu_path)
        if not self.path.exists():
            raise FileNotFoundError(f"{self.path} not found: run `floatdamp build` first")
        self.md = read_model_description(str(self.path))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.types = {v.name: v.type for v in self.md.modelVariables}
        self._unzip = extract(str(self.path))
        self.messages: list[str] = []
        self.instance_name = f"{instance_name}#{next(_COUNTER)}"  # unique: logs route by it
        register_logger(self.instance_name, self)
        self.slave = FMU2Slave(guid=self.md.guid, unzipDirectory=self._unzip,
                               modelIdentifier=self.md.coSimulation.modelIdentifier,
                               instanceName=self.instance_name)
        self.slave.instantiate(callbacks=_callbacks(), loggingOn=True)
        self._entry = _run_entry(self.slave.dll) if run_entry else None
        self._closed = False

    @property
    def has_run_entry(self) -> bool:
        return self._entry is not None

    def log_message(self, status: int, text: str) -> None:
        self.messages.append(text)

    def _call(self, fn, *args):
        from fmpy.fmi1 import FMICallException

        try:
            return fn(*args)
        except FMICallException as exc:
            log = _join(self.messages) or str(exc)
            self.messages.clear()
            raise FMURunError(log) from None

    def set_values(self, values: dict) -> None:
        reals = {k: v for k, v in values.items() if self.types.get(k) == "Real"}
        bools = {k: v for k, v in values.items() if self.types.get(k) == "Boolean"}
        ints = {k: v for k, v in values.items() if self.types.get(k) == "Integer"}
        unknown = set(values) - set(reals) - set(bools) - set(ints)
        if unknown:
            raise KeyError(f"{self.path.name} has no variable(s) {sorted(unknown)}")
        if reals:
            self._call(self.slave.setReal, [self.vr[k] for k in reals],
                       [float(v) for v in reals.values()])
        if bools:
            self._call(self.slave.setBoolean, [self.vr[k] for k in bools],
                       [bool(v) for v in bools.values()])
        if ints:
            self._call(self.slave.setInteger, [self.vr[k] for k in ints],
                       [int(v) for v in ints.values()])

    def run(self, parameters: dict, n_steps: int, dt: float, outputs=("heave",),
            inputs=None) -> np.ndarray:
        """One run from t = 0: returns (n_steps, len(outputs)) samples after each step.

        Args:
            parameters: start values (parameters and initial inputs).
            inputs: optional (n_steps, 3) ``F_surge, F_heave, M_pitch`` set before each step.
        """
        return self._run(parameters, n_steps, dt, outputs, inputs, None)[0]

    def run_with_state(self, parameters: dict, n_steps: int, dt: float, outputs=("heave",)):
        """As :meth:`run` without inputs, also returning the model's state after each step,
        ``(n_steps, n_state)`` (the run entry's; a binary without one, or whose model keeps
        no state vector, raises :class:`FMURunError`)."""
        n_state = 0 if self._entry is None else self._entry[1](self.slave.component)
        if n_state == 0:
            raise FMURunError(f"{self.path.name} has no {RUN_ENTRY[0]} with a state: its "
                              "state cannot be recorded")
        return self._run(parameters, n_steps, dt, outputs, None, int(n_state))

    def _run(self, parameters, n_steps, dt, outputs, inputs, n_state):
        s = self.slave
        self.messages.clear()
        try:
            self._call(s.setupExperiment, None, 0.0)
            self._call(s.enterInitializationMode)
            self.set_values(parameters)
            self._call(s.exitInitializationMode)
            if any("not allowed" in m for m in self.messages):  # refused, not fatal
                raise FMURunError(_join(self.messages))
            out_vr = [self.vr[o] for o in outputs]
            Y = np.empty((n_steps, len(outputs)))
            S = None if n_state is None else np.empty((n_steps, n_state))
            if inputs is None and self._entry is not None:
                self._run_entry(n_steps, dt, out_vr, Y, S)
            else:
                in_vr = [self.vr[n] for n in ("F_surge", "F_heave", "M_pitch")]
                do_step, get_real, set_real = s.doStep, s.getReal, s.setReal
                t = 0.0
                for i in range(n_steps):
                    if inputs is not None:
                        set_real(in_vr, list(map(float, inputs[i])))
                    do_step(t, dt)
                    t = (i + 1) * dt
                    Y[i] = get_real(out_vr)
        except FMURunError:
            self.reset()
            raise
        except Exception as exc:  # FMICallException from the hot loop
            msg = _join(self.messages) or str(exc)
            self.reset()
            raise FMURunError(msg) from None
        self.reset()
        return Y, S

    def _run_entry(self, n_steps, dt, out_vr, Y, S) -> None:
        import ctypes as ct

        vr = (ct.c_uint * max(len(out_vr), 1))(*out_vr)
        dbl = ct.POINTER(ct.c_double)
        done = self._entry[0](self.slave.component, 0.0, float(dt), int(n_steps), vr,
                           len(out_vr), Y.ctypes.data_as(dbl),
                           None if S is None else S.ctypes.data_as(dbl),
                           0 if S is None else S.shape[1])
        if done != n_steps:
            raise FMURunError(_join(self.messages) or f"{RUN_ENTRY[0]} stopped after {done} of "
                              f"{n_steps} steps")

    def reset(self) -> None:
        self._call(self.slave.reset)

    def close(self) -> None:
        if not self._closed:
            self._closed = True
            try:
                self.slave.terminate()
            except Exception:
                pass
            self.slave.freeInstance()
            shutil.rmtree(self._unzip, ignore_errors=True)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def _join(messages) -> str:
    return "; ".join(dict.fromkeys(m for m in messages if m))


def rms(x) -> float:
    x = np.asarray(x, float)
    return float(math.sqrt(np.mean(x * x)))
