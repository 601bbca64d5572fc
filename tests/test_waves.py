"""Waves: the JONSWAP sea and its realisation, linear wave kinematics, the Capytaine wave
excitation against WAMIT, and the platform's response to regular waves against the
frequency domain."""
import math
from pathlib import Path

import numpy as np
import pytest

from python_reference.engine import PlatformStepper
from python_reference.waves import WaveKinematics
from floatdamp.hydrodynamics import wamit
from floatdamp.hydrodynamics.hydro import shipped_table
from floatdamp.hydrodynamics.waves import Sea, jonswap, splitmix64_uniform, wavenumber
from floatdamp.errors import FloatdampInputError
from floatdamp.platform import OC4

G = 9.80665
WAMIT_3 = Path(__file__).resolve().parents[2] / "shared/reference/oc4-wamit/trimmed/marin_semi_trimmed.3"


# ------------------------------------------------------------------ sea state
def test_splitmix64_matches_the_reference_sequence():
    # SplitMix64 seeded with 0: 0xe220a8397b1dcdaf, 0x6e789e6aa1b965f4, 0x06c45d188009454f
    ref = [0xE220A8397B1DCDAF, 0x6E789E6AA1B965F4, 0x06C45D188009454F]
    assert np.array_equal(splitmix64_uniform(0, 3), [(r >> 11) * 2.0 ** -53 for r in ref])


@pytest.mark.parametrize("gamma", [1.0, 3.3, 7.0])
def test_jonswap_holds_hs_and_peaks_at_tp(gamma):
    from scipy.integrate import quad

    hs, tp = 4.0, 9.0
    m0 = quad(lambda w: float(jonswap(w, hs, tp, gamma)), 0.05, 30.0, limit=400,
              points=[2 * math.pi / tp])[0]
    # DNV-RP-C205's normalisation 1 - 0.287 ln(gamma) is good to about 1 %
    assert 4.0 * math.sqrt(m0) == pytest.approx(hs, rel=0.01)
    w = np.linspace(0.3, 1.5, 12001)
    assert w[np.argmax(jonswap(w, hs, tp, gamma))] == pytest.approx(2 * math.pi / tp, abs=2e-4)


def test_a_jonswap_realisation_has_the_target_hs_and_spectrum():
    from scipy.integrate import quad
    from scipy.signal import welch

    hs, tp, gamma = 5.0, 10.0, 3.3
    sea = Sea(2, hs, tp, gamma, seed=11, omega_range=(0.05, 3.0))
    dt = 0.25
    t = np.arange(0.0, 4 * 3600.0, dt)  # 4 h
    eta = sea.elevation(t)
    assert 4.0 * eta.std() == pytest.approx(hs, rel=0.03)
    f, p = welch(eta, fs=1 / dt, nperseg=4096)
    w, s_meas = 2 * math.pi * f, p / (2 * math.pi)  # one-sided, per rad/s
    dw = w[1] - w[0]
    # variance in 0.1 rad/s bands from 0.4 to 1.4 rad/s (the peak is at 0.63): within 12 %
    for lo in np.arange(0.4, 1.4, 0.1):
        m = (w >= lo) & (w < lo + 0.1)
        target = quad(lambda x: float(jonswap(x, hs, tp, gamma)), w[m][0] - dw / 2,
                      w[m][-1] + dw / 2)[0]
        assert s_meas[m].sum() * dw == pytest.approx(target, rel=0.12), lo
    # another seed: another record, the same statistics
    other = Sea(2, hs, tp, gamma, seed=12, omega_range=(0.05, 3.0)).elevation(t)
    assert abs(np.corrcoef(eta, other)[0, 1]) < 0.05
    assert 4.0 * other.std() == pytest.approx(hs, rel=0.03)


def test_regular_waves_are_one_cosine_with_its_crest_at_the_origin_at_zero():
    sea = Sea(1, 4.0, 12.0, omega_range=(0.05, 3.0))
    t = np.linspace(0.0, 50.0, 11)
    assert np.allclose(sea.elevation(t), 2.0 * np.cos(2 * math.pi / 12.0 * t), atol=1e-12)
    assert Sea(0, 4.0, 12.0).elevation(t).tolist() == [0.0] * 11
    assert Sea(2, 0.0, 12.0).still


@pytest.mark.parametrize("kwargs, field, text", [
    (dict(model=1, height=2.0, period=2.0), "wave_period", "[2.094, 125.7] s"),
    (dict(model=1, height=20.0, period=5.0), "wave_height", "1/7"),
    (dict(model=2, height=3.0, period=4.0), "wave_height", "1/15"),
    (dict(model=2, height=0.5, period=3.0), "wave_period", "s for a JONSWAP sea"),
    (dict(model=3, height=1.0, period=10.0), "wave_model", "0 (still water)"),
    (dict(model=2, height=1.0, period=10.0, gamma=9.0), "wave_gamma", "[1, 7]"),
    (dict(model=2, height=float("nan"), period=10.0), "wave_height", "[0, 30] m"),
])
def test_seas_the_data_cannot_carry_are_refused_by_name(kwargs, field, text):
    with pytest.raises(FloatdampInputError) as err:
        Sea(omega_range=(0.05, 3.0), **kwargs)
    assert field in str(err.value) and text in str(err.value)


# ------------------------------------------------------------------ kinematics
def test_dispersion_relation_and_its_deep_water_limit():
    w = np.array([0.2, 0.5, 1.0, 2.0])
    k = wavenumber(w, 200.0, G)
    assert np.allclose(G * k * np.tanh(200.0 * k), w ** 2, rtol=1e-13)
    assert k[-1] == pytest.approx(w[-1] ** 2 / G, rel=1e-12)  # kh = 82: deep water
    assert k[0] > w[0] ** 2 / G  # kh = 0.8: finite depth makes the wave shorter


def test_airy_velocity_amplitude_phase_decay_and_continuity():
    sea = Sea(1, 2.0, 8.0, omega_range=(0.05, 3.0))
    w, k, a = sea.omega[0], sea.k[0], 1.0
    x0, z0, d = 5.0, -6.0, 1e-3
    pts = [(x0, 0, z0), (x0 + d, 0, z0), (x0 - d, 0, z0), (x0, 0, z0 + d), (x0, 0, z0 - d),
           (x0, 0, 0.0), (x0, 0, 3.0)]
    kin = WaveKinematics(sea, pts)
    t = 1.7
    v = kin.velocity(t)
    th = w * t - k * x0
    # deep water here (kh = 12.6): u = a w e^{kz} cos(theta), w = -a w e^{kz} sin(theta)
    assert v[0, 0] == pytest.approx(a * w * math.exp(k * z0) * math.cos(th), rel=1e-9)
    assert v[0, 2] == pytest.approx(-a * w * math.exp(k * z0) * math.sin(th), rel=1e-9)
    assert v[0, 1] == 0.0
    # incompressible: du/dx + dw/dz = 0
    div = (v[1, 0] - v[2, 0]) / (2 * d) + (v[3, 2] - v[4, 2]) / (2 * d)
    assert abs(div) < 1e-6 * a * w * k
    # at the surface w is d eta / dt
    assert v[5, 2] == pytest.approx(-a * w * math.sin(th), rel=1e-9)
    assert v[5, 0] == pytest.approx(a * w * math.cos(th), rel=1e-9)
    assert np.array_equal(v[6], v[5])  # no stretching: above still water as at z = 0


# ------------------------------------------------------------------ excitation
@pytest.fixture(scope="module")
def table():
    t = shipped_table()
    assert t.X is not None, "the shipped dataset has the wave excitation"
    return t


def test_excitation_agrees_with_wamit(table):
    if not WAMIT_3.exists():
        pytest.skip("../shared/reference is not present")
    w3, heads, Xw = wamit.read_3(WAMIT_3)
    assert heads[0] == 0.0
    ours = table.excitation(w3, OC4) @ np.linalg.inv(table._to_cg(OC4))  # back to the SWL
    for j, dof in enumerate((0, 2, 4)):
        ref = Xw[:, 0, dof]
        mag = np.abs(ours[:, j]) / np.abs(ref)
        phase = np.degrees(np.angle(ours[:, j] / ref))
        assert np.all(np.abs(mag - 1.0) < 0.05), (dof, mag)
        assert np.all(np.abs(phase) < 10.0), (dof, phase)


def test_excitation_is_about_the_cg_and_refuses_frequencies_outside_the_data(table):
    lo, hi = table.frequency_range
    X = table.excitation([0.5], OC4)[0]
    X_swl = table.excitation([0.5], OC4) @ np.linalg.inv(table._to_cg(OC4))
    # the pitch moment about the CG is the one about the SWL origin plus the lever of the
    # surge force: the origin lies -zG above the CG, M_cg = M_O - zG F_x (M_y = z F_x - x F_z)
    assert X[2] == pytest.approx(X_swl[0, 2] - OC4.zG * X_swl[0, 0], rel=1e-12)
    with pytest.raises(FloatdampInputError, match="omega"):
        table.excitation([hi * 1.01])


def _stepper(wave_model, height, period, **values):
    s = PlatformStepper("baseline")
    for name, value in dict(wave_model=wave_model, wave_height=height, wave_period=period,
                            **values).items():
        assert s.set(name, value) is None
    return s


@pytest.mark.parametrize("omega", [0.5, 0.79, 1.26])
def test_regular_wave_response_equals_the_frequency_domain_rao(table, omega):
    """Linear model (Cummins radiation, linearised mooring): the time-domain steady state
    in regular waves equals [-w^2 (M + A(w)) + i w B(w) + K]^-1 X(w) a with the BEM's A, B."""
    H = 2.0
    s = _stepper(1, H, 2 * math.pi / omega, radiation_model=1, mooring_model=1)
    assert s.initialize() is None
    lin = s.model.linear()
    X = table.excitation([omega], OC4)[0]
    # start on the linear model's own steady state: no transient, any error shows at once
    xhat = lin.frequency_response([omega])[0] @ (X * H / 2)
    s.x = xhat.real
    s._update_outputs(s._inputs())
    dt, n = 0.025, int(round(4 * 2 * math.pi / omega / 0.025))
    rows = []
    for i in range(n):
        assert s.step(i * dt, dt) is None
        rows.append(s.outputs[:3])
    t = dt * np.arange(1, n + 1)
    q = np.array(rows)
    basis = np.column_stack([np.cos(omega * t), -np.sin(omega * t)])
    amp = np.linalg.lstsq(basis, q, rcond=None)[0]
    measured = amp[0] + 1j * amp[1]
    # physical RAO with the BEM coefficients at omega (the fit's error stays below 2 %)
    A, B, K = table.coefficients(omega, OC4, mooring=True)
    M = np.diag([OC4.m1, OC4.m1, OC4.J1])
    rao = np.linalg.solve(-omega ** 2 * (M + A) + 1j * omega * B + K, X * H / 2)
    for j in range(3):
        assert abs(measured[j] - rao[j]) < 0.02 * abs(rao[j]), (j, measured[j], rao[j])
    # and the elevation output is the regular wave at the origin
    elevation = s.outputs[s.output_names.index("wave_elevation")]
    assert elevation == pytest.approx(H / 2 * math.cos(omega * t[-1]), abs=1e-9)


def test_host_steps_longer_than_the_wave_substep_give_the_same_response(table):
    runs = {}
    for dt in (0.05, 0.5):
        s = _stepper(2, 4.0, 10.0, wave_seed=3)
        assert s.initialize() is None
        n = int(round(60.0 / dt))
        for i in range(n):
            assert s.step(i * dt, dt) is None
        runs[dt] = np.array(s.outputs[:3])
    assert np.allclose(runs[0.5], runs[0.05], rtol=1e-9, atol=1e-12)


def test_drag_takes_the_relative_velocity_of_the_waves(table):
    s = _stepper(1, 4.0, 10.0, viscous_drag=True)
    assert s.initialize() is None
    drag = s.model.drag_model
    # t = 0: a crest at the origin; the 156 m wave moves the water downwind under all three
    # column groups (phase k x within +-1.2 rad), so the platform at rest is dragged downwind
    assert drag.force((0, 0, 0), (0, 0, 0), s._kinematics.velocity(0.0))[0] > 0.0
    # a uniform flow drags as the body moving against it in still water
    U = np.tile([0.7, 0.0, -0.2], (drag.n_points, 1))
    assert np.allclose(drag.force((0, 0, 0), (0, 0, 0), U),
                       drag.force((0, 0, 0), (-0.7, 0.2, 0.0)), rtol=1e-12)
