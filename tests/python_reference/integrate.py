"""The Python reference of the adaptive Dormand-Prince 5(4) integration over one
communication interval (the engine's ``fd_dopri5`` in ``fmu_src/native/kernels.c``). Inputs
are held constant over the interval (zero-order hold).
"""
from __future__ import annotations

import math

import numpy as np

# Dormand-Prince 5(4) tableau
_C = np.array([0.0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1.0, 1.0])
_A = [
    [],
    [1 / 5],
    [3 / 40, 9 / 40],
    [44 / 45, -56 / 15, 32 / 9],
    [19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729],
    [9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656],
    [35 / 384, 0.0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84],
]
_B5 = np.array([35 / 384, 0.0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84, 0.0])
_B4 = np.array([5179 / 57600, 0.0, 7571 / 16695, 393 / 640, -92097 / 339200, 187 / 2100,
                1 / 40])
_E = _B5 - _B4
# The tableau as matrices for the stage sums: row i of _A_MAT holds a_ij (j < i), zeros after.
_A_MAT = np.zeros((7, 7))
for _i, _row in enumerate(_A):
    _A_MAT[_i, :len(_row)] = _row


class StepFailure(RuntimeError):
    """The integrator could not meet its tolerance (step size underflow or non-finite)."""


def advance(f, y, dt: float, h: float, rtol: float = 1e-10, atol=1e-12,
            max_steps: int = 100000):
    """Integrate ``y' = f(y)`` over ``dt``; returns ``(y(dt), h_next)``.

    Args:
        f: right-hand side, (n,) -> (n,).
        y: state at the start, (n,).
        dt: interval length (s).
        h: first trial sub-step (s); pass back the returned ``h_next`` to reuse it.
        rtol, atol: error tolerances (atol scalar or (n,)).
    """
    t = 0.0
    y = np.array(y, dtype=float)
    n = y.size
    ks = np.empty((7, n))  # the stages k_i as rows: stage sums are matrix products
    try:
        k0 = f(y)
    except (ArithmeticError, np.linalg.LinAlgError):
        raise StepFailure("non-finite state in the nonlinear model") from None
    h = min(h, dt)
    for _ in range(max_steps):
        if t >= dt * (1 - 1e-14):
            return y, h
        h_try = min(h, dt - t)
        hA = h_try * _A_MAT
        ks[0] = k0
        try:
            for i in range(1, 7):
                ks[i] = f(y + hA[i, :i] @ ks[:i])
        except (ArithmeticError, np.linalg.LinAlgError):  # Python floats overflow, not inf
            raise StepFailure("non-finite state in the nonlinear model") from None
        y_new = y + hA[6] @ ks  # FSAL: the last stage's weights are b (b_7 = 0)
        r = (h_try * (_E @ ks)) / (atol + rtol * np.maximum(np.abs(y), np.abs(y_new)))
        err = math.sqrt(float(r @ r) / n)
        if not math.isfinite(err):
            raise StepFailure("non-finite state in the nonlinear model")
        if err <= 1.0:
            t += h_try
            y = y_new
            k0 = ks[6].copy()  # first-same-as-last
            factor = 5.0 if err == 0 else min(5.0, 0.9 * err ** -0.2)
            if h_try == h:
                h = h_try * factor
        else:
            h = h_try * max(0.2, 0.9 * err ** -0.2)
            # underflow only when a rejected step shrinks below the interval's resolution;
            # an accepted tiny step (a communication step <= 1e-13 s) is legal
            if h < 1e-12 * dt:
                raise StepFailure("step size underflow in the nonlinear model")
    raise StepFailure("too many sub-steps in one communication interval")
