"""OC4 DeepCwind mooring: three catenary lines, dynamic (MoorDyn) and quasi-static (catenary):
the line data, the static catenary and its stiffness, the MoorDyn input. The compiled engine
steps both in time; ``tests/python_reference/mooring.py`` is its independent reference. The
static catenary solves its lines with the engine's kernels (:mod:`floatdamp.engine.kernels`:
the fairleads' pose, Newton on each line, the load about the CG), the native FMUs' code.

Line data: the ``[mooring]`` table of the platform file
(:data:`floatdamp.platform.PLATFORM_FILE`), every number with its source:

R14 = Robertson et al. 2014, *Definition of the Semisubmersible Floating System for Phase II
of OC4*, NREL/TP-5000-60601, mooring-system properties table (Table 5-1).
RT = OpenFAST r-test, ``glue-codes/openfast/5MW_OC4Semi_WSt_WavesWN/
NRELOffshrBsline5MW_OC4DeepCwindSemi_MoorDyn.dat`` (MoorDyn v2 format, r-test commit
fd81a5c13dcea6b0a93ffbe12107c656e41c6409; the older-layout version at commit
4db5eec89f9b14388b8208334334860a2c1ad000 and the MAP++ input
``NRELOffshrBsline5MW_OC4DeepCwindSemi_MAP.dat`` at 79a555ff51216456934b62172693ad44e6dd370f
carry the same line numbers). The mass per length in water, 108.63 kg/m, follows as
113.35 - 1025 pi 0.0766^2 / 4 (:meth:`MooringLines.wet_weight`); bending stiffness is 0
(RT); water density and gravity are :mod:`floatdamp.platform`'s.

The hydrodynamic coefficients are not in R14 (it gives the structural line properties only);
they come from the RT MoorDyn file, which NREL developed together with R14 (NREL forum thread
"Properties of OC4 Semi Mooring", forums.nrel.gov/t/2982: the report and the MoorDyn file
"were developed at the same time" and are consistent).

Seabed friction. The MAP++ file sets a friction coefficient ``CB = 1.0``; the MoorDyn file
and this module have none. Friction only shortens the elastic stretch of the ~243 m of line
on the seabed, by ``CB w L_B^2 / (2 EA)`` = 4 cm (Jonkman 2007's friction term with
``H/(CB w)`` longer than ``L_B``), which moves the fairlead load by about 2 kN (0.2 %).

Unstretched length. R14's table gives 835.5 m, the OpenFAST MoorDyn and MAP++ inputs 835.35 m.
The report's own linearised stiffness (R14 Eq. 5-15) is reproduced by 835.35 m (K11, K33,
K55 within 0.2 %, K15 within 0.7 %, :class:`QuasiStaticCatenary`), not by 835.5 m (K11 -1.0 %,
K15 -4.5 %): Eq. 5-15 was computed with the OpenFAST model. 835.35 m is therefore the default;
:data:`R14_TABLE_LENGTH` keeps the table value for ``MooringLines(unstretched_length=...)``.

Conventions
-----------
Frames and DOFs are those of :mod:`floatdamp.platform`: x downwind, z up, origin at the SWL on
the centreline, ``q = (x1, z1, theta1)`` the CG's surge, heave and pitch, pitch about +y. A
body point at ``(X, Y, Z)`` from the CG is at ``(x1 + X c + Z s, Y, zG + z1 - X s + Z c)``
(``c, s = cos, sin theta1``): only the planar motion is coupled; y stays at its rest value.
The lines pull the platform; the force ``f_i`` of line i acts at its fairlead ``r_i``.

Generalised load about the CG (virtual work with ``q``), ``r_G`` the CG position::

    F_x = sum_i f_ix,   F_z = sum_i f_iz,
    M_y = sum_i [ (r_iz - r_Gz) f_ix - (r_ix - r_Gx) f_iz ]      (moment about +y)

The three lines are symmetric about the x-z plane, so their sway force, roll and yaw moment
cancel in planar motion and are not returned.

Static load. At the undisplaced pose the lines hold the platform down with ``F_z0 = -3 V_F``
(about -1.89e6 N) and no surge force or pitch moment. The floatdamp model's equilibrium is
the undisplaced pose: OC4 floats with an excess buoyancy ``rho V - m1`` (1.9e5 kg, 1.91e6 N)
that this pretension balances (see :mod:`floatdamp.hydrodynamics.hydro`). The moorings'
loads are therefore the load *minus* its value at ``q = 0`` (``static_load``); the residual
imbalance of the published numbers (1.8e4 N, 1 %) is left out with the static load.

Stiffness about the CG versus the SWL. The pretension acts at the fairleads, so the
derivative of the load about the CG is not the congruent transform of the derivative about
the SWL: ``K_G = T^T K_SWL T - zG F_z0 e55`` (``T`` as in
:func:`floatdamp.hydrodynamics.hydro.transform_matrix``), ``-zG F_z0 = -1.87e7 N m/rad``.
:meth:`QuasiStaticCatenary.stiffness` gives either by central differences of the exact load.
With the buoyancy restoring about the CG (``rho g V GM_L``, as
:meth:`floatdamp.hydrodynamics.hydro.HydroTable.coefficients` forms it) the CG stiffness here
completes the physical pitch restoring; the congruent transform of Eq. 5-15 alone (the
``mooring=True`` linear option there) is 1.87e7 N m/rad (1.7 % of the moored C55) stiffer.
"""
from __future__ import annotations

import contextlib
import ctypes
import functools
import math
import os
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..console import console_lock
from ..engine import kernels
from ..errors import FloatdampInputError, check_positive, check_range
from ..platform import OC4, Platform, platform_data

__all__ = ["MooringLines", "OC4_MOORING", "R14_TABLE_LENGTH", "QuasiStaticCatenary",
           "catenary_solve", "rest_tensions", "write_moordyn_input", "default_moordyn_dt",
           "moordyn_shared_library", "moordyn_rest_state", "fairlead_kinematics",
           "generalised_load"]


_LINES = platform_data()["mooring"]


@dataclass(frozen=True)
class MooringLines:
    """A spread of identical catenary lines (SI units; defaults: OC4, module table).

    The anchor of line i lies at ``anchor_radius (cos h_i, sin h_i)`` at depth
    ``anchor_depth``, its fairlead at ``fairlead_radius (cos h_i, sin h_i)`` at depth
    ``fairlead_depth`` below the SWL (undisplaced platform), ``h_i = headings_deg[i]``.
    """

    headings_deg: tuple[float, ...] = tuple(_LINES["headings_deg"])
    anchor_radius: float = _LINES["anchor_radius"]
    anchor_depth: float = _LINES["anchor_depth"]
    fairlead_radius: float = _LINES["fairlead_radius"]
    fairlead_depth: float = _LINES["fairlead_depth"]
    unstretched_length: float = _LINES["unstretched_length"]
    diameter: float = _LINES["diameter"]
    mass_per_length: float = _LINES["mass_per_length"]
    EA: float = _LINES["EA"]
    damping_ratio: float = _LINES["damping_ratio"]
    """Segment damping ratio, MoorDyn ``BA/-zeta = -damping_ratio``."""
    Cd: float = _LINES["Cd"]
    Ca: float = _LINES["Ca"]
    CdAx: float = _LINES["CdAx"]
    CaAx: float = _LINES["CaAx"]
    kbot: float = _LINES["kbot"]
    """Seabed stiffness per unit contact area (Pa/m)."""
    cbot: float = _LINES["cbot"]
    """Seabed damping per unit contact area (Pa s/m)."""

    def __post_init__(self):
        for name in ("anchor_radius", "anchor_depth", "fairlead_radius", "unstretched_length",
                     "diameter", "mass_per_length", "EA", "kbot", "cbot"):
            check_positive(name, getattr(self, name))
        for name in ("damping_ratio", "Cd", "Ca", "CdAx", "CaAx"):
            check_positive(name, getattr(self, name), allow_zero=True)
        check_range("fairlead_depth", self.fairlead_depth, 0.0, self.anchor_depth,
                    hi_open=True)
        if len(self.headings_deg) < 1:
            raise FloatdampInputError("headings_deg", self.headings_deg, "at least one heading")

    @property
    def n_lines(self) -> int:
        return len(self.headings_deg)

    def wet_weight(self, rho: float, g: float) -> float:
        """Apparent weight per length in water, (m - rho pi d^2 / 4) g (N/m)."""
        return (self.mass_per_length - rho * math.pi * self.diameter ** 2 / 4.0) * g

    def _unit(self) -> np.ndarray:
        h = np.radians(np.asarray(self.headings_deg, float))
        return np.column_stack([np.cos(h), np.sin(h)])

    def anchors(self) -> np.ndarray:
        """(n, 3) anchor positions in the inertial frame (m)."""
        u = self._unit() * self.anchor_radius
        return np.column_stack([u, np.full(self.n_lines, -self.anchor_depth)])

    def fairleads(self) -> np.ndarray:
        """(n, 3) fairlead positions of the undisplaced platform (m)."""
        u = self._unit() * self.fairlead_radius
        return np.column_stack([u, np.full(self.n_lines, -self.fairlead_depth)])


OC4_MOORING = MooringLines()
"""The OC4 DeepCwind mooring (module table)."""

#: Unstretched line length in R14's mooring table (m); the default follows the OpenFAST model.
R14_TABLE_LENGTH = _LINES["table_unstretched_length"]


# ---------------------------------------------------------------- rigid-body kinematics
def _body_offsets(lines: MooringLines, platform: Platform) -> np.ndarray:
    """(n, 3) fairlead offsets from the CG in the body frame (m)."""
    return lines.fairleads() - np.array([0.0, 0.0, platform.zG])


#: Bounds of the MoorDyn coupling, the same in the native FMU (``check_mooring_domain``):
#: a fairlead faster than this (m/s), or farther from its anchor than twice the unstretched
#: line, is outside what the lumped-mass lines can follow; MoorDyn is not called there.
MAX_FAIRLEAD_SPEED = 100.0


def fairlead_kinematics(q, qd, offsets, zG: float):
    """Fairlead positions, velocities and levers for the planar pose.

    Args:
        q: (3,) CG surge x1 (m), heave z1 (m), pitch theta1 (rad) from rest.
        qd: (3,) their rates (m/s, m/s, rad/s).
        offsets: (n, 3) body-frame offsets (X, Y, Z) of the points from the CG (m).
        zG: rest height of the CG (m).

    Returns:
        ``(r, v, lever)``, each (n, 3): inertial position (m), velocity (m/s) and the lever
        ``r - r_G`` (m). Exact rigid-body pose; ``v = v_G + omega x lever``, omega along +y.
    """
    off = np.asarray(offsets, float).reshape(-1, 3)
    r, v, lv = kernels.pose_points(off, zG, np.asarray(q, float), np.asarray(qd, float))
    return r, v, np.column_stack([lv[:, 0], off[:, 1], lv[:, 1]])


def generalised_load(lever, forces) -> np.ndarray:
    """(3,) load about the CG from point forces: ``(sum f_x, sum f_z, sum l_z f_x - l_x f_z)``.

    ``lever`` and ``forces`` are (n, 3) (m, N); the result is (N, N, N m)."""
    return kernels.moment_sum(np.asarray(lever, float)[:, [0, 2]], forces)


def _check_q_list(name: str, q) -> list[float]:
    """Three finite floats (the hot path: no numpy)."""
    try:
        a = [float(v) for v in q]
    except (TypeError, ValueError):
        a = []
    if len(a) != 3 or not all(math.isfinite(v) for v in a):
        raise FloatdampInputError(name, q, "3 finite numbers (x1 m, z1 m, theta1 rad)")
    return a


def _check_q(name: str, q) -> np.ndarray:
    return np.array(_check_q_list(name, np.asarray(q, float).reshape(-1)
                                  if isinstance(q, np.ndarray) else q))


# ---------------------------------------------------------------- quasi-static catenary
#: Newton's method on one line (:func:`catenary_solve`, the same in the native FMU): at most
#: this many iterations, converged when |x - xF| + |z - zF| <= CATENARY_TOL x L.
CATENARY_MAX_ITER = 50
CATENARY_TOL = 1e-12


def _wet_weight(lines: MooringLines, platform: Platform) -> float:
    """Apparent weight per length in water (N/m); refused unless the line sinks."""
    w = lines.wet_weight(platform.rho, platform.g)
    if w <= 0:
        raise FloatdampInputError("mass_per_length", lines.mass_per_length,
                                  "heavier than the displaced water")
    return w


def _line(L, w, EA) -> kernels.CatenaryLine:
    return kernels.CatenaryLine(L, w, EA, CATENARY_TOL, CATENARY_MAX_ITER)


def catenary_residual(H, V, xf, zf, L, w, EA):
    """Elastic catenary with seabed contact (:mod:`floatdamp.mechanics.catenary`):
    ``(x - xF, z - zF, dx/dH, dx/dV, dz/dV)`` at the fairlead tensions ``H, V`` (N); the
    Jacobian is symmetric (``dz/dH = dx/dV``: the line has a strain energy). The engine's
    kernel, on the generated closed forms."""
    return kernels.catenary_residual(_line(L, w, EA), H, V, xf, zf)


def catenary_initial_guess(xf, zf, L, w):
    """Peyrot & Goulois' starting ``(H, V)`` for a line of length L reaching ``(xF, zF)``
    (the engine's kernel)."""
    return kernels.catenary_guess(_line(L, w, math.nan), xf, zf)  # EA: not used by the guess


def catenary_solve(xf, zf, L, w, EA, H, V):
    """Fairlead tensions ``(H, V)`` (N) of one line from the start ``(H, V)``, or None.

    Newton's method with the analytic Jacobian, each step halved until H and V stay
    positive and the residual ``|x - xF| + |z - zF|`` falls; converged at
    ``CATENARY_TOL x L`` (1e-9 m for OC4, where H is then exact to about 1e-4 N). None when
    it does not converge in :data:`CATENARY_MAX_ITER` iterations (no catenary reaches the
    fairlead from this start). The engine's kernel, which the native FMUs' lines solve with
    at every pose."""
    return kernels.catenary_solve(_line(L, w, EA), xf, zf, H, V)


class QuasiStaticCatenary:
    """Elastic catenary with frictionless seabed contact, per line (Jonkman 2007, MAP).

    Jonkman, *Dynamics Modeling and Loads Analysis of an Offshore Floating Wind Turbine*,
    NREL/TP-500-41958 (2007), quasi-static mooring-line model; the same equations as MAP++
    with ``CB = 0``, stated once in :mod:`floatdamp.mechanics.catenary`: the fairlead's
    reach ``(xF, zF)`` from the anchor as a function of its horizontal and vertical tensions
    ``H, V``, off the seabed or partly resting on it,
    solved by Newton's method with the analytic Jacobian (:func:`catenary_solve`)
    warm-started from the last solution, first from Peyrot & Goulois' guess. A line pulls
    its fairlead towards the anchor with H and down with V.

    Args:
        platform: CG height, water density and gravity.
        lines: line data (default OC4).
    """

    def __init__(self, platform: Platform = OC4, lines: MooringLines = OC4_MOORING):
        self.platform = platform
        self.lines = lines
        self.w = _wet_weight(lines, platform)
        self._offsets = _body_offsets(lines, platform)
        self._anchors = lines.anchors()
        self._line = _line(lines.unstretched_length, self.w, lines.EA)
        self._guess = np.zeros((lines.n_lines, 2))  # each line's last (H, V); 0: none yet
        self._static = None

    # -- one line
    def _residual(self, p, xf, zf):
        """Residual ``(x - xF, z - zF)`` and its Jacobian at ``p = (H, V)`` (numpy)."""
        rx, rz, dxdH, dxdV, dzdV = catenary_residual(
            p[0], p[1], xf, zf, self.lines.unstretched_length, self.w, self.lines.EA)
        return np.array([rx, rz]), np.array([[dxdH, dxdV], [dxdV, dzdV]])

    def line_tension(self, xf: float, zf: float, guess=None) -> tuple[float, float]:
        """Horizontal and vertical fairlead tension ``(H, V)`` (N) of one line.

        Args:
            xf: horizontal fairlead-anchor distance (m, > 0).
            zf: fairlead height above the anchor (m, > 0).
            guess: optional starting ``(H, V)``.
        """
        xf = check_positive("xf", xf)
        zf = check_positive("zf", zf)
        L, w, EA = self.lines.unstretched_length, self.w, self.lines.EA
        starts = [] if guess is None else [tuple(float(g) for g in guess)]
        starts.append(catenary_initial_guess(xf, zf, L, w))
        for H0, V0 in starts:
            sol = catenary_solve(xf, zf, L, w, EA, H0, V0)
            if sol is not None:
                return sol
        raise FloatdampInputError("fairlead position", (xf, zf),
                                  "a geometry the catenary can reach (line not over-stretched)")

    # -- the spread
    def fairlead_forces(self, q) -> tuple[np.ndarray, np.ndarray]:
        """Line forces on the platform ``(forces (n, 3) N, levers (n, 3) m)`` at pose ``q``,
        each line warm-started from its last solution (the engine's kernel)."""
        q = _check_q("q", q)
        r, _, lever = fairlead_kinematics(q, np.zeros(3), self._offsets, self.platform.zG)
        f, _, bad = kernels.catenary_spread(self._line, self._anchors, r, self._guess)
        if bad:
            d = r[bad - 1] - self._anchors[bad - 1]
            raise FloatdampInputError("fairlead position", (float(np.hypot(d[0], d[1])),
                                                            float(d[2])),
                                      "a geometry the catenary can reach (line not "
                                      "over-stretched)")
        return f, lever

    def total_load(self, q) -> np.ndarray:
        """(3,) generalised mooring load about the CG at pose ``q`` (N, N, N m)."""
        f, lever = self.fairlead_forces(q)
        return generalised_load(lever, f)

    def static_load(self) -> np.ndarray:
        """(3,) load at the undisplaced pose, the one :meth:`load` subtracts."""
        if self._static is None:
            self._static = self.total_load(np.zeros(3))
        return self._static.copy()

    def load(self, q) -> np.ndarray:
        """(3,) mooring load about the CG at ``q`` minus :meth:`static_load` (N, N, N m)."""
        return self.total_load(q) - self.static_load()

    def fairlead_tensions(self, q=(0.0, 0.0, 0.0)) -> np.ndarray:
        """(n,) fairlead tension magnitudes sqrt(H^2 + V^2) at pose ``q`` (N)."""
        f, _ = self.fairlead_forces(q)
        return np.linalg.norm(f, axis=1)

    def _load_about_swl(self, qs) -> np.ndarray:
        """Load about the body point at the SWL origin, with DOFs ``qs`` of that point."""
        xs, zs, th = _check_q("q", qs)
        zG = self.platform.zG
        # the point sits -zG above the CG in the body frame
        q = np.array([xs + zG * math.sin(th), zs - zG * (1.0 - math.cos(th)), th])
        f, lever = self.fairlead_forces(q)
        lever_p = lever + np.array([zG * math.sin(th), 0.0, zG * math.cos(th)])
        return generalised_load(lever_p, f)

    def stiffness(self, q=(0.0, 0.0, 0.0), about: str = "cg",
                  steps=(0.05, 0.05, 1e-3)) -> np.ndarray:
        """(3, 3) mooring stiffness ``K = -dF/dq`` by central differences (N/m, N/rad, N m/rad).

        Args:
            q: pose (CG DOFs for ``about="cg"``, SWL-point DOFs for ``about="swl"``).
            about: ``"cg"`` (load and DOFs of the CG, the model's) or ``"swl"`` (load and
                DOFs of the body point at the SWL origin, as Robertson et al. 2014 Eq. 5-15).
            steps: difference steps (m, m, rad); the O(h^2) error is below 1e-5 relative.
        """
        if about not in ("cg", "swl"):
            raise FloatdampInputError("about", about, "one of cg, swl")
        fun = self.total_load if about == "cg" else self._load_about_swl
        q = _check_q("q", q)
        K = np.empty((3, 3))
        for j in range(3):
            h = check_positive(f"steps[{j}]", steps[j])
            dq = np.zeros(3)
            dq[j] = h
            K[:, j] = -(fun(q + dq) - fun(q - dq)) / (2.0 * h)
        return K

    def surge_offset(self, force: float) -> float:
        """Static surge offset (m) under a steady surge force (N) at the CG, heave and pitch
        held at rest: the root of ``load(x, 0, 0)[0] + force = 0``."""
        from scipy.optimize import brentq

        force = check_range("force", force, 0.0, 5e6)
        if force == 0.0:
            return 0.0
        fx = lambda x: self.load((x, 0.0, 0.0))[0] + force  # noqa: E731
        hi = 1.0
        while fx(hi) > 0.0:
            hi *= 2.0
        return float(brentq(fx, 0.0, hi, xtol=1e-9, rtol=1e-12))


def rest_tensions(platform: Platform = OC4, lines: MooringLines = OC4_MOORING) -> list:
    """Each line's fairlead tensions ``(H, V)`` at rest (N): Newton's start at every pose of
    the time-domain catenary (the native FMUs' ``CAT_REST``)."""
    w, L = _wet_weight(lines, platform), lines.unstretched_length
    out = []
    for (ax, ay, az), (fx, fy, fz) in zip(lines.anchors().tolist(), lines.fairleads().tolist()):
        xf, zf = math.sqrt((fx - ax) ** 2 + (fy - ay) ** 2), fz - az
        sol = catenary_solve(xf, zf, L, w, lines.EA, *catenary_initial_guess(xf, zf, L, w))
        if sol is None:
            raise FloatdampInputError("mooring lines", lines, "lines that reach their "
                                      "fairleads at rest")
        out.append(sol)
    return out


# ---------------------------------------------------------------- MoorDyn input
@functools.lru_cache(maxsize=16)
def _rest_stiffness(platform: Platform, lines: MooringLines) -> np.ndarray:
    K = QuasiStaticCatenary(platform, lines).stiffness()
    K.setflags(write=False)
    return K


def rest_stiffness(platform: Platform = OC4, lines: MooringLines = OC4_MOORING) -> np.ndarray:
    """(3, 3) quasi-static catenary stiffness at rest about the CG (N/m, N/rad, N m/rad),
    computed once per platform and line set: it depends on neither the dampers nor the sea,
    and linearised models (the sea objective) are built thousands of times."""
    return _rest_stiffness(platform, lines).copy()


def default_moordyn_dt(lines: MooringLines = OC4_MOORING, segments: int = 20) -> float:
    """Default MoorDyn internal step dtM (s): 2.5 ms for OC4 with 20 segments.

    MoorDyn's CFL number is ``dtM / T_seg`` with ``T_seg = 2 pi / omega_seg`` and
    ``omega_seg = (N / L) sqrt(EA / m)`` (MoorDyn ``Line.cpp``, NatFreqCFL). The highest
    discrete axial mode is ``2 omega_seg`` (MoorDyn docs, troubleshooting). With the segment
    damping ratio 1 and the seabed damping ``cbot d L/N / m_node`` (about 200 1/s) the
    explicit RK2 scheme needs ``|lambda| dtM < 2``: dtM < 10 ms. We take CFL = 0.025
    (2.5 ms for OC4, N = 20; 5 sub-steps of the 12.5 ms coupling step), four times margin
    on the seabed, and scale it with 1/N.
    """
    N = int(segments)
    omega = N / lines.unstretched_length * math.sqrt(lines.EA / lines.mass_per_length)
    dt_cfl = 0.025 * 2.0 * math.pi / omega
    return float(min(dt_cfl, 0.0025 * 20.0 / N))


def _check_segments(segments) -> int:
    if isinstance(segments, bool) or not isinstance(segments, (int, np.integer)) \
            or segments < 2 or segments > 500:
        raise FloatdampInputError("segments", segments, "an integer in [2, 500]")
    return int(segments)


def write_moordyn_input(path, platform: Platform = OC4, lines: MooringLines = OC4_MOORING, *,
                        segments: int = 20, dt: float | None = None,
                        ic_tmax: float | None = None, ic_threshold: float = 1e-5) -> Path:
    """Write a MoorDyn v2 input file for the lines, coupled at three points (the fairleads).

    Coupling choice: three *coupled points* (9 DOFs) rather than one coupled 6-DOF body.
    floatdamp computes each fairlead's position and velocity from the exact planar pose of
    the CG (:func:`fairlead_kinematics`) and sums the point forces into the CG load
    (:func:`generalised_load`), so MoorDyn's Euler-angle convention, its body reference point
    and its body moment never enter; the same two functions serve the quasi-static catenary,
    so both models see identical fairlead motion. MoorDyn moves each coupled point linearly
    over a step, ``r(t + s) = r(t) + v(t) s``.

    Initial condition: MoorDyn's catenary solve, then MoorDyn-C's stationary solver
    (``ICgenDynamic 0``: the coupled points held, node velocities zeroed every step) until
    the acceleration residual changes by less than ``ic_threshold`` (relative) over
    ``dtIC = 1 s`` or ``ic_tmax`` seconds of pseudo-time pass. For OC4 the residual keeps
    falling, so the solver runs to ``ic_tmax``; its progress per unit pseudo-time is
    proportional to dtM, hence the default ``ic_tmax = 60 s x max(1, 2.5 ms / dtM)``. With
    the defaults the settled lines then drift by less than 10 N (5e-6 of the vertical
    pretension) in 20 s of holding the fairleads.

    Output: ``writeLog 0`` and ``disableOutput 1`` (no log, no console time stamps, no
    channel output); MoorDyn still opens its main ``.out`` file (header only) next to the
    input, which is why each user of the lines keeps the input in a private directory.

    Args:
        path: file to write.
        segments: segments per line (>= 2).
        dt: MoorDyn internal step dtM (s); None gives :func:`default_moordyn_dt`.
        ic_tmax, ic_threshold: IC solver limits (s, -); ``ic_tmax=None``: see above.

    Returns:
        The path written.
    """
    segments = _check_segments(segments)
    dt = default_moordyn_dt(lines, segments) if dt is None else check_range(
        "dt", dt, 0.0, 1.0, lo_open=True)
    ic_tmax = 60.0 * max(1.0, 0.0025 / dt) if ic_tmax is None else check_positive(
        "ic_tmax", ic_tmax)
    ic_threshold = check_range("ic_threshold", ic_threshold, 0.0, 0.1, lo_open=True)
    ln = lines
    rows_points = []
    for i, (x, y, z) in enumerate(ln.anchors(), start=1):
        rows_points.append(f"{i:<4d} Fixed    {x:.6f} {y:.6f} {z:.6f} 0 0 0 0")
    n = ln.n_lines
    for i, (x, y, z) in enumerate(ln.fairleads(), start=n + 1):
        rows_points.append(f"{i:<4d} Coupled  {x:.6f} {y:.6f} {z:.6f} 0 0 0 0")
    rows_lines = [f"{i:<4d} main {i} {i + n} {ln.unstretched_length:.6f} {segments} -"
                  for i in range(1, n + 1)]
    text = "\n".join([
        "--------------------- MoorDyn Input File ------------------------------------",
        "floatdamp: OC4 DeepCwind mooring (Robertson et al. 2014; OpenFAST r-test MoorDyn file)",
        "---------------------- LINE TYPES ------------------------------------------",
        "Name  Diam  MassDen  EA  BA/-zeta  EI  Cd  Ca  CdAx  CaAx",
        "(-)   (m)   (kg/m)   (N) (N-s/-)   (N-m^2) (-) (-) (-) (-)",
        f"main  {ln.diameter!r} {ln.mass_per_length!r} {ln.EA!r} {-ln.damping_ratio!r} 0 "
        f"{ln.Cd!r} {ln.Ca!r} {ln.CdAx!r} {ln.CaAx!r}",
        "---------------------- POINTS --------------------------------------------",
        "ID  Attachment  X  Y  Z  M  V  CdA  CA",
        "(-) (-)  (m)  (m)  (m)  (kg)  (m^3)  (m^2)  (-)",
        *rows_points,
        "---------------------- LINES ---------------------------------------------",
        "ID  LineType  AttachA  AttachB  UnstrLen  NumSegs  Outputs",
        "(-) (-)  (-)  (-)  (m)  (-)  (-)",
        *rows_lines,
        "---------------------- OPTIONS -------------------------------------------",
        "0          writeLog       - no log file",
        "1          disableOutput  - no console time stamps, no output channels",
        "1          disableOutTime - no console time stamps",
        f"{dt!r}     dtM            - internal time step (s)",
        "RK2        tScheme        - time integrator",
        f"{platform.g!r}  g              - gravity (m/s^2)",
        f"{platform.rho!r}  rho            - water density (kg/m^3)",
        f"{ln.anchor_depth!r}  WtrDpth        - water depth (m)",
        f"{ln.kbot!r}  kBot           - seabed stiffness (Pa/m)",
        f"{ln.cbot!r}  cBot           - seabed damping (Pa-s/m)",
        "0          ICgenDynamic   - stationary IC solver",
        "1.0        dtIC           - IC convergence check interval (s)",
        f"{ic_tmax!r}  TmaxIC         - IC time limit (s)",
        f"{ic_threshold!r}  threshIC       - IC relative tension change to converge",
        "------------------------- need this line ----------------------------------",
        "",
    ])
    path = Path(path)
    path.write_text(text)
    return path


# ---------------------------------------------------------------- MoorDyn coupling
def moordyn_shared_library() -> Path:
    """Path of the MoorDyn C library shipped in the ``moordyn`` wheel (for dlopen/bundling).

    The manylinux wheel (auditwheel) ships it as ``moordyn.libs/libmoordyn-<hash>.so.<ver>``
    next to the ``moordyn`` package (delvewheel on Windows uses the same folder, delocate on
    macOS ``moordyn/.dylibs``). It needs only libstdc++, libgcc_s, libm and libc."""
    import moordyn

    pkg = Path(moordyn.__file__).resolve().parent
    for folder in (pkg.parent / "moordyn.libs", pkg / ".dylibs"):
        hits = sorted(folder.glob("*moordyn*")) if folder.is_dir() else []
        if hits:
            return hits[0]
    raise FileNotFoundError("the moordyn wheel's shared library was not found")


#: relative distance of a step from k MoorDyn internal steps within which it is handed to
#: MoorDyn as exactly k of them (:func:`moordyn_grid_step`; FDMD_GRID_TOL of the native FMUs)
MOORDYN_GRID_TOL = 1e-9


@contextlib.contextmanager
def _quiet_stdio():
    """Send the process' stdout/stderr (file descriptors 1 and 2) to a temporary file.

    For ``MoorDyn_Create`` only: MoorDyn prints its banner to C++ ``cout`` before its
    verbosity can be set (afterwards its console output is off). Reading the input takes
    milliseconds; the section is serialised by :func:`floatdamp.console.console_lock`. The C stdio buffers
    are flushed before the descriptors are restored, so nothing leaks later. Yields a
    callable returning the captured text once the block has ended."""
    try:
        libc = ctypes.CDLL(None)
        flush = lambda: libc.fflush(None)  # noqa: E731
    except (OSError, AttributeError):  # pragma: no cover - non-POSIX
        flush = lambda: None  # noqa: E731
    captured = []
    with console_lock():
        for stream in (sys.stdout, sys.stderr):
            with contextlib.suppress(Exception):
                stream.flush()
        flush()
        saved = [os.dup(1), os.dup(2)]
        sink = tempfile.TemporaryFile(mode="w+b")
        try:
            os.dup2(sink.fileno(), 1)
            os.dup2(sink.fileno(), 2)
            yield lambda: "".join(captured)
        finally:
            flush()
            os.dup2(saved[0], 1)
            os.dup2(saved[1], 2)
            for fd in saved:
                os.close(fd)
            sink.seek(0)
            captured.append(sink.read().decode(errors="replace"))
            sink.close()




def moordyn_rest_state(platform: Platform = OC4, lines: MooringLines = OC4_MOORING,
                       segments: int = 20) -> bytes:
    """MoorDyn's serialised state of the lines built at rest (the fairleads held at their
    rest positions): what the native build measures the state layout on."""
    import moordyn

    with tempfile.TemporaryDirectory(prefix="floatdamp-moordyn-") as tmp:
        path = write_moordyn_input(Path(tmp) / "oc4.txt", platform, lines, segments=segments,
                                   dt=default_moordyn_dt(lines, segments))
        with _quiet_stdio():  # MoorDyn_Create prints its banner before it can be silenced
            system = moordyn.Create(str(path))
        try:
            moordyn.SetVerbosity(system, moordyn.LEVEL_NONE)
            moordyn.SetLogLevel(system, moordyn.LEVEL_NONE)
            r = lines.fairleads().ravel().tolist()
            if moordyn.Init(system, r, [0.0] * len(r)) != 0:
                raise RuntimeError("MoorDyn could not build the mooring at rest")
            return bytes(moordyn.Serialize(system))
        finally:
            moordyn.Close(system)
