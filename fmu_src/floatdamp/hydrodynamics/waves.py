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
   come from SplitMix64 seeded with ``wave_seed`` (:func:`splitmix64_uniform`).

The sea's refusals, its components, the JONSWAP density and the dispersion relation are the
engine's kernels (:mod:`floatdamp.engine.kernels`), so that this module and the native FMUs
draw the same sea bit for bit; the JONSWAP peak period's exact range is this module's
(the FMUs carry a table of it, computed at build).

Kinematics (for Morison drag): linear wave theory in finite depth at the drag points'
still-water positions (as HydroDyn evaluates them at the undisplaced nodes), no wave
stretching: points above still water take the velocity at z = 0. For a component,
``u = a omega cosh(k (z + h)) / sinh(k h) cos(theta)`` and
``w = -a omega sinh(k (z + h)) / sinh(k h) sin(theta)``, ``theta = omega t - k x + phi``.
"""
from __future__ import annotations

import math

import numpy as np

from ..engine import kernels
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



def splitmix64_uniform(seed: int, n: int) -> np.ndarray:
    """``n`` uniform numbers in [0, 1) from SplitMix64 (Steele, Lea & Flood 2014) seeded with
    ``seed`` (taken modulo 2^64): ``(z >> 11) * 2^-53`` of each 64-bit output (the engine's
    kernel)."""
    return kernels.splitmix64_uniform(seed, n)


def jonswap(omega, hs: float, tp: float, gamma: float = JONSWAP_GAMMA) -> np.ndarray:
    """JONSWAP spectral density ``S(omega)`` in m^2 s/rad (DNV-RP-C205 Sec. 3.5.5), the
    shape of ``omega``, 0 at omega <= 0:
    ``S = (1 - 0.287 ln gamma) S_PM gamma^exp(-(omega - wp)^2 / (2 sigma^2 wp^2))``,
    ``S_PM = 5/16 Hs^2 wp^4 omega^-5 exp(-5/4 (omega / wp)^-4)``, ``sigma`` 0.07 below the
    peak and 0.09 above it, ``wp = 2 pi / Tp`` (the engine's kernel)."""
    return kernels.jonswap(omega, hs, tp, gamma)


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


def jonswap_band(tp: float, omega_range) -> tuple[float, float]:
    """The components' band (rad/s): :data:`BAND` times the peak frequency, cut to
    ``omega_range`` (the hydrodynamic data)."""
    wp = 2.0 * math.pi / tp
    return max(BAND[0] * wp, omega_range[0]), min(BAND[1] * wp, omega_range[1])


def band_variance_fraction(tp: float, gamma: float, omega_range) -> float:
    """Fraction of the JONSWAP variance that the components carry (:func:`jonswap_band`)."""
    return jonswap_variance_fraction(*jonswap_band(tp, omega_range), tp, gamma)


def wavenumber(omega, depth: float, g: float) -> np.ndarray:
    """Wavenumbers (rad/m) of the linear dispersion relation ``omega^2 = g k tanh(k h)``, by
    Newton from the deep-water value (the engine's kernel)."""
    return kernels.wavenumbers(omega, g, depth)


def sea_rules(depth: float, g: float) -> kernels.SeaRules:
    """This module's rules of a sea state, for the engine's kernels."""
    return kernels.SeaRules(BAND[0], BAND[1], MAX_STEEPNESS_REGULAR, MAX_STEEPNESS_JONSWAP,
                            GAMMA_RANGE[0], GAMMA_RANGE[1], g, depth)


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
        try:  # its range is checked with the sea's other rules, in the kernel
            self.gamma = float(gamma)
        except (TypeError, ValueError):
            raise FloatdampInputError("wave_gamma", gamma, "a real number") from None
        self.seed = int(seed)
        self.depth, self.g = float(depth), float(g)
        lo, hi = (float(v) for v in omega_range)
        self.omega_range = (lo, hi)
        self.d_omega = 0.0
        rules = sea_rules(self.depth, self.g)
        refused = kernels.sea_refusal(rules, self.model, self.height, self.period, self.gamma,
                                      lo, hi)
        if refused is not None:
            given = {"wave_height": height, "wave_period": period, "wave_gamma": gamma}
            raise FloatdampInputError(refused[0], given[refused[0]], refused[1])
        empty = np.zeros(0)
        w = a = phi = empty
        if self.model == 1 and self.height > 0.0:
            w, a = np.array([2.0 * math.pi / self.period]), np.array([0.5 * self.height])
            phi = np.zeros(1)
        elif self.model == 2 and self.height > 0.0:
            self._check_jonswap_period(lo, hi)
            w, a, phi, self.d_omega = kernels.jonswap_components(
                rules, self.height, self.period, self.gamma, self.seed, lo, hi, N_COMPONENTS)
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

    def _check_jonswap_period(self, lo, hi):
        tp, gamma = self.period, self.gamma
        if band_variance_fraction(tp, gamma, (lo, hi)) < 1.0 - MAX_VARIANCE_OUTSIDE:
            t_min, t_max = self.jonswap_period_range(gamma, (lo, hi))
            raise FloatdampInputError(
                "wave_period", tp, f"[{t_min:.3g}, {t_max:.3g}] s for a JONSWAP sea with "
                f"gamma = {gamma:g} (at most {MAX_VARIANCE_OUTSIDE:.0%} of its variance outside "
                f"the hydrodynamic data, {lo:g}-{hi:g} rad/s)")

    @staticmethod
    def jonswap_period_range(gamma: float, omega_range) -> tuple[float, float]:
        """(shortest, longest) Tp (s) whose JONSWAP variance lies within ``omega_range``
        (with the :data:`BAND` cut) to within :data:`MAX_VARIANCE_OUTSIDE`."""
        from scipy.optimize import brentq

        lo, hi = omega_range

        def excess(tp):
            return band_variance_fraction(tp, gamma, (lo, hi)) - (1.0 - MAX_VARIANCE_OUTSIDE)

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
