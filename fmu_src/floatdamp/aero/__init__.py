"""Wind and rotor: the aerodynamic side of the floating turbine co-simulation.

``wind``: hub-height free-stream wind speed (steady, or IEC 61400-1 Kaimal turbulence).
``rotor``: quasi-steady NREL 5 MW rotor (ROSCO's Cp/Ct/Cq surfaces), rigid drivetrain, and the
ROSCO controller called through the Bladed-style DISCON interface.

Both are independent of the platform model: they share only :mod:`floatdamp.errors`,
:mod:`floatdamp.console` (the lock of ROSCO's output redirection) and the
small variable-table type below, so their FMUs bundle just this subpackage. Imports numpy at
module load only (PyConTurb, pandas lazily; ROSCO's library through ctypes at instantiation).

Conventions (once, for the whole subpackage): SI units, radians inside; ``x`` downwind, so the
thrust is positive downwind and ``hub_velocity`` is the hub's velocity along ``+x``; the wind
that the rotor sees is ``wind_speed - hub_velocity``.
"""
from __future__ import annotations

from contextlib import contextmanager
from dataclasses import dataclass
import math

from ..errors import FloatdampInputError, check_range

INF = math.inf


@contextmanager
def fp_warnings_logged(log, what: str):
    """Send numpy's floating-point warnings (divide, overflow, invalid) raised inside the block
    to ``log(text)``, once per kind, instead of Python's warnings, which print on the host's
    standard error. Used by every Python FMU (the turbine FMUs bundle only this subpackage)."""
    import numpy as np

    seen = []

    def note(kind, flag):
        if kind not in seen:
            seen.append(kind)

    try:
        with np.errstate(divide="call", over="call", invalid="call", call=note):
            yield
    finally:
        if seen:
            log(f"numpy reported floating-point {' and '.join(seen)} in {what} (the results "
                "are checked: a non-finite one is refused)")


@dataclass(frozen=True)
class Variable:
    """One FMU variable of the Wind or Rotor5MW FMU.

    ``causality`` is ``"parameter"``, ``"input"`` or ``"output"``; ``type`` ``"Real"`` or
    ``"Integer"``; ``unit`` in FMI notation (``N.m``, ``m/s``); ``min``/``max`` the allowed
    closed range (checked on every set); ``start`` the default.
    """

    name: str
    causality: str
    type: str
    unit: str
    start: float | int
    description: str
    min: float = -INF
    max: float = INF

    @property
    def variability(self) -> str:
        return {"parameter": "fixed"}.get(self.causality, "continuous" if self.type == "Real"
                                          else "discrete")

    def allowed(self) -> str:
        left = "(" if math.isinf(self.min) else "["
        right = ")" if math.isinf(self.max) else "]"
        return f"{left}{self.min:g}, {self.max:g}{right}"

    def check(self, value):
        """``value`` converted to the variable's type; FloatdampInputError if out of range."""
        if self.type == "Integer":
            if isinstance(value, bool) or not float(value).is_integer():
                raise FloatdampInputError(self.name, value, "an integer in " + self.allowed())
            v = int(value)
            if not self.min <= v <= self.max:
                raise FloatdampInputError(self.name, value, "an integer in " + self.allowed())
            return v
        return check_range(self.name, value, self.min, self.max)


class VariableStore:
    """Current values of a variable table, with checked setters (used by both FMUs).

    ``set`` returns an error message instead of raising, keeps the old value on error and
    remembers the error until a good value replaces it, so ``initialize`` can refuse to start.
    """

    def __init__(self, table):
        self.variables = {v.name: v for v in table}
        self.values = {v.name: v.start for v in table}
        self.errors: dict[str, str] = {}

    def set(self, name: str, value) -> str | None:
        var = self.variables.get(name)
        if var is None:
            return f"no variable named {name!r}"
        try:
            self.values[name] = var.check(value)
        except (FloatdampInputError, TypeError, ValueError) as exc:
            msg = str(exc)
            self.errors[name] = msg
            return msg
        self.errors.pop(name, None)
        return None

    def first_error(self) -> str | None:
        return next(iter(self.errors.values()), None)
