"""Time simulation of a :class:`~floatdamp.dynamics.model.SemisubModel`, and the free-decay protocol.

Protocol (method.md section 4): start displaced (heave 1 m, or pitch 5 deg) with everything
else at rest, simulate 250 s, sample every 0.01 s. The samples are the states after each
step, ``t_i = i dt`` for ``i = 1..N`` (N = 25,000), and the objective is
``rms = sqrt(1/N sum x(t_i)^2)``.

Two paths: the linear model advances exactly (matrix exponential, zero-order-hold inputs);
the nonlinear one by adaptive Dormand-Prince over each sample interval.
"""
from __future__ import annotations

from dataclasses import dataclass
import math

import numpy as np

from ..errors import FloatdampInputError, check_choice, check_range
from .model import SemisubModel, active_state

DURATION = 250.0
DT = 0.01
HEAVE_OFFSET = 1.0  # m
PITCH_OFFSET_DEG = 5.0
TESTS = ("heave", "pitch")


def decay_initial_offsets(test: str) -> dict:
    """Initial platform offsets of a free-decay test, SI (rad for pitch)."""
    check_choice("test", test, TESTS)
    if test == "heave":
        return {"z1_0": HEAVE_OFFSET}
    return {"theta1_0": math.radians(PITCH_OFFSET_DEG)}


@dataclass
class Trajectory:
    """A simulated run.

    Attributes:
        t: (N,) sample times (s), ``dt, 2 dt, ..., N dt``.
        y: (N, n_state) full states ``(q, q', xr)`` at the sample times (SI, rad).
        names: coordinate names (n,).
    """

    t: np.ndarray
    y: np.ndarray
    names: tuple

    def coordinate(self, name: str) -> np.ndarray:
        return self.y[:, self.names.index(name)]

    @property
    def surge(self):
        return self.y[:, 0]

    @property
    def heave(self):
        return self.y[:, 1]

    @property
    def pitch(self):
        return self.y[:, 2]

    def rms(self, name: str) -> float:
        """RMS of a coordinate over the samples (SI units)."""
        x = self.coordinate(name)
        return float(np.sqrt(np.mean(x * x)))

    def strokes(self) -> np.ndarray:
        """(N, 3) damper-mass strokes L_i - L_i0 of columns 2, 3, 4 (m), zeros without
        dampers (the strokes are the damper coordinates minus their rest lengths)."""
        out = np.zeros((len(self.t), 3))
        for j, i in enumerate((2, 3, 4)):
            if f"L{i}" in self.names:
                out[:, j] = self.coordinate(f"L{i}")
        return out

    def heave_rms(self) -> float:
        return self.rms("z1")

    def pitch_rms(self) -> float:
        return self.rms("theta1")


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
        mooring = model.new_mooring()
        n = model.n
        try:
            if mooring is not None:
                mooring.initialize(y[:3], y[n:n + 3])
            for i in range(n_steps):
                u = U[i] + model.held_load(y)  # held over the step (see model)
                if mooring is not None:
                    u = u + mooring.step(y[:3], y[n:n + 3], i * dt, dt)
                y, h = model.nonlinear_step(y, u, dt, h)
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


def decay_rms(traj: Trajectory, test: str) -> float:
    """Objective of a decay test: heave RMS (m) or pitch RMS (rad)."""
    return traj.heave_rms() if test == "heave" else traj.pitch_rms()
