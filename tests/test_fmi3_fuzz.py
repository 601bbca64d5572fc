"""Seeded fuzzing of the FMI 3.0 native FMUs (``build_native_fmu(config, dir, fmi=3)``) as a
hostile FMI 3.0 host would drive them: the session generator of ``test_fmu_fuzz.py`` (its
``Session``, value and step-size choices, FMU-state corruption and freed-instance checks) over
the FMI 3.0 C API, called raw through ctypes.

Each session instantiates one FMU with fmi3InstantiateCoSimulation (sometimes with a wrong or
NULL instantiation token, eventModeUsed, required intermediate variables, a NULL or missing
resource folder; sometimes as model exchange or scheduled execution), then makes 5-40 random
calls: fmi3EnterInitializationMode with any tolerance, start and stop time, the other
life-cycle calls in any order, get/set of Float64, Int32 and Boolean with valid, wrong-type,
unknown and the ``time`` value references, nValues != nValueReferences, NULL arrays, byte
values of fmi3Boolean other than 0 and 1, steps of any size (to 1.7e308, inf, NaN) at the
right or a wrong communication point with or without the output pointers, FMU states got,
set, freed, serialised, deserialised, corrupted, truncated, extended, foreign (another
configuration's) and random, every function the FMU does not provide (event mode, step mode,
clocks, the types it has no variables of, derivatives, model exchange), unknown and NULL log
categories. The invariants, checked after every call:

* the status is fmi3OK, fmi3Warning, fmi3Discard or fmi3Error: never fmi3Fatal; a function
  the FMU does not provide, a set of ``time`` and any call on a freed instance never fmi3OK;
* every non-OK status (and every refused instantiate) comes with a message through the
  fmi3LogMessageCallback, carrying that instance's instanceEnvironment;
* after an OK call that changes the state, every Float64 variable reads OK and finite;
  ``time`` reads the host's clock; an OK fmi3DoStep reports lastSuccessfulTime = t + h and
  no event, termination or early return;
* no crash, no hang (batches of sessions run in subprocesses with a timeout; the worker
  names the session it starts); a huge finite step is refused within a second.

About 40 % of the sessions switch on parts of the ``oc4`` model (Cummins radiation, Morison
drag, MoorDyn or the catenary, ballast compensation, the nonlinear path) before stepping.

Run a worker by hand: ``python tests/test_fmi3_fuzz.py <first seed> <sessions> FMU...``.
"""
from __future__ import annotations

import json
import math
import random
import shutil
import struct
import subprocess
import sys
import time
import zipfile
from pathlib import Path

import pytest

from test_fmu_fuzz import (CALL_HANG_S, CATEGORIES, ERROR, OK, SPECIAL, WARNING, Session,
                           _step_size, _value, oc4_switches)
from test_fmu_fuzz import _run_batches as _run_fmi2_batches

SESSIONS = 1002  # spread over the three configurations
WORKERS = 2
SEED = 20261224
MISSING_TYPES = ("Float32", "Int8", "UInt8", "Int16", "UInt16", "UInt32", "Int64", "UInt64",
                 "String")
# the types the FMU has no variables of also get NULL value-reference arrays (fmi3_frame.c
# once read vr[0] of one for its message: test_missing_type_with_null_value_references_...)
NULL_REFS_FOR_MISSING_TYPES = True

pytestmark = pytest.mark.skipif(shutil.which("gcc") is None, reason="gcc not available")


# ---------------------------------------------------------------------- worker
_MESSAGES: list[tuple[int | None, int, str]] = []  # (environment, status, text) since the check


def _record(env, status, category, message):
    _MESSAGES.append((env, status, (message or b"").decode(errors="replace")))


_LOGGER = None  # the one fmi3LogMessageCallback of the process (instances may outlive a binding)


def _logger():
    global _LOGGER
    if _LOGGER is None:
        from ctypes import CFUNCTYPE, c_char_p, c_int, c_void_p

        _LOGGER = CFUNCTYPE(None, c_void_p, c_int, c_char_p, c_char_p)(_record)
    return _LOGGER


class Binding3:
    """The FMI 3.0 co-simulation functions of one FMU through ctypes, returning raw statuses
    (no exceptions); every message goes to ``messages``."""

    def __init__(self, fmu: Path, workdir: Path):
        from ctypes import (CDLL, POINTER, c_bool, c_char_p, c_double, c_int, c_size_t,
                            c_uint32, c_void_p)

        from fmpy import read_model_description

        self.md = read_model_description(str(fmu))
        self.name = self.md.coSimulation.modelIdentifier
        root = workdir / self.name
        with zipfile.ZipFile(fmu) as z:
            z.extractall(root)
        self.resources = (str(root / "resources") + "/").encode()  # a folder, not a URI
        self.lib = CDLL(str(root / "binaries" / "x86_64-linux" / f"{self.name}.so"))
        self.vars = self.md.modelVariables
        self.vr = {v.name: v for v in self.vars}
        self.time_vr = self.vr["time"].valueReference  # after the model's table
        self.by_type = {t: [v for v in self.vars if v.type == t and v.name != "time"]
                        for t in ("Float64", "Int32", "Boolean")}
        self.float64 = [v for v in self.vars if v.type == "Float64"]  # time included
        self.messages = _MESSAGES
        self.logger = _logger()
        log_t = type(self.logger)

        vr_p, st_p = POINTER(c_uint32), POINTER(c_void_p)

        def fn(name, restype, *args):
            f = getattr(self.lib, name)
            f.restype, f.argtypes = restype, list(args)
            return f

        C, S, B, D, Z = c_void_p, c_char_p, c_bool, c_double, c_size_t
        self.instantiate = fn("fmi3InstantiateCoSimulation", C, S, S, S, B, B, B, B, vr_p, Z,
                              C, log_t, C)
        self.instantiate_me = fn("fmi3InstantiateModelExchange", C, S, S, S, B, B, C, log_t)
        self.instantiate_se = fn("fmi3InstantiateScheduledExecution", C, S, S, S, B, B, C,
                                 log_t, C, C, C)
        self.free_instance = fn("fmi3FreeInstance", None, C)
        self.enter = fn("fmi3EnterInitializationMode", c_int, C, B, D, D, B, D)
        self.exit = fn("fmi3ExitInitializationMode", c_int, C)
        self.terminate = fn("fmi3Terminate", c_int, C)
        self.reset = fn("fmi3Reset", c_int, C)
        self.set_logging = fn("fmi3SetDebugLogging", c_int, C, B, Z, POINTER(c_char_p))
        self.get = {t: fn(f"fmi3Get{t}", c_int, C, vr_p, Z, C, Z)
                    for t in ("Float64", "Int32", "Boolean", *MISSING_TYPES)}
        self.set = {t: fn(f"fmi3Set{t}", c_int, C, vr_p, Z, C, Z)
                    for t in ("Float64", "Int32", "Boolean", *MISSING_TYPES)}
        self.do_step = fn("fmi3DoStep", c_int, C, D, D, B, C, C, C, C)
        self.get_state = fn("fmi3GetFMUState", c_int, C, st_p)
        self.set_state = fn("fmi3SetFMUState", c_int, C, C)
        self.free_state = fn("fmi3FreeFMUState", c_int, C, st_p)
        self.state_size = fn("fmi3SerializedFMUStateSize", c_int, C, C, POINTER(c_size_t))
        self.serialize = fn("fmi3SerializeFMUState", c_int, C, C, c_char_p, Z)
        self.deserialize = fn("fmi3DeserializeFMUState", c_int, C, c_char_p, Z, st_p)
        # what the FMU does not provide: (name, argument types after the instance)
        self.absent = [(name, fn(name, c_int, C, *args), args) for name, args in (
            ("fmi3EnterEventMode", ()), ("fmi3EnterStepMode", ()),
            ("fmi3EnterConfigurationMode", ()), ("fmi3ExitConfigurationMode", ()),
            ("fmi3EvaluateDiscreteStates", ()), ("fmi3EnterContinuousTimeMode", ()),
            ("fmi3UpdateDiscreteStates", (C,) * 6), ("fmi3CompletedIntegratorStep", (B, C, C)),
            ("fmi3SetTime", (D,)), ("fmi3GetNumberOfContinuousStates", (C,)),
            ("fmi3GetNumberOfEventIndicators", (C,)), ("fmi3GetContinuousStates", (C, Z)),
            ("fmi3SetContinuousStates", (C, Z)), ("fmi3GetContinuousStateDerivatives", (C, Z)),
            ("fmi3GetEventIndicators", (C, Z)), ("fmi3GetNominalsOfContinuousStates", (C, Z)),
            ("fmi3GetDirectionalDerivative", (C, Z, C, Z, C, Z, C, Z)),
            ("fmi3GetAdjointDerivative", (C, Z, C, Z, C, Z, C, Z)),
            ("fmi3GetOutputDerivatives", (C, Z, C, C, Z)),
            ("fmi3GetNumberOfVariableDependencies", (c_uint32, C)),
            ("fmi3GetVariableDependencies", (c_uint32, C, C, C, C, Z)),
            ("fmi3GetClock", (C, Z, C)), ("fmi3SetClock", (C, Z, C)),
            ("fmi3GetIntervalDecimal", (C, Z, C, C)), ("fmi3SetIntervalDecimal", (C, Z, C)),
            ("fmi3GetShiftFraction", (C, Z, C, C)), ("fmi3ActivateModelPartition", (c_uint32, D)),
            ("fmi3GetBinary", (C, Z, C, C, Z)), ("fmi3SetBinary", (C, Z, C, C, Z)))]


class Session3(Session):
    """One random session on one FMI 3.0 FMU. From test_fmu_fuzz.Session it keeps the checks
    (``check``), the FMU-state calls whose signatures FMI 3.0 did not change (get, free,
    size, serialise, deserialise with corrupted, truncated, extended and foreign bytes) and
    the pointer choices; the rest is FMI 3.0's."""

    def __init__(self, b: Binding3, rng, bank, huge_allowed):
        super().__init__(b, rng, bank, huge_allowed)
        self.env = rng.randrange(1, 2 ** 40)  # instanceEnvironment: each message carries it
        self.oc4 = False  # an oc4 part switched on

    def check(self, what, status, changed=False):
        self.check_environment(what)
        return super().check(what, status, changed)

    def check_environment(self, what):
        envs = {e for e, _, _ in self.b.messages}
        if envs - {self.env}:
            self.problems.append(f"{what}: a message with instanceEnvironment {envs} "
                                 f"(expected {self.env})")

    def audit(self, after):
        from ctypes import c_double, c_uint32

        reals = self.b.float64
        vr = (c_uint32 * len(reals))(*[v.valueReference for v in reals])
        val = (c_double * len(reals))()
        st = self.b.get["Float64"](self.c, vr, len(reals), val, len(reals))
        self.calls += 1
        if st != OK:
            self.problems.append(f"after {after}: getFloat64 of all Float64 gave status {st}")
        elif not all(math.isfinite(x) for x in val):
            bad = [v.name for v, x in zip(reals, val) if not math.isfinite(x)]
            self.problems.append(f"after {after}: non-finite {bad} with fmi3OK")
        elif val[self.b.float64.index(self.b.vr["time"])] != self.t:
            self.problems.append(f"after {after}: time reads "
                                 f"{val[self.b.float64.index(self.b.vr['time'])]!r}, the "
                                 f"host's clock is {self.t!r}")
        self.b.messages.clear()

    def refs(self, kind):
        """(vr array, n, the variables or None): mostly valid, sometimes time (Float64),
        wrong-type, unknown or NULL."""
        from ctypes import c_uint32

        rng, b = self.rng, self.b
        pool = b.by_type.get(kind, [])
        r = rng.random() if rng.random() < self.hostility else 0.0
        if r < 0.8 and pool:
            chosen = [rng.choice(pool) for _ in range(rng.randint(1, 4))]
            if kind == "Float64" and rng.random() < 0.15:
                chosen.insert(rng.randrange(len(chosen) + 1), b.vr["time"])
            vrs = [v.valueReference for v in chosen]
        elif r < 0.95 or (kind in MISSING_TYPES and not NULL_REFS_FOR_MISSING_TYPES):
            chosen = None
            n = len(b.vars)
            vrs = [rng.choice((rng.randrange(n), b.time_vr, n, n + 7, 2 ** 32 - 1))
                   for _ in range(rng.randint(1, 3))]
        else:
            return None, rng.randint(1, 3), None
        return (c_uint32 * len(vrs))(*vrs), len(vrs), chosen

    def n_values(self, n):
        """nValues: n, or (now and then) another count."""
        rng = self.rng
        if rng.random() < 0.08 * self.hostility:
            return rng.choice((0, n + 1, max(n - 1, 0), 2 ** 64 - 1))
        return n

    # -- the session
    def run(self):
        from ctypes import c_uint32

        rng, b = self.rng, self.b
        token = b.md.guid.encode()
        r = rng.random()
        if r < 0.04:
            token = rng.choice((b"{bad-guid}", token[:-2], None, b""))
        event_mode = rng.random() < 0.04
        n_required = 1 if rng.random() < 0.02 else 0
        required = (c_uint32 * 1)(b.by_type["Float64"][0].valueReference) if n_required else None
        resources = b.resources
        if rng.random() < 0.04:
            resources = rng.choice((None, b"/no/such/folder/", b"file:///no/such/folder"))
        logging_on = rng.random() < 0.5
        name = f"fuzz{rng.randrange(10 ** 6)}".encode() if rng.random() > 0.02 else None
        kind = "cs" if rng.random() > 0.03 else rng.choice(("me", "se"))
        if kind == "me":
            self.c = b.instantiate_me(name, token, resources, False, logging_on, self.env,
                                      b.logger)
        elif kind == "se":
            self.c = b.instantiate_se(name, token, resources, False, logging_on, self.env,
                                      b.logger, None, None, None)
        else:
            self.c = b.instantiate(name, token, resources, rng.random() < 0.5, logging_on,
                                   event_mode, rng.random() < 0.5, required, n_required,
                                   self.env, b.logger, None)
        should_fail = kind != "cs" or token != b.md.guid.encode() or event_mode or n_required
        self.calls += 1
        what = f"instantiate ({kind}, token {token!r}, eventModeUsed {event_mode}, " \
               f"{n_required} intermediate)"
        if should_fail:
            if self.c:
                self.problems.append(f"{what} accepted")
                b.free_instance(self.c)
            elif not b.messages:
                self.problems.append(f"refused {what} without a log message")
            self.check_environment(what)
            b.messages.clear()
            return
        if not self.c:
            self.problems.append(f"{what} failed: {b.messages}")
            return
        b.messages.clear()
        ops = [self.op_enter, self.op_exit, self.op_step, self.op_step, self.op_step,
               self.op_step, self.op_set, self.op_set, self.op_set, self.op_get, self.op_get,
               self.op_get, self.op_get_state, self.op_set_state, self.op_free_state,
               self.op_serialize, self.op_deserialize, self.op_terminate, self.op_reset,
               self.op_logging, self.op_absent, self.op_models]
        if rng.random() < 0.75:  # most sessions start with the usual sequence
            self.op_enter(normal=True)
            if rng.random() < 0.55:
                self.op_models()
            for _ in range(rng.randint(0, 3)):
                self.op_set()
            self.op_exit()
        plain = [self.op_step, self.op_step, self.op_step, self.op_get, self.op_set]
        for _ in range(rng.randint(5, 40)):
            rng.choice(ops if rng.random() < self.hostility else plain)()
        for p in list(self.live):
            if rng.random() < 0.5:
                self._free(p)
        b.free_instance(self.c)
        b.messages.clear()
        if rng.random() < 0.3:
            self.op_freed()

    def op_freed(self):
        """Calls with the instance just freed: fmi3Error (no logger is left to tell)."""
        from ctypes import byref, c_double, c_uint32, c_void_p

        b = self.b
        real = b.by_type["Float64"][0].valueReference
        p = c_void_p()
        for what, call in (
                ("doStep", lambda: b.do_step(self.c, self.t, 0.01, True, None, None, None,
                                             None)),
                ("getFloat64", lambda: b.get["Float64"](self.c, (c_uint32 * 1)(real), 1,
                                                        (c_double * 1)(), 1)),
                ("enterInitializationMode", lambda: b.enter(self.c, False, 0.0, 0.0, False,
                                                            0.0)),
                ("getFMUState", lambda: b.get_state(self.c, byref(p))),
                ("fmi3EnterEventMode", lambda: b.absent[0][1](self.c)),
                ("terminate", lambda: b.terminate(self.c))):
            st = call()
            self.calls += 1
            if st != ERROR:
                self.problems.append(f"{what} on a freed instance: status {st}")
        b.free_instance(self.c)  # a second free does nothing
        b.messages.clear()

    def op_enter(self, normal=False):
        rng = self.rng
        start = 0.0 if normal or rng.random() < 0.6 else rng.choice(
            (1.5, -3.0, 1e9, 1e300, -1.7e308, math.nan, math.inf, -math.inf))
        stop = rng.choice((250.0, start - 1.0, start, 1.7e308, math.inf, math.nan))
        tolerance = 1e-6 if normal else rng.choice((1e-6, 1e-12, 0.0, -1.0, math.nan, math.inf))
        st = self.check(f"enterInitializationMode(start {start!r}, stop {stop!r})",
                        self.b.enter(self.c, rng.random() < 0.3, tolerance, start,
                                     rng.random() < 0.3, stop))
        if st in (OK, WARNING):
            self.t = start

    def op_reset(self):
        if self.check("reset", self.b.reset(self.c)) in (OK, WARNING):
            self.t = 0.0

    def op_step(self):
        from ctypes import byref, c_bool, c_double

        rng = self.rng
        dt = _step_size(rng, self.huge, self.hostility)
        t = self.t if rng.random() > 0.12 * self.hostility else rng.choice(
            (self.t + 1.0, self.t - 0.5, math.nan, math.inf, 0.0))
        flags = [c_bool(True) for _ in range(3)]
        last = c_double(math.nan)
        out = [byref(x) for x in (*flags, last)]
        if rng.random() < 0.05:
            out[rng.randrange(4)] = None
        t0 = time.perf_counter()
        st = self.check(f"doStep({t!r}, {dt!r})", self.b.do_step(self.c, t, dt,
                                                                 rng.random() < 0.5, *out),
                        changed=False)
        took = time.perf_counter() - t0
        if took > CALL_HANG_S or (dt >= 1e3 and took > 1.0):
            self.problems.append(f"doStep({t!r}, {dt!r}) took {took:.1f} s")
        if st in (OK, WARNING):
            self.t = t + dt
        if st == OK:
            self.ok_steps += 1
            if out[3] is not None and last.value != self.t:
                self.problems.append(f"doStep({t!r}, {dt!r}): lastSuccessfulTime "
                                     f"{last.value!r}")
            if any(x.value for x, o in zip(flags, out) if o is not None):
                self.problems.append(f"doStep({t!r}, {dt!r}): eventHandlingNeeded, "
                                     f"terminateSimulation or earlyReturn set")
            self.audit(f"doStep({t!r}, {dt!r})")

    def _array(self, kind, n, chosen):
        """The values of a set of n variables of ``kind``."""
        from ctypes import c_bool, c_double, c_int32, c_uint8, c_uint64, c_void_p

        rng = self.rng
        if kind == "Float64":
            vals = [_value(rng, v, self.hostility) for v in chosen] if chosen else [
                rng.choice(SPECIAL) for _ in range(n)]
            return (c_double * n)(*vals)
        if kind == "Int32":
            return (c_int32 * n)(*[rng.choice((0, 1, 2, 3, -1, 2 ** 31 - 1, -2 ** 31))
                                   for _ in range(n)])
        if kind == "Boolean":
            if rng.random() < 0.1 * self.hostility:  # bytes C's bool never holds
                return (c_uint8 * n)(*[rng.choice((2, 255, 1, 0)) for _ in range(n)])
            return (c_bool * n)(*[rng.random() < 0.5 for _ in range(n)])
        if kind == "String":
            return (c_void_p * n)()  # NULL strings: refused before they are read
        return (c_uint64 * n)(*[rng.randrange(2 ** 64) for _ in range(n)])

    def _kind(self, missing_share):
        rng = self.rng
        if rng.random() > self.hostility:
            return "Float64"
        if rng.random() < missing_share:
            return rng.choice(MISSING_TYPES)
        return rng.choices(("Float64", "Int32", "Boolean"), (70, 15, 15))[0]

    def op_set(self):
        rng = self.rng
        kind = self._kind(0.08)
        vr, n, chosen = self.refs(kind)
        arr = self._array(kind, n, chosen) if rng.random() > 0.03 else None
        nv = self.n_values(n)
        st = self.check(f"set{kind}", self.b.set[kind](self.c, vr, n, arr, nv), changed=True)
        if st == OK and (kind in MISSING_TYPES or (chosen and self.b.vr["time"] in chosen)):
            self.problems.append(f"set{kind} of {[v.name for v in chosen or []]} or a missing "
                                 f"type returned fmi3OK")

    def op_get(self):
        from ctypes import c_bool, c_double, c_int32, c_uint64, c_void_p

        rng = self.rng
        kind = self._kind(0.1)
        vr, n, chosen = self.refs(kind)
        ctype = {"Float64": c_double, "Int32": c_int32, "Boolean": c_bool,
                 "String": c_void_p}.get(kind, c_uint64)
        arr = (ctype * n)() if rng.random() > 0.03 else None
        st = self.check(f"get{kind}", self.b.get[kind](self.c, vr, n, arr, self.n_values(n)))
        if st == OK and kind in MISSING_TYPES:
            self.problems.append(f"get{kind} of a missing type returned fmi3OK")
        if st == OK and kind == "Float64" and arr is not None:
            if not all(math.isfinite(x) for x in arr):
                self.problems.append("getFloat64 returned a non-finite value with fmi3OK")
            for v, x in zip(chosen or [], arr):
                if v.name == "time" and x != self.t:
                    self.problems.append(f"time reads {x!r}, the host's clock is {self.t!r}")

    def op_models(self):
        """Valid switches of the oc4 model, any subset (MoorDyn or the catenary in about a
        third)."""
        from ctypes import c_bool, c_int32, c_uint32

        rng, b = self.rng, self.b
        chosen = {"Int32": [], "Boolean": []}
        mooring = 2 if rng.random() < 0.5 else 3
        for name, value, p in oc4_switches(mooring):
            var = b.vr.get(name)
            if var is not None and rng.random() < p:
                chosen[var.type].append((var.valueReference, value))
        for kind, pairs in chosen.items():
            if pairs:
                vr = (c_uint32 * len(pairs))(*[v for v, _ in pairs])
                arr = ((c_int32 if kind == "Int32" else c_bool) * len(pairs))(
                    *[x for _, x in pairs])
                if self.check(f"set{kind} (model switches)",
                              b.set[kind](self.c, vr, len(pairs), arr, len(pairs)),
                              changed=True) == OK:
                    self.oc4 = True

    def op_set_state(self, p=None):
        from ctypes import byref, c_double, c_uint32

        p = self._pointer() if p is None else p
        st = self.check("setFMUState", self.b.set_state(self.c, p))
        if st in (OK, WARNING):
            t = c_double()
            if self.b.get["Float64"](self.c, (c_uint32 * 1)(self.b.time_vr), 1, byref(t), 1) == OK:
                self.t = t.value  # the state's time
            self.b.messages.clear()
        if st == OK:
            self.audit("setFMUState")

    def op_deserialize(self):
        """test_fmu_fuzz's bytes (corrupted, truncated, extended, foreign, random), or this
        FMU's own state with its payload or header changed and the frame's length and checksum
        made valid again, so that the model's validation of what it decodes is fuzzed too: an
        accepted state is often restored at once (the audit then reads every Float64)."""
        from ctypes import byref, c_void_p

        from conftest import reframe_state, state_payload

        rng, b = self.rng, self.b
        guid = b.md.guid
        own = [x for x in self.bank if x[16:17 + len(guid)] == guid.encode() + b"\0"]
        if not own or rng.random() < 0.5:
            return super().op_deserialize()
        blob = rng.choice(own)
        payload = bytearray(state_payload(blob, guid))
        head = bytearray(blob[:len(blob) - len(payload) - 8])
        r = rng.random()
        if r < 0.25:
            for _ in range(rng.randint(1, 3)):
                payload[rng.randrange(len(payload))] ^= 1 << rng.randrange(8)
        elif r < 0.55:  # a double of the payload (or any 8 bytes) made hostile
            at = 8 * rng.randrange(len(payload) // 8)
            payload[at:at + 8] = struct.pack("<d", rng.choice(SPECIAL))
        elif r < 0.7:  # a count or flag
            at = 4 * rng.randrange(len(payload) // 4)
            payload[at:at + 4] = struct.pack("<i", rng.choice((-1, 0, 2, 7, 2 ** 31 - 1,
                                                               -2 ** 31)))
        elif r < 0.8:
            del payload[rng.randrange(len(payload)):]
        elif r < 0.9:
            payload += bytes(rng.randrange(256) for _ in range(rng.choice((1, 4, 8, 800))))
        else:  # the header's time or phase
            at = len(guid) + 17 + 8
            if rng.random() < 0.5:
                head[at:at + 8] = struct.pack("<d", rng.choice(SPECIAL))
            else:
                head[at + 8:at + 16] = struct.pack("<ii", rng.choice((-1, 0, 1, 2, 3, 4, 99)),
                                                   rng.choice((0, 0, 1, -1)))
        bad = reframe_state(bytes(head), guid, bytes(payload))
        p = c_void_p()
        st = self.check("deserializeFMUState (re-framed)",
                        b.deserialize(self.c, bad, len(bad), byref(p)))
        if st == OK and p.value:
            self.live.append(p.value)
            if p.value in self.stale:
                self.stale.remove(p.value)
            if rng.random() < 0.7:
                self.op_set_state(p.value)

    def op_logging(self):
        from ctypes import c_char_p

        rng = self.rng
        cats = [rng.choice((*CATEGORIES, None)) for _ in range(rng.randint(0, 3))]
        cats = [c.encode() if c else None for c in cats]
        arr = (c_char_p * len(cats))(*cats) if cats else None
        n = len(cats) if rng.random() > 0.05 else len(cats) + 1
        if n > len(cats):
            arr = None  # a count without its array
        self.check("setDebugLogging", self.b.set_logging(self.c, rng.random() < 0.5, n, arr))

    def op_absent(self):
        """A function the FMU does not provide: refused with a message, whatever the
        arguments."""
        from ctypes import byref, c_bool, c_double, c_size_t, c_uint32

        rng = self.rng
        name, f, args = rng.choice(self.b.absent)
        scratch = (c_double * 8)()
        refs = (c_uint32 * 2)(self.b.by_type["Float64"][0].valueReference, self.b.time_vr)
        values = []
        for a in args:
            r = rng.random()
            if a is c_size_t:
                values.append(rng.choice((0, 1, 2, 2 ** 64 - 1)))
            elif a is c_double:
                values.append(rng.choice(SPECIAL))
            elif a is c_uint32:
                values.append(rng.choice((0, self.b.time_vr, 2 ** 32 - 1)))
            elif a is c_bool:
                values.append(r < 0.5)
            else:  # a pointer: NULL, or room for the answer
                values.append(None if r < 0.4 else refs if r < 0.6 else byref(scratch))
        st = self.check(name, f(self.c, *values))
        if st == OK:
            self.problems.append(f"{name}, not provided, returned fmi3OK")


def worker(first_seed: int, n: int, fmus: list[str]) -> dict:
    """Run sessions first_seed .. first_seed + n - 1, cycling over the FMUs."""
    import tempfile

    with tempfile.TemporaryDirectory(prefix="fmi3fuzz_") as tmp:
        bindings = [Binding3(Path(f), Path(tmp)) for f in fmus]
        bank: list[bytes] = []
        summary = {"sessions": 0, "calls": 0, "refusals": 0, "ok_steps": 0, "oc4": 0,
                   "problems": [], "slowest_s": 0.0}
        for seed in range(first_seed, first_seed + n):
            print(f"START {seed}", flush=True)
            rng = random.Random(seed)
            b = bindings[seed % len(bindings)]
            s = Session3(b, rng, bank, huge_allowed=seed % 100 == 0)
            t0 = time.perf_counter()
            s.run()
            summary["slowest_s"] = max(summary["slowest_s"], time.perf_counter() - t0)
            summary["sessions"] += 1
            summary["calls"] += s.calls
            summary["refusals"] += s.refusals
            summary["ok_steps"] += s.ok_steps
            summary["oc4"] += s.oc4
            summary["problems"] += [f"seed {seed} ({b.name}): {p}" for p in s.problems]
        return summary


# ---------------------------------------------------------------------- test side
def _run_batches(fmus, sessions, timeout=150):
    """The sessions in WORKERS parallel subprocesses of this file's worker (the runner of
    test_fmu_fuzz); the merged summary."""
    return _run_fmi2_batches(fmus, sessions, timeout=timeout, script=__file__, seed=SEED)


@pytest.fixture(scope="module")
def fmi3_fmus(tmp_path_factory):
    from concurrent.futures import ThreadPoolExecutor

    from floatdamp.harness.fmus.native import build_native_fmu

    out = tmp_path_factory.mktemp("fmi3fuzz")
    with ThreadPoolExecutor(WORKERS) as pool:  # gcc and mingw-w64 per FMU, side by side
        return list(pool.map(lambda c: build_native_fmu(c, out, fmi=3),
                             ("baseline", "tmd", "tid")))


def test_fmi3_fmus_survive_random_sessions(fmi3_fmus):
    res = _run_batches(fmi3_fmus, SESSIONS)
    assert res["sessions"] == SESSIONS
    assert res["problems"] == [], "\n".join(res["problems"][:30])
    # the fuzzer reaches both the refusal paths and real stepping, the oc4 parts included
    assert res["refusals"] > res["sessions"] and res["ok_steps"] > 2 * res["sessions"]
    assert 0.3 < res["oc4"] / res["sessions"] < 0.5
    print(f"\n{res['sessions']} sessions ({res['oc4']} with oc4 parts), {res['calls']} calls, "
          f"{res['refusals']} refused, {res['ok_steps']} successful steps, slowest session "
          f"{res['slowest_s']:.2f} s")


_MISSING_TYPE_PROBE = """
import sys
from ctypes import CDLL, CFUNCTYPE, c_char_p, c_int, c_size_t, c_void_p, c_bool
lib = CDLL(sys.argv[1])
log = CFUNCTYPE(None, c_void_p, c_int, c_char_p, c_char_p)(
    lambda e, s, c, m: print("MSG", s, m.decode(), flush=True))
inst = lib.fmi3InstantiateCoSimulation
inst.restype = c_void_p
inst.argtypes = [c_char_p, c_char_p, c_char_p] + [c_bool] * 4 + [c_void_p, c_size_t, c_void_p,
                                                                  type(log), c_void_p]
c = inst(b"probe", sys.argv[2].encode(), None, 0, 0, 0, 0, None, 0, None, log, None)
for name in sys.argv[3:]:
    f = getattr(lib, name)
    f.restype, f.argtypes = c_int, [c_void_p, c_void_p, c_size_t, c_void_p, c_size_t]
    print("STATUS", name, f(c, None, 1, None, 1), flush=True)
"""


def test_missing_type_with_null_value_references_is_refused(fmi3_fmus, tmp_path):
    """fmi3GetString(instance, NULL, 1, NULL, 1) and the other types the FMU has no variables
    of return fmi3Error with a message (the Float64, Int32 and Boolean functions do), not a
    crash."""
    from fmpy import read_model_description

    fmu = fmi3_fmus[1]
    with zipfile.ZipFile(fmu) as z:
        z.extractall(tmp_path)
    md = read_model_description(str(fmu))
    lib = tmp_path / "binaries" / "x86_64-linux" / f"{md.coSimulation.modelIdentifier}.so"
    names = [f"fmi3{op}{t}" for t in MISSING_TYPES for op in ("Get", "Set")]
    run = subprocess.run([sys.executable, "-c", _MISSING_TYPE_PROBE, str(lib), md.guid, *names],
                         capture_output=True, text=True, timeout=60)
    assert run.returncode == 0, f"exit {run.returncode} after:\n{run.stdout[-2000:]}"
    lines = run.stdout.splitlines()
    assert [line for line in lines if line.startswith("STATUS")] == [
        f"STATUS {n} {ERROR}" for n in names]
    assert [line.split()[1] for line in lines if line.startswith("MSG")] == \
        [str(ERROR)] * len(names)


if __name__ == "__main__":
    result = worker(int(sys.argv[1]), int(sys.argv[2]), sys.argv[3:])
    print(json.dumps(result))
