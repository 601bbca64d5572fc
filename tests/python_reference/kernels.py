"""Independent Python references of the engine's kernels that the package calls for its own
numbers (:mod:`floatdamp.engine.kernels`): the SplitMix64 draws, the JONSWAP density, the
dispersion relation, a sea's refusals and components, the catenary's start and Newton
solve. numpy and plain Python, written from the formulas of
:mod:`floatdamp.hydrodynamics.waves` and :mod:`floatdamp.hydrodynamics.mooring`; the catenary
residual from the generated Python closed forms (the C takes the generated C ones).
"""
from __future__ import annotations

import math

import numpy as np

from floatdamp.hydrodynamics import waves
from floatdamp.mechanics._generated.catenary import catenary_grounded, catenary_suspended

_MASK = (1 << 64) - 1


def splitmix64_uniform(seed: int, n: int) -> np.ndarray:
    state = int(seed) & _MASK
    out = np.empty(n)
    for i in range(n):
        state = (state + 0x9E3779B97F4A7C15) & _MASK
        z = state
        z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & _MASK
        z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & _MASK
        z ^= z >> 31
        out[i] = (z >> 11) * 2.0 ** -53
    return out


def jonswap(omega, hs: float, tp: float, gamma: float) -> np.ndarray:
    w = np.asarray(omega, float)
    wp = 2.0 * math.pi / tp
    with np.errstate(divide="ignore", over="ignore", invalid="ignore"):
        s_pm = 5.0 / 16.0 * hs ** 2 * wp ** 4 * w ** -5.0 * np.exp(-1.25 * (w / wp) ** -4.0)
        sigma = np.where(w <= wp, 0.07, 0.09)
        peak = gamma ** np.exp(-0.5 * ((w - wp) / (sigma * wp)) ** 2)
        s = (1.0 - 0.287 * math.log(gamma)) * s_pm * peak
    return np.where(w > 0.0, s, 0.0)


def wavenumber(omega, depth: float, g: float) -> np.ndarray:
    w = np.atleast_1d(np.asarray(omega, float))
    k = w ** 2 / g
    if math.isfinite(depth):
        k = np.maximum(k, w / math.sqrt(g * depth))
        for _ in range(50):
            t = np.tanh(k * depth)
            step = (g * k * t - w ** 2) / (g * t + g * k * depth * (1.0 - t ** 2))
            k = k - step
            if np.all(np.abs(step) <= 1e-14 * k):
                break
    return k


def sea_refusal(model, height, period, gamma, lo, hi, depth, g):
    """None or (parameter, allowed values), the JONSWAP peak period's range apart."""
    g_lo, g_hi = waves.GAMMA_RANGE
    if not g_lo <= gamma <= g_hi:
        return "wave_gamma", f"[{g_lo:g}, {g_hi:g}]"
    if model == 1 and height > 0:
        w0 = 2.0 * math.pi / period
        if not lo <= w0 <= hi:
            return "wave_period", (f"[{2 * math.pi / hi:.4g}, {2 * math.pi / lo:.4g}] s for "
                                   "regular waves (2 pi / T inside the hydrodynamic data, "
                                   f"{lo:g}-{hi:g} rad/s)")
        lam = 2.0 * math.pi / wavenumber(w0, depth, g)[0]
        if height / lam >= waves.MAX_STEEPNESS_REGULAR:
            return "wave_height", (f"below {waves.MAX_STEEPNESS_REGULAR * lam:.3g} m for "
                                   f"T = {period:g} s (H / wavelength < 1/7: the wave breaks)")
    if model == 2 and height > 0:
        limit = waves.MAX_STEEPNESS_JONSWAP * g * period ** 2 / (2 * math.pi)
        if 2.0 * math.pi * height / (g * period ** 2) > waves.MAX_STEEPNESS_JONSWAP:
            return "wave_height", (f"at most {limit:.3g} m for Tp = {period:g} s (steepness "
                                   "2 pi Hs / (g Tp^2) <= 1/15, DNV-RP-C205)")
    return None


def jonswap_components(hs, tp, gamma, seed, lo, hi, n):
    """(omega, amplitude, phase, d_omega) of the n components of a JONSWAP sea."""
    wp = 2.0 * math.pi / tp
    w_lo, w_hi = max(waves.BAND[0] * wp, lo), min(waves.BAND[1] * wp, hi)
    dw = (w_hi - w_lo) / n
    u = splitmix64_uniform(seed, 2 * n)
    w = w_lo + (np.arange(n) + u[:n]) * dw
    return w, np.sqrt(2.0 * jonswap(w, hs, tp, gamma) * dw), 2.0 * math.pi * u[n:], dw


def catenary_residual(H, V, xf, zf, L, w, EA):
    form = catenary_suspended if V > w * L else catenary_grounded
    x, z, dxdH, dxdV, dzdV = form(H, V, L, w, EA)
    return x - xf, z - zf, dxdH, dxdV, dzdV


def catenary_initial_guess(xf, zf, L, w):
    """Peyrot & Goulois' start (taut, the chord at least L long: their 0.2)."""
    if xf == 0.0:
        lam = 1e6
    else:
        arg = 3.0 * ((L * L - zf * zf) / (xf * xf) - 1.0)
        lam = math.sqrt(arg) if arg > 0.0 and math.sqrt(xf * xf + zf * zf) < L else 0.2
    return max(abs(w * xf / (2.0 * lam)), 1.0), 0.5 * w * (zf / math.tanh(lam) + L)


def catenary_solve(xf, zf, L, w, EA, H, V, tol, max_iter):
    """Newton, each step halved until H, V > 0 and |x - xF| + |z - zF| falls; None if it
    does not converge to tol L in max_iter iterations."""
    tol = tol * L
    if not (H > 0.0 and math.isfinite(H) and math.isfinite(V)):
        return None
    rx, rz, a, b, d = catenary_residual(H, V, xf, zf, L, w, EA)
    norm = abs(rx) + abs(rz)
    for _ in range(max_iter):
        if not math.isfinite(norm):
            return None
        if norm <= tol:
            return H, V
        det = a * d - b * b
        if not (math.isfinite(det) and det != 0.0):
            return None
        dH, dV = -(d * rx - b * rz) / det, -(a * rz - b * rx) / det
        lam = 1.0
        for _ in range(40):
            Hn, Vn = H + lam * dH, V + lam * dV
            if Hn > 0.0 and Vn > 0.0:
                rxn, rzn, an, bn, dn = catenary_residual(Hn, Vn, xf, zf, L, w, EA)
                normn = abs(rxn) + abs(rzn)
                if normn < norm:
                    break
            lam *= 0.5
        else:
            return None
        H, V, rx, rz, a, b, d, norm = Hn, Vn, rxn, rzn, an, bn, dn, normn
    return (H, V) if norm <= tol else None


def pose_points(q, qd, offsets, zG: float):
    """Flat positions and velocities (3 n) and the levers (X', Z') of the body points of
    ``offsets`` on the planar pose (plain Python: the reference couplings' hot path)."""
    x1, z1, th = q
    xd, zd, thd = qd
    c, s = math.cos(th), math.sin(th)
    r, v, lev = [], [], []
    for X, Y, Z in offsets:
        lx, lz = X * c + Z * s, -X * s + Z * c
        r += (x1 + lx, Y, zG + z1 + lz)
        v += (xd + thd * lz, 0.0, zd - thd * lx)  # v_G + omega x lever, omega = thd e_y
        lev.append((lx, lz))
    return r, v, lev


def moment_sum(lev, f) -> tuple[float, float, float]:
    """Load about the CG of the flat forces f (3 n) at the levers (X', Z')."""
    Fx = Fz = My = 0.0
    for i, (lx, lz) in enumerate(lev):
        fx, fz = f[3 * i], f[3 * i + 2]
        Fx += fx
        Fz += fz
        My += lz * fx - lx * fz
    return Fx, Fz, My


def catenary_spread(anchors, x, start, L, w, EA, tol, max_iter):
    """(forces (n, 3), tensions (n,), solutions) of the lines to the fairleads x (n, 3),
    each from its start and then Peyrot and Goulois'; i + 1 for the first line no catenary
    reaches."""
    f, tension, sols = [], [], []
    for i, ((ax, ay, az), (fx, fy, fz), st) in enumerate(zip(anchors, x, start)):
        dx, dy, zf = fx - ax, fy - ay, fz - az
        xf = math.sqrt(dx * dx + dy * dy)
        if not (xf > 0.0 and zf > 0.0):
            return i + 1
        sol = catenary_solve(xf, zf, L, w, EA, *st, tol, max_iter)
        if sol is None:
            sol = catenary_solve(xf, zf, L, w, EA, *catenary_initial_guess(xf, zf, L, w),
                                 tol, max_iter)
        if sol is None:
            return i + 1
        H, V = sol
        f.append((-H * dx / xf, -H * dy / xf, -V))
        tension.append(math.sqrt(H * H + V * V))
        sols.append(sol)
    return np.array(f), np.array(tension), sols
