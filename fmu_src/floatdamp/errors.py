"""Input validation: one error type that names the field and the allowed range."""
from __future__ import annotations

import math


class FloatdampInputError(ValueError):
    """Bad user input. The message names the field, the value and the allowed range."""

    def __init__(self, field: str, value, allowed: str):
        self.field = field
        self.value = value
        self.allowed = allowed
        super().__init__(f"{field} = {value!r} is not allowed: expected {allowed}")


def _as_float(field: str, value) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise FloatdampInputError(field, value, "a real number") from None
    if math.isnan(v):
        raise FloatdampInputError(field, value, "a real number (not NaN)")
    return v


def bound_text(x: float, side: str, digits: int = 4) -> str:
    """``x`` to ``digits`` significant digits rounded towards the allowed side (``"upper"``
    bound: down, ``"lower"``: up), so that the printed limit is itself accepted."""
    if not math.isfinite(x) or x == 0:
        return f"{x:g}"
    q = 10.0 ** (math.floor(math.log10(abs(x))) - digits + 1)
    n = math.floor(x / q) if side == "upper" else math.ceil(x / q)
    while True:
        text = f"{n * q:.{digits + 1}g}"
        v = float(text)
        if (v <= x) if side == "upper" else (v >= x):
            return f"{v:.{digits + 1}g}"
        n += -1 if side == "upper" else 1


def check_range(field: str, value, lo: float = -math.inf, hi: float = math.inf,
                lo_open: bool = False, hi_open: bool = False) -> float:
    """Return ``value`` as float if it lies in the interval, else raise FloatdampInputError."""
    v = _as_float(field, value)
    bad_lo = v <= lo if lo_open else v < lo
    bad_hi = v >= hi if hi_open else v > hi
    if bad_lo or bad_hi or math.isinf(v):
        left = "(" if lo_open or math.isinf(lo) else "["
        right = ")" if hi_open or math.isinf(hi) else "]"
        raise FloatdampInputError(field, value, f"{left}{lo:g}, {hi:g}{right}")
    return v


def check_positive(field: str, value, allow_zero: bool = False) -> float:
    """A finite value > 0 (or >= 0 with ``allow_zero``)."""
    return check_range(field, value, 0.0, math.inf, lo_open=not allow_zero, hi_open=True)


def check_choice(field: str, value, choices) -> str:
    if value not in choices:
        raise FloatdampInputError(field, value, "one of " + ", ".join(map(str, choices)))
    return value
