"""The Python reference of a sea's time-domain loads on the platform: the wave excitation
and the water particle velocity at fixed points, by the conventions of
:mod:`floatdamp.hydrodynamics.waves` (the compiled engine's ``wave_load`` and
``water_velocity`` are checked against these).
"""
from __future__ import annotations

import math

import numpy as np

from floatdamp.hydrodynamics.waves import Sea


class WaveExcitation:
    """The wave excitation of a sea on the platform: generalised load about the system CG.

    Args:
        sea: the :class:`Sea`.
        X: (N, 3) complex excitation per metre of amplitude at the sea's frequencies, about
            the CG, WAMIT convention (:meth:`HydroTable.excitation`).
    """

    def __init__(self, sea: Sea, X):
        self.sea = sea
        X = np.asarray(X, complex).reshape(len(sea.omega), 3)
        # complex load amplitude of each component, with its phase: load = Re(F @ e^{i w t})
        self._F = (sea.amplitude * np.exp(1j * sea.phase))[:, None] * X

    def load(self, t: float) -> np.ndarray:
        """``(F_surge N, F_heave N, M_pitch N m)`` about the CG at time ``t`` (s)."""
        if self.sea.still:
            return np.zeros(3)
        return (np.exp(1j * self.sea.omega * t) @ self._F).real


class WaveKinematics:
    """Water particle velocity of a sea at fixed points (their still-water positions).

    Args:
        sea: the :class:`Sea`.
        points: (m, 3) positions in m (x downwind, y, z up from still water).
    """

    def __init__(self, sea: Sea, points):
        self.sea = sea
        p = np.asarray(points, float).reshape(-1, 3)
        self.n_points = len(p)
        if sea.still:
            return
        k, w, a, h = sea.k, sea.omega, sea.amplitude, sea.depth
        z = np.minimum(p[:, 2:3], 0.0)  # no stretching: above still water as at z = 0
        if math.isfinite(h):
            # cosh(k(z+h))/sinh(kh) and sinh(k(z+h))/sinh(kh) without overflow
            e2 = np.exp(-2.0 * k * h)
            ez = np.exp(k * z)
            ezh = np.exp(-k * (z + 2.0 * h))
            ch, sh = (ez + ezh) / (1.0 - e2), (ez - ezh) / (1.0 - e2)
        else:
            ch = sh = np.exp(k * z)
        phase = np.exp(-1j * np.outer(p[:, 0], k))
        amp = a * w
        # u = Re(U @ P), w = Re(W @ P), P = exp(i (w t + phi)) per component
        self._U = amp * ch * phase
        self._W = 1j * amp * sh * phase  # w = d eta / dt at the surface

    def velocity(self, t: float) -> np.ndarray:
        """(m, 3) water velocity in m/s at time ``t`` (s); zero in still water."""
        v = np.zeros((self.n_points, 3))
        if self.sea.still:
            return v
        P = np.exp(1j * (self.sea.omega * t + self.sea.phase))
        v[:, 0] = (self._U @ P).real
        v[:, 2] = (self._W @ P).real
        return v
