"""Linear (Airy) waves: the sea state and its realisation, and the conventions of its
excitation and water particle velocity (which the compiled engine evaluates in time;
``tests/python_reference/waves.py`` is their independent reference).

Conventions (SI, radians), defined here once:

* x downwind, z up from still water, origin on the platform centreline; the waves travel
  towards +x (heading 0, Capytaine's ``wave_direction = 0``, WAMIT's beta = 0).
* A sea is a sum of components ``j``: elevation at ``(x, t)``
  ``eta = sum_j a_j cos(omega_j t - k_j x + phi_j)``, ``omega_j^2 = g k_j tanh(k_j h)``.
* A component's excitation is ``Re(a_j X(omega_j) exp(i (omega_j t + phi_j)))`` with ``X`` the
  complex force per metre of amplitude in WAMIT's convention (the conjugate of Capytaine's,
  see :func:`floatdamp.hydrodynamics.hydro.HydroTable.excitation`).

Sea models (the FMU parameter ``wave_model``):

0. still water;
1. regular waves: one component, ``a = H / 2``, ``omega = 2 pi / T``, ``phi = 0`` (a crest at
   the origin at t = 0);
2. JONSWAP: the DNV-RP-C205 (2010, Sec. 3.5.5) spectrum with ``Hs``, ``Tp``, ``gamma``,
   :data:`N_COMPONENTS` components between :data:`BAND` times the peak frequency (cut to
   the hydrodynamic data), one per equal frequency bin at a random place inside it, with a
   random phase and the deterministic amplitude ``a_j = sqrt(2 S(omega_j) d_omega)``.
   Random frequencies inside the bins keep the record from repeating. The random numbers
   come from SplitMix64 seeded with ``wave_seed`` (:func:`splitmix64_uniform`), so that the
   native FMU's C code draws the same sea bit for bit.

Kinematics (for Morison drag): linear wave theory in finite depth at the drag points'
still-water positions (as HydroDyn evaluates them at the undisplaced nodes), no wave
stretching: points above still water take the velocity at z = 0. For a component,
``u = a omega cosh(k (z + h)) / sinh(k h) cos(theta)`` and
``w = -a omega sinh(k (z + h)) / sinh(k h) sin(theta)``, ``theta = omega t - k x + phi``.
"""
from __future__ import annotations

import math

import numpy as np

from ..errors import FloatdampInputError, bound_text

WAVE_MODELS = ("still water", "regular", "JONSWAP")
#: JONSWAP components.
N_COMPONENTS = 256
#: The JONSWAP components span these multiples of the peak frequency (the spectrum holds
#: more than 99.8 % of its variance there).
BAND = (0.5, 5.0)
#: A JONSWAP sea is refused when more than this fraction of its variance lies outside the
#: hydrodynamic data's frequencies (the components cannot be excited there).
MAX_VARIANCE_OUTSIDE = 0.03
#: Steepness limits: regular H / lambda < 1/7 (breaking), JONSWAP 2 pi Hs / (g Tp^2) <= 1/15
#: (DNV-RP-C205 Sec. 3.5.5.4, the limit of the steepest sea states).
MAX_STEEPNESS_REGULAR = 1.0 / 7.0
MAX_STEEPNESS_JONSWAP = 1.0 / 15.0
#: DNV-RP-C205: the JONSWAP form is reasonable for 1 <= gamma <= 7.
GAMMA_RANGE = (1.0, 7.0)
#: The default peak enhancement (DNV-RP-C205, IEC 61400-3).
JONSWAP_GAMMA = 3.3

_MASK = (1 << 64) - 1


def splitmix64_uniform(seed: int, n: int) -> np.ndarray:
    """``n`` uniform numbers in [0, 1) from SplitMix64 (Steele, Lea & Flood 2014) seeded with
    ``seed``: ``(z >> 11) * 2^-53`` of each 64-bit output. The native FMU's C code is the
    same recurrence, so both draw the same numbers."""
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


def jonswap(omega, hs: float, tp: float, gamma: float = 3.3) -> np.ndarray:
    """JONSWAP spectral density ``S(omega)`` in m^2 s/rad (DNV-RP-C205 Sec. 3.5.5):
    ``S = (1 - 0.287 ln gamma) S_PM gamma^exp(-(omega - wp)^2 / (2 sigma^2 wp^2))``,
    ``S_PM = 5/16 Hs^2 wp^4 omega^-5 exp(-5/4 (omega / wp)^-4)``, ``sigma`` 0.07 below the
    peak and 0.09 above it, ``wp = 2 pi / Tp``."""
    w = np.asarray(omega, float)
    wp = 2.0 * math.pi / tp
    with np.errstate(divide="ignore", over="ignore", invalid="ignore"):
        s_pm = 5.0 / 16.0 * hs ** 2 * wp ** 4 * w ** -5.0 * np.exp(-1.25 * (w / wp) ** -4.0)
        sigma = np.where(w <= wp, 0.07, 0.09)
        peak = gamma ** np.exp(-0.5 * ((w - wp) / (sigma * wp)) ** 2)
        s = (1.0 - 0.287 * math.log(gamma)) * s_pm * peak
    return np.where(w > 0.0, s, 0.0)


def _simpson(f, a: float, b: float, n: int = 2000) -> float:
    """Composite Simpson rule with ``n`` (even) intervals: fixed, so that the native FMU's C
    code reaches the same numbers."""
    x = np.linspace(a, b, n + 1)
    y = f(x)
    return float((b - a) / (3.0 * n) * (y[0] + y[-1] + 4.0 * y[1:-1:2].sum() + 2.0 * y[2:-1:2].sum()))


def jonswap_variance_fraction(lo: float, hi: float, tp: float, gamma: float) -> float:
    """Fraction of the JONSWAP variance between ``lo`` and ``hi`` (rad/s); the whole
    variance is taken over 0.2 to 20 times the peak frequency (outside: below 1e-4)."""
    wp = 2.0 * math.pi / tp
    f = lambda w: jonswap(w, 1.0, tp, gamma)  # noqa: E731  (Hs scales out)
    a, b = max(lo, 0.2 * wp), min(hi, 20.0 * wp)
    if b <= a:
        return 0.0
    return _simpson(f, a, b) / _simpson(f, 0.2 * wp, 20.0 * wp)


def wavenumber(omega, depth: float, g: float) -> np.ndarray:
    """Wavenumbers (rad/m) of the linear dispersion relation ``omega^2 = g k tanh(k h)``."""
    w = np.atleast_1d(np.asarray(omega, float))
    k = w ** 2 / g  # deep water start; Newton converges monotonically from above
    if math.isfinite(depth):
        k = np.maximum(k, w / math.sqrt(g * depth))
        for _ in range(50):
            t = np.tanh(k * depth)
            f = g * k * t - w ** 2
            df = g * t + g * k * depth * (1.0 - t ** 2)
            step = f / df
            k = k - step
            if np.all(np.abs(step) <= 1e-14 * k):
                break
    return k


class Sea:
    """A sea state and its realisation at the origin.

    Args:
        model: 0 still water, 1 regular, 2 JONSWAP (:data:`WAVE_MODELS`).
        height: H (regular) or Hs (JONSWAP), m, >= 0.
        period: T (regular) or Tp (JONSWAP), s, > 0.
        gamma: JONSWAP peak enhancement, in :data:`GAMMA_RANGE`.
        seed: JONSWAP random seed (any integer; taken modulo 2^64).
        omega_range: (lo, hi) rad/s where the excitation is known (the hydrodynamic data).
        depth, g: water depth (m) and gravity (m/s^2) of the dispersion relation.

    Attributes:
        omega, amplitude, phase, k: (N,) components (rad/s, m, rad, rad/m); empty in still
            water.
        d_omega: the JONSWAP bin width (rad/s); 0 otherwise.

    Raises FloatdampInputError naming the parameter and its allowed range.
    """

    def __init__(self, model: int = 0, height: float = 0.0, period: float = 10.0,
                 gamma: float = JONSWAP_GAMMA, seed: int = 1, *, omega_range=(0.05, 3.0),
                 depth: float = 200.0, g: float = 9.80665):
        if model not in (0, 1, 2) or isinstance(model, bool):
            raise FloatdampInputError("wave_model", model,
                                      "0 (still water), 1 (regular) or 2 (JONSWAP)")
        self.model = int(model)
        self.height = self._finite("wave_height", height, 0.0, 30.0, "[0, 30] m")
        self.period = self._finite("wave_period", period, 1e-9, 1e4, "> 0 s")
        self.gamma = self._finite("wave_gamma", gamma, *GAMMA_RANGE,
                                  f"[{GAMMA_RANGE[0]:g}, {GAMMA_RANGE[1]:g}]")
        self.seed = int(seed)
        self.depth, self.g = float(depth), float(g)
        lo, hi = (float(v) for v in omega_range)
        self.omega_range = (lo, hi)
        self.d_omega = 0.0
        empty = np.zeros(0)
        w = a = phi = empty
        if self.model == 1 and self.height > 0.0:
            w0 = 2.0 * math.pi / self.period
            if not lo <= w0 <= hi:
                raise FloatdampInputError(
                    "wave_period", period, f"[{2 * math.pi / hi:.4g}, {2 * math.pi / lo:.4g}] s "
                    f"for regular waves (2 pi / T inside the hydrodynamic data, "
                    f"{lo:g}-{hi:g} rad/s)")
            lam = 2.0 * math.pi / wavenumber(w0, self.depth, self.g)[0]
            if self.height / lam >= MAX_STEEPNESS_REGULAR:
                raise FloatdampInputError(
                    "wave_height", height, f"below {MAX_STEEPNESS_REGULAR * lam:.3g} m for "
                    f"T = {self.period:g} s (H / wavelength < 1/7: the wave breaks)")
            w, a, phi = np.array([w0]), np.array([0.5 * self.height]), np.zeros(1)
        elif self.model == 2 and self.height > 0.0:
            w, a, phi = self._jonswap(lo, hi)
        self.omega, self.amplitude, self.phase = w, a, phi
        self.k = wavenumber(w, self.depth, self.g) if w.size else empty

    @staticmethod
    def _finite(name, value, lo, hi, allowed):
        try:
            x = float(value)
        except (TypeError, ValueError):
            raise FloatdampInputError(name, value, allowed) from None
        if not (math.isfinite(x) and lo <= x <= hi):
            raise FloatdampInputError(name, value, allowed)
        return x

    def _jonswap(self, lo, hi):
        hs, tp, gamma = self.height, self.period, self.gamma
        steep = 2.0 * math.pi * hs / (self.g * tp ** 2)
        if steep > MAX_STEEPNESS_JONSWAP:
            raise FloatdampInputError(
                "wave_height", hs, f"at most {MAX_STEEPNESS_JONSWAP * self.g * tp ** 2 / (2 * math.pi):.3g} m "
                f"for Tp = {tp:g} s (steepness 2 pi Hs / (g Tp^2) <= 1/15, DNV-RP-C205)")
        wp = 2.0 * math.pi / tp
        w_lo, w_hi = max(BAND[0] * wp, lo), min(BAND[1] * wp, hi)
        inside = jonswap_variance_fraction(w_lo, w_hi, tp, gamma) if w_hi > w_lo else 0.0
        if inside < 1.0 - MAX_VARIANCE_OUTSIDE:
            t_min, t_max = self.jonswap_period_range(gamma, (lo, hi))
            raise FloatdampInputError(
                "wave_period", tp, f"[{t_min:.3g}, {t_max:.3g}] s for a JONSWAP sea with "
                f"gamma = {gamma:g} (at most {MAX_VARIANCE_OUTSIDE:.0%} of its variance outside "
                f"the hydrodynamic data, {lo:g}-{hi:g} rad/s)")
        n = N_COMPONENTS
        dw = (w_hi - w_lo) / n
        u = splitmix64_uniform(self.seed, 2 * n)
        w = w_lo + (np.arange(n) + u[:n]) * dw
        phi = 2.0 * math.pi * u[n:]
        a = np.sqrt(2.0 * jonswap(w, hs, tp, gamma) * dw)
        self.d_omega = dw
        return w, a, phi

    @staticmethod
    def jonswap_period_range(gamma: float, omega_range) -> tuple[float, float]:
        """(shortest, longest) Tp (s) whose JONSWAP variance lies within ``omega_range``
        (with the :data:`BAND` cut) to within :data:`MAX_VARIANCE_OUTSIDE`."""
        from scipy.optimize import brentq

        lo, hi = omega_range

        def excess(tp):
            wp = 2.0 * math.pi / tp
            a, b = max(BAND[0] * wp, lo), min(BAND[1] * wp, hi)
            inside = jonswap_variance_fraction(a, b, tp, gamma) if b > a else 0.0
            return inside - (1.0 - MAX_VARIANCE_OUTSIDE)

        t_mid = 2.0 * math.pi / math.sqrt(lo * hi)
        t_min = brentq(excess, 2.0 * math.pi / hi * 0.2, t_mid) if excess(t_mid) > 0 else t_mid
        t_max = brentq(excess, t_mid, 2.0 * math.pi / lo * 5.0) if excess(t_mid) > 0 else t_mid
        return t_min, t_max

    @staticmethod
    def jonswap_limits_text(field: str, height: float, period: float, gamma: float,
                            omega_range, g: float = 9.80665) -> str | None:
        """The allowed values of a refused JONSWAP ``wave_height`` or ``wave_period`` with
        their limits exact to 4 digits rounded inwards (the printed limit is accepted), for
        the command line; the FMU messages (the same in the native FMU's C) keep their
        rounding. None when the field is another one."""
        lo, hi = omega_range
        if field == "wave_period" and height == 0:
            return "(0, 10000] s"
        if field == "wave_period" and height > 0:
            t_min, t_max = Sea.jonswap_period_range(gamma, (lo, hi))
            return (f"[{bound_text(t_min, 'lower')}, {bound_text(t_max, 'upper')}] s for a "
                    f"JONSWAP sea with gamma = {gamma:g} (at most {MAX_VARIANCE_OUTSIDE:.0%} "
                    f"of its variance outside the hydrodynamic data, {lo:g}-{hi:g} rad/s)")
        if field == "wave_height" and math.isfinite(period) and period > 0:
            limit = MAX_STEEPNESS_JONSWAP * g * period ** 2 / (2 * math.pi)
            return (f"at most {bound_text(min(limit, 30.0), 'upper')} m for Tp = {period:g} s "
                    + ("(steepness 2 pi Hs / (g Tp^2) <= 1/15, DNV-RP-C205)" if limit < 30
                       else "(the FMUs' range [0, 30] m)"))
        return None

    @property
    def still(self) -> bool:
        return self.omega.size == 0

    @property
    def variance(self) -> float:
        """Variance of the realised elevation, m^2 (``sum a_j^2 / 2``)."""
        return float(0.5 * np.sum(self.amplitude ** 2))

    def elevation(self, t, x: float = 0.0):
        """Elevation (m) at ``x`` (m) and time(s) ``t`` (s); same shape as ``t``."""
        t = np.asarray(t, float)
        if self.still:
            return np.zeros_like(t)
        arg = np.multiply.outer(t, self.omega) - self.k * x + self.phase
        return np.cos(arg) @ self.amplitude

    def spectrum(self, omega) -> np.ndarray:
        """The target spectral density at ``omega`` (m^2 s/rad); JONSWAP only."""
        if self.model != 2:
            raise FloatdampInputError("wave_model", self.model, "2 (JONSWAP) for a spectrum")
        return jonswap(omega, self.height, self.period, self.gamma)
