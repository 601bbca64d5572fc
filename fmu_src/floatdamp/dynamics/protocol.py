"""The free-decay protocol (method.md section 4) and a decay's record.

Start displaced (heave 1 m, or pitch 5 deg) with everything else at rest, simulate 250 s,
sample every 0.01 s. The samples are the states after each step, ``t_i = i dt`` for
``i = 1..N`` (N = 25,000), and the objective is ``rms = sqrt(1/N sum x(t_i)^2)``.

The time stepping itself is the compiled engine's (``fmu_src/native``, through
:mod:`floatdamp.harness.evaluation.engine` for the ``core`` backend); the closed form of the
same objective is :mod:`floatdamp.dynamics.exact`.
"""

from __future__ import annotations

from dataclasses import dataclass
import math

import numpy as np

from ..errors import check_choice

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


def decay_rms(traj: Trajectory, test: str) -> float:
    """Objective of a decay test: heave RMS (m) or pitch RMS (rad)."""
    return traj.heave_rms() if test == "heave" else traj.pitch_rms()
