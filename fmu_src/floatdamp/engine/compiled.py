"""The compiled engine in this process: one instance of a native FMU's binary, called through
ctypes with FMI 2.0 calls. The Python FMUs step through it.

A Python FMU carries the native FMU of its network and hydro data, unpacked (its
``modelDescription.xml``, ``binaries/`` and ``resources/``), in its core copy; each Python
instance holds one :class:`CompiledInstance` of that binary and hands every value, step and
FMU state to it, so that the Python and the native FMUs are one engine (fmu_src/native).
Only the standard library is needed here.

Messages: the binary's frame (frame.c) calls the host's logger as
``logger(env, name, status, category, "%s", message)``. The one variadic argument is a
pointer, which the x86-64 (System V, Windows) and AArch64 Linux calling conventions pass as a
fixed one, so a callback with six fixed arguments receives it.
"""
from __future__ import annotations

import ctypes as ct
import sys
import weakref
from pathlib import Path
from xml.etree import ElementTree

OK, WARNING, DISCARD, ERROR, FATAL = 0, 1, 2, 3, 4
_LOGGER = ct.CFUNCTYPE(None, ct.c_void_p, ct.c_char_p, ct.c_int, ct.c_char_p, ct.c_char_p,
                       ct.c_char_p)
_ALLOC = ct.CFUNCTYPE(ct.c_void_p, ct.c_size_t, ct.c_size_t)
_FREE = ct.CFUNCTYPE(None, ct.c_void_p)


class _Callbacks(ct.Structure):
    _fields_ = [("logger", _LOGGER), ("allocateMemory", _ALLOC), ("freeMemory", _FREE),
                ("stepFinished", ct.c_void_p), ("componentEnvironment", ct.c_void_p)]


def _libc():
    return ct.CDLL("msvcrt") if sys.platform == "win32" else ct.CDLL(None)


def binary_folder() -> str:
    return "win64" if sys.platform == "win32" else "linux64"


class CompiledInstance:
    """One instance of the native FMU unpacked in ``folder``.

    Args:
        folder: the FMU's unpacked root (``modelDescription.xml``, ``binaries/``,
            ``resources/``).
        instance_name: the FMI instance name.
        log: a bound method ``log(status, text)`` for each message of the binary (held
            weakly).
    """

    def __init__(self, folder, instance_name: str, log):
        folder = Path(folder)
        root = ElementTree.parse(folder / "modelDescription.xml").getroot()
        self.identifier = root.find("CoSimulation").get("modelIdentifier")
        self.guid = root.get("guid")
        self.vr = {v.get("name"): int(v.get("valueReference"))
                   for v in root.iter("ScalarVariable")}
        suffix = ".dll" if sys.platform == "win32" else ".so"
        self._dll = ct.CDLL(str(folder / "binaries" / binary_folder() / (self.identifier +
                                                                           suffix)))
        self._bind()
        self._gets = {}
        libc = _libc()
        # the logger holds its receiver weakly: no reference cycle keeps an instance (and
        # its binary's memory) alive after its owner is gone
        self._cb = _Callbacks(_LOGGER(_deliverer(weakref.WeakMethod(log))),
                              ct.cast(libc.calloc, _ALLOC), ct.cast(libc.free, _FREE), None,
                              None)
        uri = (folder / "resources").resolve().as_uri()
        # every message to log: what reaches the host is its FMU's own logging's choice
        self._c = self._dll.fmi2Instantiate(instance_name.encode(), 1, self.guid.encode(),
                                            uri.encode(), ct.byref(self._cb), 0, 1)
        if not self._c:
            raise RuntimeError(f"{self.identifier}: fmi2Instantiate failed")
        # the callbacks stay alive until the instance is freed (the frame keeps their copy)
        self._free = weakref.finalize(self, _free_instance, self._dll, self._c, self._cb)

    def _bind(self):
        d, V, S, D, I_, B = (self._dll, ct.c_void_p, ct.c_size_t, ct.c_double, ct.c_int,
                             ct.c_int)
        vrs = ct.POINTER(ct.c_uint)
        sig = {"fmi2Instantiate": (V, [ct.c_char_p, I_, ct.c_char_p, ct.c_char_p, V, B, B]),
               "fmi2FreeInstance": (None, [V]),
               "fmi2SetupExperiment": (I_, [V, B, D, D, B, D]),
               "fmi2EnterInitializationMode": (I_, [V]),
               "fmi2ExitInitializationMode": (I_, [V]),
               "fmi2Terminate": (I_, [V]),
               "fmi2DoStep": (I_, [V, D, D, B]),
               "fmi2GetReal": (I_, [V, vrs, S, ct.POINTER(ct.c_double)]),
               "fmi2GetInteger": (I_, [V, vrs, S, ct.POINTER(ct.c_int)]),
               "fmi2GetBoolean": (I_, [V, vrs, S, ct.POINTER(ct.c_int)]),
               "fmi2SetReal": (I_, [V, vrs, S, ct.POINTER(ct.c_double)]),
               "fmi2SetInteger": (I_, [V, vrs, S, ct.POINTER(ct.c_int)]),
               "fmi2SetBoolean": (I_, [V, vrs, S, ct.POINTER(ct.c_int)]),
               "fmi2GetFMUstate": (I_, [V, ct.POINTER(V)]),
               "fmi2SetFMUstate": (I_, [V, V]),
               "fmi2FreeFMUstate": (I_, [V, ct.POINTER(V)]),
               "fmi2SerializedFMUstateSize": (I_, [V, V, ct.POINTER(S)]),
               "fmi2SerializeFMUstate": (I_, [V, V, ct.c_char_p, S]),
               "fmi2DeSerializeFMUstate": (I_, [V, ct.c_char_p, S, ct.POINTER(V)])}
        for name, (res, args) in sig.items():
            fn = getattr(d, name)
            fn.restype, fn.argtypes = res, args

    # ---------------------------------------------------------------- FMI calls
    def setup_experiment(self, start: float) -> int:
        return self._dll.fmi2SetupExperiment(self._c, 0, 0.0, float(start), 0, 0.0)

    def enter_initialization(self) -> int:
        return self._dll.fmi2EnterInitializationMode(self._c)

    def exit_initialization(self) -> int:
        return self._dll.fmi2ExitInitializationMode(self._c)

    def do_step(self, t: float, dt: float) -> int:
        return self._dll.fmi2DoStep(self._c, t, dt, 1)

    def terminate(self) -> int:
        return self._dll.fmi2Terminate(self._c)

    def get(self, kind: str, vrs) -> tuple[int, list]:
        """(status, values) of the variables ``vrs`` of FMI type ``kind``."""
        key = (kind, tuple(vrs))
        call = self._gets.get(key)
        if call is None:  # a host reads the same outputs every step: their arrays are kept
            n = len(vrs)
            ctype = ct.c_double if kind == "Real" else ct.c_int
            call = self._gets[key] = (getattr(self._dll, f"fmi2Get{kind}"),
                                      (ct.c_uint * max(n, 1))(*vrs), n, (ctype * max(n, 1))())
        fn, c_vrs, n, out = call
        return fn(self._c, c_vrs, n, out), out[:n]

    def set(self, kind: str, vrs, values) -> int:
        n = len(vrs)
        ctype = ct.c_double if kind == "Real" else ct.c_int
        return getattr(self._dll, f"fmi2Set{kind}")(self._c, (ct.c_uint * max(n, 1))(*vrs), n,
                                                    (ctype * max(n, 1))(*values))

    # ---------------------------------------------------------------- FMU states
    def serialized_state(self) -> bytes | None:
        """The instance's state, serialised by the binary (None if it refused)."""
        state = ct.c_void_p()
        if self._dll.fmi2GetFMUstate(self._c, ct.byref(state)) > WARNING:
            return None
        try:
            size = ct.c_size_t()
            if self._dll.fmi2SerializedFMUstateSize(self._c, state, ct.byref(size)) > WARNING:
                return None
            buf = ct.create_string_buffer(size.value)
            if self._dll.fmi2SerializeFMUstate(self._c, state, buf, size) > WARNING:
                return None
            return buf.raw[:size.value]
        finally:
            self._dll.fmi2FreeFMUstate(self._c, ct.byref(state))

    def restore(self, blob: bytes) -> int:
        """Set the serialised state ``blob`` (the binary validates it)."""
        state = ct.c_void_p()
        st = self._dll.fmi2DeSerializeFMUstate(self._c, blob, len(blob), ct.byref(state))
        if st > WARNING:
            return st
        try:
            return self._dll.fmi2SetFMUstate(self._c, state)
        finally:
            self._dll.fmi2FreeFMUstate(self._c, ct.byref(state))

    def close(self) -> None:
        self._free()


def _deliverer(receiver):
    """The binary's logger: each message to ``receiver()(status, text)`` while it lives."""
    def deliver(env, name, status, category, fmt, message):
        try:
            log = receiver()
            if log is not None:
                log(int(status), (message or b"").decode("utf-8", "replace"))
        except Exception:  # nothing may unwind into the C frame
            pass
    return deliver


def _free_instance(dll, component, callbacks) -> None:
    dll.fmi2FreeInstance(component)


def engine_folder(package_dir) -> Path:
    """Where a Python FMU's package carries its native FMU, unpacked (``floatdamp build``
    puts it there)."""
    return Path(package_dir) / "engine" / "native"


def declared_variables(folder) -> list[dict]:
    """The variables of the native FMU unpacked in ``folder``, in value-reference order, as
    its ``modelDescription.xml`` declares them: ``name``, ``causality``, ``variability``,
    ``description``, ``type`` (``Real``, ``Integer`` or ``Boolean``), ``start`` (a Python
    value; None for a calculated output) and the type element's other attributes as text
    (``unit``, ``min``, ``max``)."""
    root = ElementTree.parse(Path(folder) / "modelDescription.xml").getroot()
    parse = {"Real": float, "Integer": int, "Boolean": lambda s: s == "true"}
    out = []
    for v in sorted(root.iter("ScalarVariable"), key=lambda v: int(v.get("valueReference"))):
        kind = next(iter(v))
        attrs = dict(kind.attrib)
        start = attrs.pop("start", None)
        out.append({"name": v.get("name"), "causality": v.get("causality"),
                    "variability": v.get("variability"), "description": v.get("description"),
                    "type": kind.tag, "start": None if start is None else parse[kind.tag](start),
                    "extra": attrs})
    return out
