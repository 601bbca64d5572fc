"""The Python reference of the time stepping: a :class:`~floatdamp.dynamics.model.SemisubModel`
advanced step by step, independently of the compiled engine it checks.

Two paths: the linear model advances exactly (matrix exponential, zero-order-hold inputs);
the nonlinear one by adaptive Dormand-Prince over each sample interval.
"""
from __future__ import annotations

import math

import numpy as np

from floatdamp.dynamics.model import NONLINEAR_MOORINGS, SemisubModel, active_state, full_state
from floatdamp.dynamics.protocol import DT, DURATION, Trajectory, decay_initial_offsets
from floatdamp.errors import FloatdampInputError, check_range
from python_reference.integrate import StepFailure, advance


def new_mooring(model: SemisubModel):
    """A fresh mooring for one simulation of ``model``: :class:`MoorDynMooring` or
    :class:`CatenaryMooring` (None for the linear and no mooring)."""
    if model.mooring not in NONLINEAR_MOORINGS or model.linearized:
        return None
    from python_reference.mooring import CatenaryMooring, MoorDynMooring

    if model.mooring == "catenary":
        return CatenaryMooring(model.platform)
    return MoorDynMooring(model.platform)


def held_load(model: SemisubModel, y, water_velocity=None) -> np.ndarray:
    """Loads coupled once per communication step, from the state ``y`` at the step start
    (3,) N, N, N m: the drag with ``drag_coupling = "step"`` (the mooring's load is stepped
    by its own object, :func:`new_mooring`). ``water_velocity``: None (still water) or the
    waves' velocity at the drag points (``MorisonDrag.force``)."""
    if model.drag_model is None or model.drag_coupling != "step":
        return np.zeros(3)
    n = model.n
    return model.drag_model.force(y[:3], y[n:n + 3], water_velocity)


def nonlinear_step(model: SemisubModel, y, u, dt: float, h: float):
    """Advance the full state ``y`` (n_state,) over ``dt`` with the load ``u`` held;
    returns (y, h_next).

    Adaptive Dormand-Prince (rtol 1e-10); with ``model.linear_mechanics`` the exact
    zero-order-hold step of the held-load system instead (equal to it within the
    tolerance, one matrix product instead of six right-hand sides per sub-step)."""
    if model.linear_mechanics:
        Ad, Bd = model.held_load_system().discretize(dt)
        x = Ad @ active_state(model, y) + Bd @ np.asarray(u, float)
        if not np.all(np.isfinite(x)):
            raise StepFailure("non-finite state in the nonlinear model")
        return full_state(model, x), h
    return advance(lambda s: model.state_derivative(s, u), y, dt, h, rtol=1e-10,
                   atol=np.full(model.n_state, 1e-12))


def simulate(model: SemisubModel, y0, n_steps: int, dt: float = DT, inputs=None,
             nonlinear: bool | None = None) -> Trajectory:
    """Simulate ``n_steps`` steps of ``dt`` from the full state ``y0`` (n_state,).

    Args:
        inputs: None (no loads), a (3,) constant, or (n_steps, 3) loads
            ``(F_surge, F_heave, M_pitch)`` held over each step (N, N, N m).
        nonlinear: exact kinematics (True) or the linearisation about rest (False);
            ``None`` takes the nonlinear path only when the model needs it (drag, MoorDyn).
    """
    dt = check_range("dt", dt, 0.0, math.inf, lo_open=True, hi_open=True)
    if nonlinear is None:
        nonlinear = model.needs_nonlinear
    if model.needs_nonlinear and not nonlinear:
        raise FloatdampInputError("nonlinear", nonlinear,
                                  "True for a model with drag or MoorDyn or catenary "
                                  "mooring")
    U = np.zeros((n_steps, 3))
    if inputs is not None:
        U[:] = np.asarray(inputs, float)
    Y = np.empty((n_steps, model.n_state))
    if nonlinear:
        y = np.asarray(y0, float).copy()
        h = dt
        mooring = new_mooring(model)
        n = model.n
        try:
            if mooring is not None:
                mooring.initialize(y[:3], y[n:n + 3])
            for i in range(n_steps):
                u = U[i] + held_load(model, y)  # held over the step
                if mooring is not None:
                    u = u + mooring.step(y[:3], y[n:n + 3], i * dt, dt)
                y, h = nonlinear_step(model, y, u, dt, h)
                Y[i] = y
        finally:
            if mooring is not None:
                mooring.close()
    else:
        Ad, Bd = model.linear().discretize(dt)
        x = active_state(model, np.asarray(y0, float))
        Xa = np.empty((n_steps, x.size))
        if inputs is None:
            for i in range(n_steps):
                x = Ad @ x
                Xa[i] = x
        else:
            for i in range(n_steps):
                x = Ad @ x + Bd @ U[i]
                Xa[i] = x
        a, n, na = model.active, model.n, len(model.active)
        Y[:] = 0.0
        Y[:, a] = Xa[:, :na]
        Y[:, n + a] = Xa[:, na:2 * na]
        Y[:, 2 * n:] = Xa[:, 2 * na:]
    t = dt * np.arange(1, n_steps + 1)
    return Trajectory(t, Y, tuple(model.coordinate_names))


def free_decay(model: SemisubModel, test: str = "heave", duration: float = DURATION,
               dt: float = DT, nonlinear: bool | None = None) -> Trajectory:
    """The protocol's free decay (``test`` = ``"heave"`` or ``"pitch"``)."""
    duration = check_range("duration", duration, 0.0, math.inf, lo_open=True, hi_open=True)
    n_steps = int(round(duration / dt))
    y0 = model.initial_state(**decay_initial_offsets(test))
    return simulate(model, y0, n_steps, dt, nonlinear=nonlinear)
