"""Fatigue: damage-equivalent loads by rainflow counting, and their lifetime weighting.

Conventions (stated once, used by the load cases and the design load set):

* Cycles are counted by the ``rainflow`` package (ASTM E1049-85, half cycles weighted 0.5).
* Palmgren-Miner with one Woehler slope ``m`` and no endurance limit: the damage-equivalent
  load (DEL) of a record of duration T is the constant range that does the same damage in
  ``f_eq T`` cycles, ``DEL = (sum_i n_i S_i^m / (f_eq T))^(1/m)``, with ``f_eq = 1 Hz`` (the
  "1 Hz equivalent" of IEC 61400-13 / MLife).
* Woehler exponents: m = 4 for the welded steel tower base, m = 3 for the mooring lines
  (chain and wire; DNV-OS-E301 / DNV-RP-C203 slopes), overridable.
* Lifetime weighting over wind-speed bins j with probabilities p_j (Weibull, normalised over
  the bins simulated, i.e. over the operating time):
  ``DEL_life = (sum_j p_j DEL_j^m / sum_j p_j)^(1/m)``, again at 1 Hz.
"""
from __future__ import annotations

import math

import numpy as np

from floatdamp.errors import FloatdampInputError, check_positive

#: Woehler exponents of the structural loads (see the module docstring).
WOHLER_EXPONENTS = {"tower_base_moment": 4.0, "fairlead_tension": 3.0}
#: Equivalent-load frequency (Hz).
EQUIVALENT_FREQUENCY = 1.0


def _series(values) -> np.ndarray:
    x = np.asarray(values, dtype=float).ravel()
    if x.size < 2:
        raise FloatdampInputError("load series", f"{x.size} samples", "at least 2 samples")
    if not np.all(np.isfinite(x)):
        raise FloatdampInputError("load series", "non-finite samples", "finite values")
    return x


def rainflow_cycles(values) -> tuple[np.ndarray, np.ndarray]:
    """Ranges and counts (1 full cycle, 0.5 half cycle) of a load series."""
    import rainflow

    x = _series(values)
    cycles = list(rainflow.extract_cycles(x))
    if not cycles:
        return np.zeros(0), np.zeros(0)
    rng, _mean, count, _i, _j = (np.asarray(c, dtype=float) for c in zip(*cycles))
    return rng, count


def damage_equivalent_load(values, m: float, duration_s: float,
                           f_eq: float = EQUIVALENT_FREQUENCY) -> float:
    """The DEL of a load series over ``duration_s`` seconds (same unit as the load)."""
    m = check_positive("wohler_exponent", m)
    duration_s = check_positive("duration_s", duration_s)
    f_eq = check_positive("equivalent_frequency", f_eq)
    rng, count = rainflow_cycles(values)
    damage = float(np.sum(count * rng ** m))
    return (damage / (f_eq * duration_s)) ** (1.0 / m)


def weibull_bin_probabilities(wind_speeds, k: float = 2.0, mean: float = 10.0) -> np.ndarray:
    """Probability of each wind-speed bin, the bins bounded halfway between the given speeds
    (the outer ones extended by half the neighbouring spacing), for a Weibull distribution of
    shape ``k`` and mean ``mean`` (m/s)."""
    k = check_positive("weibull_k", k)
    mean = check_positive("weibull_mean", mean)
    v = np.asarray(wind_speeds, dtype=float).ravel()
    if v.size == 0 or not np.all(np.isfinite(v)) or np.any(v < 0):
        raise FloatdampInputError("wind_speeds", list(v), "finite speeds >= 0 m/s")
    if v.size > 1 and np.any(np.diff(v) <= 0):
        raise FloatdampInputError("wind_speeds", list(v), "increasing speeds")
    scale = mean / math.gamma(1.0 + 1.0 / k)
    if v.size == 1:
        return np.ones(1)
    mid = 0.5 * (v[1:] + v[:-1])
    edges = np.concatenate(([max(v[0] - (mid[0] - v[0]), 0.0)], mid,
                            [v[-1] + (v[-1] - mid[-1])]))
    cdf = 1.0 - np.exp(-(edges / scale) ** k)
    return np.diff(cdf)


def lifetime_del(dels, probabilities, m: float) -> float:
    """Probability-weighted DEL of several bins at the same equivalent frequency."""
    m = check_positive("wohler_exponent", m)
    d = np.asarray(dels, dtype=float).ravel()
    p = np.asarray(probabilities, dtype=float).ravel()
    if d.shape != p.shape or d.size == 0:
        raise FloatdampInputError("probabilities", f"{p.size} values", f"{d.size} values, one per DEL")
    if not (np.all(np.isfinite(d)) and np.all(d >= 0) and np.all(np.isfinite(p))
            and np.all(p >= 0) and p.sum() > 0):
        raise FloatdampInputError("probabilities", list(p), "finite values >= 0, not all 0")
    return float((np.sum(p * d ** m) / p.sum()) ** (1.0 / m))
