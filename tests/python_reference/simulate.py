"""The Python reference of the time stepping: a :class:`~floatdamp.dynamics.model.SemisubModel`
advanced step by step, independently of the compiled engine it checks.

Two paths: the linear model advances exactly (matrix exponential, zero-order-hold inputs);
the nonlinear one by adaptive Dormand-Prince over each sample interval.
"""
from __future__ import annotations

import functools
import math

import numpy as np
from scipy.linalg.lapack import dgesv as _dgesv

from floatdamp.dynamics.model import NONLINEAR_MOORINGS, SemisubModel, active_state, full_state
from floatdamp.dynamics.protocol import DT, DURATION, Trajectory, decay_initial_offsets
from floatdamp.errors import FloatdampInputError, check_range
from python_reference.integrate import StepFailure, advance


# ---------------------------------------------------------------- the nonlinear model
@functools.lru_cache(maxsize=64)
def _rhs_matrix(model: SemisubModel) -> np.ndarray:
    """(n_state, n_state) linear part of :func:`state_derivative`: ``q'`` in the first rows,
    the platform load's ``-K q_p - B q_p' - Cr xr`` in the rows of the platform's
    accelerations (before the mass-matrix solve), ``Ar xr + Br q_p'`` in the memory's."""
    n, L = model.n, np.zeros((model.n_state, model.n_state))
    L[:n, n:2 * n] = np.eye(n)
    L[n:n + 3, :3] = -model.K_hyd
    L[n:n + 3, n:n + 3] = -model.B_hyd
    if model.n_memory:
        Ar, Br, Cr = model.memory
        L[n:n + 3, 2 * n:] = -Cr
        L[2 * n:, 2 * n:] = Ar
        L[2 * n:, n:n + 3] = Br
    return L


def _solve(M: np.ndarray, f: np.ndarray) -> np.ndarray:
    """``M^-1 f`` by LAPACK ``dgesv``; ``numpy.linalg.LinAlgError`` when M is singular, as
    ``numpy.linalg.solve``."""
    _, _, x, info = _dgesv(M, f)
    if info != 0:
        raise np.linalg.LinAlgError("Singular matrix" if info > 0 else f"dgesv info {info}")
    return x


def state_derivative(model: SemisubModel, y, u) -> np.ndarray:
    """``y'`` (n_state,) of the exact nonlinear model with the load ``u`` (N, N, N m) held,
    ``M(q) q'' = f(q, q') + P^T F_p``.

    The integrator's hot path (six calls per sub-step): every linear term in one matrix
    product (:func:`_rhs_matrix`), the generated code fed Python floats (arithmetic on
    numpy scalars is several times slower) and the mass-matrix system sent straight to
    LAPACK's ``dgesv`` (numpy's ``solve`` costs more in its checks than in the solve for
    n <= 9)."""
    n = model.n
    dy = _rhs_matrix(model) @ y
    q, qd = y[:n].tolist(), y[n:2 * n].tolist()
    M = np.asarray(model.eom.mass_matrix(q, model.p), float)
    f = np.asarray(model.eom.forces(q, qd, model.p), float)
    M[:3, :3] += model.A_hyd
    f[:3] += u + dy[n:n + 3]
    if model.drag_model is not None and model.drag_coupling == "continuous":
        f[:3] += model.drag_model.force(y[:3], y[n:n + 3])
    if len(model.active) == n:
        dy[n:2 * n] = _solve(M, f)
    else:
        a = model.active
        dy[n:2 * n] = 0.0
        dy[n + a] = _solve(M[np.ix_(a, a)], f[a])
    return dy


def acceleration(model: SemisubModel, y, u) -> np.ndarray:
    """``q''`` (n,) of the exact nonlinear model at the full state ``y`` with the load ``u``
    (frozen coordinates stay 0): the acceleration rows of :func:`state_derivative`."""
    n = model.n
    return state_derivative(model, y, u)[n:2 * n]


def damper_outputs(model: SemisubModel, y, u, qdd=None):
    """``(stroke (3,), damper_force (3,))``: per column i = 2, 3, 4 the mass stroke
    L_i - L_i0 (m, positive down the column) and the axial force of the network on the
    column top (N, positive pulling the top down the column). ``qdd``: the accelerations
    :func:`acceleration` gives at ``(y, u)``, when known."""
    n = model.n
    q, qd = y[:n], y[n:2 * n]
    if model.config == "baseline":
        return np.zeros(3), np.zeros(3)
    if qdd is None:
        qdd = acceleration(model, y, u)
    return (np.asarray(model.eom.strokes(q), float),
            np.asarray(model.eom.top_forces(q, qd, qdd, model.p), float))


@functools.lru_cache(maxsize=64)
def linear_mechanics(model: SemisubModel) -> bool:
    """The exact equations of motion are linear: the generated mass matrix does not depend
    on the pose and the velocity forces vanish (the bare platform, whose coordinates are
    those of its CG: ``zP = 0``, no damper), and no load inside the integrator is nonlinear
    (drag coupled per step). Then the loads held over a step leave a linear system, which
    :func:`nonlinear_step` advances exactly.

    Decided once per model from the generated code at sample states (exact zeros and equal
    entries: a pose-dependent term that vanishes there would have to vanish at every one of
    them)."""
    n = model.n
    a = model.active
    rng = np.random.default_rng(0)
    M0 = np.asarray(model.eom.mass_matrix([0.0] * n, model.p), float)[np.ix_(a, a)]
    same = model.drag_model is None or model.drag_coupling == "step"
    for _ in range(4):
        q, qd = np.zeros(n), np.zeros(n)
        q[a] = rng.uniform(-0.5, 0.5, len(a))
        qd[a] = rng.uniform(-0.5, 0.5, len(a))
        M = np.asarray(model.eom.mass_matrix(q.tolist(), model.p), float)
        f = np.asarray(model.eom.forces(q.tolist(), qd.tolist(), model.p), float)
        same = same and np.array_equal(M[np.ix_(a, a)], M0) and not np.any(f[a])
    return bool(same)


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

    Adaptive Dormand-Prince (rtol 1e-10); with :func:`linear_mechanics` the exact
    zero-order-hold step of the held-load system instead (equal to it within the
    tolerance, one matrix product instead of six right-hand sides per sub-step)."""
    if linear_mechanics(model):
        Ad, Bd = model.held_load_system().discretize(dt)
        x = Ad @ active_state(model, y) + Bd @ np.asarray(u, float)
        if not np.all(np.isfinite(x)):
            raise StepFailure("non-finite state in the nonlinear model")
        return full_state(model, x), h
    return advance(lambda s: state_derivative(model, s, u), y, dt, h, rtol=1e-10,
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
