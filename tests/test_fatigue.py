"""Damage-equivalent loads: known DELs of constant-amplitude and block loadings, Miner's sum,
invariances, and the Weibull weighting of wind-speed bins."""
import math

import numpy as np
import pytest

from floatdamp.errors import FloatdampInputError
from floatdamp.harness.system.fatigue import (damage_equivalent_load, lifetime_del, rainflow_cycles,
                             weibull_bin_probabilities)


def _cosine(amplitude, frequency, cycles, fs=50.0, mean=0.0):
    t = np.arange(0.0, cycles / frequency + 0.5 / fs, 1.0 / fs)
    return t, mean + amplitude * np.cos(2 * math.pi * frequency * t)


@pytest.mark.parametrize("m", [3.0, 4.0, 10.0])
def test_constant_amplitude_sinusoid_has_its_known_del(m):
    # N cycles of range 2A in T seconds: DEL = 2A (N / T)^(1/m) = 2A f^(1/m) at 1 Hz
    amplitude, f, n = 3.0e6, 0.1, 60
    t, x = _cosine(amplitude, f, n)
    duration = n / f
    assert damage_equivalent_load(x, m, duration) == pytest.approx(
        2 * amplitude * f ** (1 / m), rel=1e-4)
    rng, count = rainflow_cycles(x)
    assert count.sum() == pytest.approx(n, abs=0.5)


def test_block_loading_follows_miners_sum():
    # 40 cycles of range 2 A1 then 200 of range 2 A2: damage adds, cycle by cycle
    _, big = _cosine(5.0, 0.05, 40)
    _, small = _cosine(1.0, 0.25, 200)
    x = np.concatenate((big, small[1:]))
    m, duration = 4.0, 40 / 0.05 + 200 / 0.25
    expected = ((40 * 10.0 ** m + 200 * 2.0 ** m) / duration) ** (1 / m)
    assert damage_equivalent_load(x, m, duration) == pytest.approx(expected, rel=2e-3)


def test_del_scales_with_the_load_and_ignores_its_mean():
    rng = np.random.default_rng(7)
    x = np.cumsum(rng.standard_normal(5000))
    d = damage_equivalent_load(x, 4.0, 500.0)
    assert damage_equivalent_load(-3.0 * x, 4.0, 500.0) == pytest.approx(3.0 * d, rel=1e-12)
    assert damage_equivalent_load(x + 1e3, 4.0, 500.0) == pytest.approx(d, rel=1e-9)
    assert damage_equivalent_load(np.full(100, 2.5), 4.0, 10.0) == 0.0


def test_weibull_bins_sum_to_the_covered_probability():
    v = np.arange(4.0, 25.0, 2.0)           # bins [3, 5] ... [23, 25]
    p = weibull_bin_probabilities(v, k=2.0, mean=10.0)
    scale = 10.0 / math.gamma(1.5)          # Rayleigh: F(V) = 1 - exp(-pi/4 (V/10)^2)
    assert scale == pytest.approx(20.0 / math.sqrt(math.pi))
    covered = math.exp(-math.pi / 4 * 0.3 ** 2) - math.exp(-math.pi / 4 * 2.5 ** 2)
    assert p.sum() == pytest.approx(covered, rel=1e-12)
    assert p[0] == pytest.approx(math.exp(-math.pi / 4 * 0.09) - math.exp(-math.pi / 4 * 0.25))
    assert int(np.argmax(p)) == 2           # the 8 m/s bin: the Rayleigh mode is 8.0 m/s


def test_lifetime_del_weights_damage_not_loads():
    assert lifetime_del([7.0, 7.0, 7.0], [0.2, 0.5, 0.1], 4.0) == pytest.approx(7.0)
    # one bin of twice the DEL and equal weight: ((1 + 16) / 2)^(1/4)
    assert lifetime_del([1.0, 2.0], [0.5, 0.5], 4.0) == pytest.approx((17 / 2) ** 0.25)


@pytest.mark.parametrize("call, field", [
    (lambda: damage_equivalent_load([0.0, 1.0, 0.0], 0.0, 10.0), "wohler_exponent"),
    (lambda: damage_equivalent_load([0.0, np.nan, 0.0], 4.0, 10.0), "load series"),
    (lambda: damage_equivalent_load([0.0, 1.0], 4.0, -1.0), "duration_s"),
    (lambda: weibull_bin_probabilities([4.0, 4.0]), "wind_speeds"),
    (lambda: weibull_bin_probabilities([4.0, 6.0], k=0.0), "weibull_k"),
    (lambda: lifetime_del([1.0], [0.0], 3.0), "probabilities"),
])
def test_bad_input_names_the_field(call, field):
    with pytest.raises(FloatdampInputError) as err:
        call()
    assert err.value.field == field
