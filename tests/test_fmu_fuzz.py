"""Seeded fuzzing of the FMUs as a hostile FMI host would drive them.

Each session instantiates one FMU (sometimes with a wrong GUID or as model exchange) and
makes 5-40 random FMI calls: the life-cycle calls in any order, get/set of every type with
valid, wrong-type and unknown value references, values from the table's range, its edges
and beyond (+-1.7e308, inf, NaN, denormals), steps of any size at the right or a wrong
communication point, FMU states got, set, freed, serialised, deserialised, corrupted
(flipped bytes, truncated, extended, foreign, random), NULL arrays and pointers, unknown log
categories. The invariants, checked after every call:

* the status is fmi2OK, fmi2Warning, fmi2Discard or fmi2Error: never fmi2Fatal;
* every non-OK status (and every refused fmi2Instantiate) comes with a log message, with
  logging on or off;
* after an OK call that changes the state, every Real variable reads OK and finite;
* no crash, no hang (each batch of sessions is a subprocess with a timeout; the worker
  names the session it starts, so a crash points at its seed); a huge finite step (1e4 s to
  1.7e308 s, beyond every FMU's stated bound) is refused within a second;
* nothing on the host's standard error from numpy (its warnings go to the FMI logger);
* native FMUs: a call with a freed instance, and a second fmi2FreeInstance, return fmi2Error
  or do nothing (no crash, no fmi2OK).

The platform FMUs (native and Python) and the turbine FMUs (Python Rotor5MW and Wind, each
1,000 sessions; the native Wind in test_native_wind.py) are fuzzed by the same session
generator; the FMI 3.0 FMUs by test_fmi3_fuzz.py.

About 40 % of the sessions that initialise normally switch on parts of the ``oc4`` model
first (any subset of Cummins radiation, Morison drag, MoorDyn mooring, ballast
compensation, the nonlinear path), so the radiation memory, the held drag load and the
MoorDyn lines (their library, rollback and serialised state) are fuzzed too.

The native FMUs are also fuzzed built with ``-fsanitize=address,undefined`` (and
``-fno-sanitize-recover``), where any report aborts the worker
(``test_fmu_fuzz_sanitized.py``); the turbine FMUs in ``test_fmu_fuzz_turbine.py``.

Run a worker by hand: ``python tests/test_fmu_fuzz.py <first seed> <sessions> FMU...``.
"""
from __future__ import annotations

import json
import math
import random
import subprocess
import sys
import time
import zipfile
from pathlib import Path

import pytest

SESSIONS = 1002  # per FMU kind, spread over the three configurations
WORKERS = 2
CALL_HANG_S = 60.0  # one FMI call longer than this counts as a hang
SEED = 20261216

OK, WARNING, DISCARD, ERROR, FATAL = range(5)
SPECIAL = (0.0, -0.0, 1.0, -1.0, 0.5, 2.0, 5e-324, -5e-324, 1e-300, 1e-13, 1e20, -1e20,
           1e300, -1e300, 1.7e308, -1.7e308, math.inf, -math.inf, math.nan)
CATEGORIES = ("logStatusError", "logStatusDiscard", "logStatusWarning", "logStatusFatal",
              "logAll", "noSuchCategory")


# ---------------------------------------------------------------------- worker
_MESSAGES: list[tuple[int, str]] = []  # (status, text) logged since the last check


def _record(status, text):
    _MESSAGES.append((status, text))


class Binding:
    """The FMI 2.0 co-simulation functions of one FMU through ctypes, returning raw statuses
    (no exceptions), with a logger that records every message."""

    def __init__(self, fmu: Path, workdir: Path):
        from ctypes import CDLL, POINTER, c_char_p, c_double, c_int, c_size_t, c_uint, c_void_p

        from fmpy import read_model_description

        self.md = read_model_description(str(fmu))
        self.name = self.md.coSimulation.modelIdentifier
        root = workdir / self.name
        with zipfile.ZipFile(fmu) as z:
            z.extractall(root)
        self.resources = (root / "resources").as_uri().encode()
        self.lib = CDLL(str(root / "binaries" / "linux64" / f"{self.name}.so"))
        self.vars = self.md.modelVariables
        self.python = (root / "binaries" / "linux64" / f"{self.name}_pythonfmu.so").exists()
        self.vr = {v.name: v for v in self.vars}
        self.by_type = {t: [v for v in self.vars if v.type == t]
                        for t in ("Real", "Integer", "Boolean", "String")}
        # fmpy's logger proxy has one target per process: the harness's, which hands every
        # message to this module's sink (a logger of our own would dangle when a binding dies)
        from floatdamp.harness.evaluation import fmu_runner

        self.messages = _MESSAGES
        if _record not in fmu_runner._SINKS:
            fmu_runner._SINKS.append(_record)
        self.cbs = fmu_runner._callbacks()

        vr_p, st_p = POINTER(c_uint), POINTER(c_void_p)

        def fn(name, restype, *args):
            f = getattr(self.lib, name)
            f.restype, f.argtypes = restype, list(args)
            return f

        C = c_void_p
        self.instantiate = fn("fmi2Instantiate", c_void_p, c_char_p, c_int, c_char_p, c_char_p,
                              c_void_p, c_int, c_int)
        self.free_instance = fn("fmi2FreeInstance", None, C)
        self.setup = fn("fmi2SetupExperiment", c_int, C, c_int, c_double, c_double, c_int,
                        c_double)
        self.enter = fn("fmi2EnterInitializationMode", c_int, C)
        self.exit = fn("fmi2ExitInitializationMode", c_int, C)
        self.terminate = fn("fmi2Terminate", c_int, C)
        self.reset = fn("fmi2Reset", c_int, C)
        self.set_logging = fn("fmi2SetDebugLogging", c_int, C, c_int, c_size_t, POINTER(c_char_p))
        self.get = {t: fn(f"fmi2Get{t}", c_int, C, vr_p, c_size_t, c_void_p)
                    for t in ("Real", "Integer", "Boolean", "String")}
        self.set = {t: fn(f"fmi2Set{t}", c_int, C, vr_p, c_size_t, c_void_p)
                    for t in ("Real", "Integer", "Boolean", "String")}
        self.do_step = fn("fmi2DoStep", c_int, C, c_double, c_double, c_int)
        self.cancel = fn("fmi2CancelStep", c_int, C)
        self.get_state = fn("fmi2GetFMUstate", c_int, C, st_p)
        self.set_state = fn("fmi2SetFMUstate", c_int, C, c_void_p)
        self.free_state = fn("fmi2FreeFMUstate", c_int, C, st_p)
        self.state_size = fn("fmi2SerializedFMUstateSize", c_int, C, c_void_p, POINTER(c_size_t))
        self.serialize = fn("fmi2SerializeFMUstate", c_int, C, c_void_p, c_char_p, c_size_t)
        self.deserialize = fn("fmi2DeSerializeFMUstate", c_int, C, c_char_p, c_size_t, st_p)
        self.real_status = fn("fmi2GetRealStatus", c_int, C, c_int, POINTER(c_double))
        self.bool_status = fn("fmi2GetBooleanStatus", c_int, C, c_int, POINTER(c_int))
        self.status = fn("fmi2GetStatus", c_int, C, c_int, POINTER(c_int))


def oc4_switches(mooring: int):
    """(name, value, probability) of the oc4 model's switches a session turns on."""
    return (("radiation_model", 1, 0.5), ("mooring_model", mooring, 0.35),
            ("viscous_drag", 1, 0.5), ("ballast_compensation", 1, 0.4), ("nonlinear", 1, 0.2))


def _value(rng, var, hostility):
    """A Real value for ``var``: plausible, or (with probability ``hostility``) anything from
    the table's edges to +-1.7e308, inf and NaN."""
    r = rng.random() if rng.random() < hostility else 0.55 * rng.random()
    start = float(var.start) if var.start is not None else 0.0
    lo = float(var.min) if var.min is not None else None
    hi = float(var.max) if var.max is not None else None
    if var.causality == "input" and r < 0.55:
        return rng.gauss(0.0, 1.0) * rng.choice((1e5, 1e6, 1e8))
    if r < 0.3:
        return start
    if r < 0.55:
        if lo is not None and hi is not None:
            return rng.uniform(lo, hi)
        scale = abs(start) or 1.0
        return start + rng.gauss(0.0, 1.0) * scale * rng.choice((0.01, 0.5, 3.0))
    if r < 0.65 and (lo is not None or hi is not None):
        return rng.choice([x for x in (lo, hi) if x is not None])
    if r < 0.85:
        return rng.choice(SPECIAL)
    return rng.choice((-1, 1)) * 10.0 ** rng.uniform(-320, 308)


def _step_size(rng, huge_allowed, hostility):
    r = rng.random() if rng.random() < hostility else 0.7 * rng.random()
    if r < 0.45:
        return 0.01
    if r < 0.6:
        return rng.choice((0.05, 0.1, 0.37))
    if r < 0.7:
        return rng.choice((1.0, 3.0))
    if r < 0.78:
        return rng.choice((1e-13, 1e-15, 1e-300, 5e-324))
    if r < 0.9:
        return rng.choice((0.0, -0.01, math.nan, math.inf, -math.inf))
    if r < 0.94:
        return 10.0 ** rng.uniform(-6, 0.5)
    if r < 0.97 or not huge_allowed:  # huge finite steps, beyond every FMU's bound
        return rng.choice((1e4, 1e6, 1e300, 1.7e308, 10.0 ** rng.uniform(3, 308)))
    return rng.choice((30.0, 1e6))


class Session:
    """One random session on one FMU; collects invariant violations in ``problems``."""

    def __init__(self, b: Binding, rng: random.Random, bank: list, huge_allowed: bool):
        self.b, self.rng, self.bank, self.huge = b, rng, bank, huge_allowed
        self.problems: list[str] = []
        self.calls = self.refusals = self.ok_steps = 0
        self.c = None
        self.live: list[int] = []   # FMU-state pointers this instance handed out
        self.stale: list[int] = []  # freed ones
        self.t = 0.0                # the host's clock
        self.saved_t = {}           # state pointer -> time at getFMUstate
        self.hostility = rng.choice((0.05, 0.3, 1.0))  # share of hostile choices

    # -- helpers
    def check(self, what, status, changed=False):
        self.calls += 1
        b = self.b
        if status not in (OK, WARNING, DISCARD, ERROR):
            self.problems.append(f"{what}: status {status}")
        if status not in (OK, WARNING):
            self.refusals += 1
            if not b.messages:
                self.problems.append(f"{what}: status {status} without a log message")
        if status == OK and changed:
            self.audit(what)
        b.messages.clear()
        return status

    def audit(self, after):
        from ctypes import c_double, c_uint

        reals = self.b.by_type["Real"]
        vr = (c_uint * len(reals))(*[v.valueReference for v in reals])
        val = (c_double * len(reals))()
        st = self.b.get["Real"](self.c, vr, len(reals), val)
        self.calls += 1
        if st != OK:
            self.problems.append(f"after {after}: getReal of all Reals gave status {st}")
        elif not all(math.isfinite(x) for x in val):
            bad = [v.name for v, x in zip(reals, val) if not math.isfinite(x)]
            self.problems.append(f"after {after}: non-finite {bad} with fmi2OK")
        self.b.messages.clear()

    def refs(self, kind):
        """(vr array, n, the variables or None): mostly valid, sometimes wrong or NULL."""
        from ctypes import c_uint

        rng, b = self.rng, self.b
        pool = b.by_type[kind]
        r = rng.random() if rng.random() < self.hostility else 0.0
        if r < 0.8 and pool:
            chosen = [rng.choice(pool) for _ in range(rng.randint(1, 4))]
            vrs = [v.valueReference for v in chosen]
        elif r < 0.95:
            chosen = None
            vrs = [rng.choice((rng.randrange(len(b.vars)), len(b.vars), len(b.vars) + 7,
                               2 ** 32 - 1)) for _ in range(rng.randint(1, 3))]
        else:
            return None, rng.randint(1, 3), None
        return (c_uint * len(vrs))(*vrs), len(vrs), chosen

    # -- the session
    def run(self):
        rng, b = self.rng, self.b
        kind = 0 if rng.random() < 0.04 else 1
        guid = self.b.md.guid.encode()
        if rng.random() < 0.04:
            guid = b"{bad-guid}" if rng.random() < 0.5 else guid[:-2]
        logging_on = rng.random() < 0.5
        self.c = b.instantiate(f"fuzz{rng.randrange(10**6)}".encode(), kind, guid, b.resources,
                               self._cbs(), 0, int(logging_on))
        should_fail = kind != 1 or guid != self.b.md.guid.encode()
        self.calls += 1
        if should_fail:
            if self.c:
                self.problems.append("instantiate accepted a wrong GUID or model exchange")
            elif not b.messages:
                self.problems.append("a refused instantiate without a log message")
            b.messages.clear()
            if self.c:
                b.free_instance(self.c)
            return
        if not self.c:
            self.problems.append(f"instantiate failed: {b.messages}")
            return
        b.messages.clear()
        ops = [self.op_setup, self.op_enter, self.op_exit, self.op_step, self.op_step,
               self.op_step, self.op_step, self.op_set, self.op_set, self.op_set, self.op_get,
               self.op_get, self.op_get_state, self.op_set_state, self.op_free_state,
               self.op_serialize, self.op_deserialize, self.op_terminate, self.op_reset,
               self.op_logging, self.op_status]
        ops.append(self.op_models)
        if rng.random() < 0.7:  # most sessions start with the usual sequence
            self.op_setup(normal=True)
            self.op_enter()
            if rng.random() < 0.4:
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
        if rng.random() < 0.3:  # every kind refuses a freed instance (native list, guard)
            self.op_freed()

    def op_freed(self):
        """Calls with the instance just freed: refused (no logger is left to tell), never OK."""
        from ctypes import c_double, c_uint

        b = self.b
        real = b.by_type["Real"][0].valueReference
        for what, call in (("doStep", lambda: b.do_step(self.c, self.t, 0.01, 1)),
                           ("getReal", lambda: b.get["Real"](self.c, (c_uint * 1)(real), 1,
                                                             (c_double * 1)())),
                           ("terminate", lambda: b.terminate(self.c))):
            st = call()
            self.calls += 1
            if st != ERROR:
                self.problems.append(f"{what} on a freed instance: status {st}")
        b.free_instance(self.c)  # a second free does nothing
        b.messages.clear()

    def _cbs(self):
        from ctypes import byref

        return byref(self.b.cbs)

    def op_setup(self, normal=False):
        rng = self.rng
        start = 0.0 if normal or rng.random() < 0.6 else rng.choice(
            (1.5, -3.0, 1e9, math.nan, math.inf))
        stop_defined = rng.random() < 0.3
        stop = rng.choice((250.0, start - 1.0, math.nan))
        st = self.check("setupExperiment", self.b.setup(self.c, rng.random() < 0.2,
                                                        rng.choice((1e-6, 0.0, -1.0)), start,
                                                        stop_defined, stop))
        if st == OK:
            self.t = start

    def op_enter(self):
        self.check("enterInitializationMode", self.b.enter(self.c))

    def op_exit(self):
        self.check("exitInitializationMode", self.b.exit(self.c), changed=True)

    def op_terminate(self):
        self.check("terminate", self.b.terminate(self.c))

    def op_reset(self):
        if self.check("reset", self.b.reset(self.c)) == OK:
            self.t = 0.0

    def op_step(self):
        rng = self.rng
        dt = _step_size(rng, self.huge, self.hostility)
        t = self.t if rng.random() > 0.12 * self.hostility else rng.choice(
            (self.t + 1.0, self.t - 0.5, math.nan, math.inf, 0.0))
        t0 = time.perf_counter()
        st = self.check(f"doStep({t!r}, {dt!r})", self.b.do_step(self.c, t, dt, 1),
                        changed=True)
        took = time.perf_counter() - t0
        # A hang, not a slow call: a step's work is bounded by MAX_SUBSTEPS, and a stiff
        # nonlinear case (c = 4.7e11 N s/m, doStep 3 s) reaches that bound in 5 s under
        # ASan here and in 10.6 s on a CI machine. A huge step is refused before any work.
        if took > CALL_HANG_S or (dt >= 1e3 and took > 1.0):
            self.problems.append(f"doStep({t!r}, {dt!r}) took {took:.1f} s")
        if st == OK:
            self.t = t + dt
            self.ok_steps += 1

    def op_set(self):
        from ctypes import c_double, c_int

        rng = self.rng
        kind = rng.choices(("Real", "Integer", "Boolean", "String"), (70, 12, 12, 6))[0]
        if rng.random() > self.hostility:
            kind = "Real"
        vr, n, chosen = self.refs(kind)
        if kind == "Real":
            vals = [_value(rng, v, self.hostility) for v in chosen] if chosen else [
                rng.choice(SPECIAL) for _ in range(n)]
            arr = (c_double * n)(*vals)
        elif kind == "Integer":
            arr = (c_int * n)(*[rng.choice((0, 1, 2, 3, -1, 2 ** 31 - 1, -2 ** 31))
                                for _ in range(n)])
        elif kind == "Boolean":
            arr = (c_int * n)(*[rng.choice((0, 1, 1, 0, 2, -1)) for _ in range(n)])
        else:
            arr = (c_int * n)()  # no String variables: the FMU must refuse before reading
        if rng.random() < 0.03:
            arr = None
        self.check(f"set{kind}", self.b.set[kind](self.c, vr, n, arr), changed=True)

    def op_models(self):
        """Valid switches of the oc4 model, any subset (MoorDyn or the catenary in about a
        third)."""
        from ctypes import c_int, c_uint

        rng, b = self.rng, self.b
        chosen = {"Integer": [], "Boolean": []}
        mooring = 2 if rng.random() < 0.5 else 3
        for name, value, p in oc4_switches(mooring):
            var = b.vr.get(name)
            if var is not None and rng.random() < p:
                chosen[var.type].append((var.valueReference, value))
        for kind, pairs in chosen.items():
            if pairs:
                vr = (c_uint * len(pairs))(*[v for v, _ in pairs])
                arr = (c_int * len(pairs))(*[x for _, x in pairs])
                self.check(f"set{kind} (model switches)", b.set[kind](self.c, vr, len(pairs), arr),
                           changed=True)

    def op_get(self):
        from ctypes import c_double, c_int, c_void_p

        rng = self.rng
        kind = rng.choices(("Real", "Integer", "Boolean", "String"), (60, 15, 15, 10))[0]
        vr, n, chosen = self.refs(kind)
        arr = ((c_double if kind == "Real" else c_void_p if kind == "String" else c_int) * n)()
        if rng.random() < 0.03:
            arr = None
        st = self.check(f"get{kind}", self.b.get[kind](self.c, vr, n, arr))
        if st == OK and kind == "Real" and arr is not None and not all(
                math.isfinite(x) for x in arr):
            self.problems.append("getReal returned a non-finite value with fmi2OK")

    def _pointer(self):
        """An FMU-state pointer: own live, stale, NULL or made up."""
        rng = self.rng
        r = rng.random()
        if r < 0.7 and self.live:
            return rng.choice(self.live)
        if r < 0.85 and self.stale:
            return rng.choice(self.stale)
        return rng.choice((None, 0x10, 0xDEADBEEF))

    def op_get_state(self):
        from ctypes import byref, c_void_p

        rng = self.rng
        reuse = rng.random() < 0.2 and self.live
        p = c_void_p(rng.choice(self.live) if reuse else None)
        st = self.check("getFMUstate", self.b.get_state(self.c, byref(p)) if rng.random() > 0.02
                        else self.b.get_state(self.c, None))
        if st == OK and p.value:
            if p.value not in self.live:
                self.live.append(p.value)
            if p.value in self.stale:
                self.stale.remove(p.value)
            self.saved_t[p.value] = self.t

    def op_set_state(self):
        from ctypes import byref, c_double

        p = self._pointer()
        st = self.check("setFMUstate", self.b.set_state(self.c, p), changed=True)
        if st == OK:
            t = c_double()
            if self.b.real_status(self.c, 2, byref(t)) == OK:  # fmi2LastSuccessfulTime
                self.t = t.value
            self.b.messages.clear()

    def _free(self, p):
        from ctypes import byref, c_void_p

        q = c_void_p(p)
        if self.check("freeFMUstate", self.b.free_state(self.c, byref(q))) == OK and p:
            if p in self.live:
                self.live.remove(p)
                self.stale.append(p)

    def op_free_state(self):
        self._free(self._pointer())

    def op_serialize(self):
        from ctypes import byref, c_size_t, create_string_buffer

        rng = self.rng
        p = self._pointer()
        size = c_size_t()
        st = self.check("serializedFMUstateSize", self.b.state_size(self.c, p, byref(size)))
        if st != OK:
            return
        n = size.value if rng.random() < 0.9 else max(0, size.value + rng.choice((-1, 1, 100)))
        buf = create_string_buffer(max(n, 1))
        if self.check("serializeFMUstate", self.b.serialize(self.c, p, buf, n)) == OK:
            self.bank.append(buf.raw[:n])
            del self.bank[:-40]

    def op_deserialize(self):
        from ctypes import byref, c_void_p

        rng = self.rng
        blob = rng.choice(self.bank) if self.bank and rng.random() < 0.9 else bytes(
            rng.randrange(256) for _ in range(rng.randint(0, 600)))
        r = rng.random()
        if r < 0.35:
            blob = bytearray(blob)
            for _ in range(rng.randint(1, 3)):
                if blob:
                    blob[rng.randrange(len(blob))] ^= 1 << rng.randrange(8)
            blob = bytes(blob)
        elif r < 0.45:
            blob = blob[:rng.randrange(len(blob) + 1)]
        elif r < 0.55:
            blob = blob + bytes(rng.randrange(256) for _ in range(rng.randint(1, 9)))
        p = c_void_p()
        st = self.check("deSerializeFMUstate", self.b.deserialize(self.c, blob, len(blob),
                                                                  byref(p)))
        if st == OK and p.value:
            self.live.append(p.value)
            if p.value in self.stale:
                self.stale.remove(p.value)

    def op_logging(self):
        from ctypes import c_char_p

        rng = self.rng
        cats = [rng.choice(CATEGORIES).encode() for _ in range(rng.randint(0, 2))]
        arr = (c_char_p * len(cats))(*cats) if cats else None
        self.check("setDebugLogging", self.b.set_logging(self.c, rng.random() < 0.5, len(cats),
                                                         arr))

    def op_status(self):
        from ctypes import byref, c_double, c_int

        rng = self.rng
        r = rng.random()
        if r < 0.4:
            v = c_double()
            self.check("getRealStatus", self.b.real_status(self.c, rng.choice((2, 0, 7)),
                                                           byref(v)))
        elif r < 0.7:
            v = c_int()
            self.check("getBooleanStatus", self.b.bool_status(self.c, rng.choice((3, 1)),
                                                              byref(v)))
        elif r < 0.85:
            v = c_int()
            self.check("getStatus", self.b.status(self.c, 0, byref(v)))
        else:
            self.check("cancelStep", self.b.cancel(self.c))


def worker(first_seed: int, n: int, fmus: list[str]) -> dict:
    """Run sessions first_seed .. first_seed + n - 1, cycling over the FMUs."""
    import tempfile

    with tempfile.TemporaryDirectory(prefix="fmufuzz_") as tmp:
        bindings = [Binding(Path(f), Path(tmp)) for f in fmus]
        bank: list[bytes] = []
        summary = {"sessions": 0, "calls": 0, "refusals": 0, "ok_steps": 0, "problems": [],
                   "slowest_s": 0.0}
        for seed in range(first_seed, first_seed + n):
            print(f"START {seed}", flush=True)
            rng = random.Random(seed)
            b = bindings[seed % len(bindings)]
            s = Session(b, rng, bank, huge_allowed=seed % 100 == 0)
            t0 = time.perf_counter()
            s.run()
            summary["slowest_s"] = max(summary["slowest_s"], time.perf_counter() - t0)
            summary["sessions"] += 1
            summary["calls"] += s.calls
            summary["refusals"] += s.refusals
            summary["ok_steps"] += s.ok_steps
            summary["problems"] += [f"seed {seed} ({b.name}): {p}" for p in s.problems]
        return summary


# ---------------------------------------------------------------------- test side
def _run_batches(fmus, sessions, env=None, timeout=150, script=__file__, seed=SEED):
    """Run the sessions in WORKERS parallel subprocesses of ``script``'s worker (this file's,
    or another fuzz file's with the same command line and summary); returns the merged
    summary (its counts summed, whatever counts the worker reports)."""
    per = -(-sessions // WORKERS)
    procs = []
    for w in range(WORKERS):
        first = seed + w * per
        n = min(per, sessions - w * per)
        procs.append((first, subprocess.Popen(
            ["nice", sys.executable, str(script), str(first), str(n), *map(str, fmus)],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)))
    total = {"sessions": 0, "calls": 0, "refusals": 0, "ok_steps": 0, "problems": [],
             "slowest_s": 0.0}
    for first, proc in procs:
        try:
            out, err = proc.communicate(timeout=timeout)
        except subprocess.TimeoutExpired:
            proc.kill()
            out, err = proc.communicate()
            started = [line for line in out.splitlines() if line.startswith("START")]
            pytest.fail(f"worker from seed {first} hung in session "
                        f"{started[-1] if started else '?'}")
        lines = out.splitlines()
        if proc.returncode != 0 or not lines or not lines[-1].startswith("{"):
            started = [line for line in lines if line.startswith("START")]
            pytest.fail(f"worker from seed {first} crashed (exit {proc.returncode}) in "
                        f"{started[-1] if started else 'startup'}:\n{err[-3000:]}")
        res = json.loads(lines[-1])
        for key, value in res.items():
            if isinstance(value, int):
                total[key] = total.get(key, 0) + value
        total["problems"] += res["problems"]
        total["slowest_s"] = max(total["slowest_s"], res["slowest_s"])
        assert "runtime error" not in err and "AddressSanitizer" not in err, err[-3000:]
        assert "RuntimeWarning" not in err, err[-3000:]  # numpy's warnings: the FMI logger
    return total


def _assert_clean(res, sessions):
    assert res["sessions"] == sessions
    assert res["problems"] == [], "\n".join(res["problems"][:30])
    # the fuzzer reaches both the refusal paths and real stepping
    assert res["refusals"] > res["sessions"] and res["ok_steps"] > 2 * res["sessions"]
    print(f"\n{res['sessions']} sessions, {res['calls']} calls, {res['refusals']} refused, "
          f"{res['ok_steps']} successful steps, slowest session {res['slowest_s']:.2f} s")


def test_native_fmus_survive_random_sessions(native_dir):
    fmus = sorted(native_dir.glob("Semisub*.fmu"))
    _assert_clean(_run_batches(fmus, SESSIONS), SESSIONS)


def test_python_fmus_survive_random_sessions(fmu_dir):
    # the same session generator and number of sessions as the native FMUs
    fmus = sorted(fmu_dir.glob("Semisub*.fmu"))
    _assert_clean(_run_batches(fmus, SESSIONS), SESSIONS)


if __name__ == "__main__":
    result = worker(int(sys.argv[1]), int(sys.argv[2]), sys.argv[3:])
    print(json.dumps(result))
