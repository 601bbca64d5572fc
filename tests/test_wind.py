"""Wind: hub-height wind, steady or IEC Kaimal turbulence (PyConTurb), and the Wind FMU."""
import math

import numpy as np
import pytest

from floatdamp.aero.wind import WindField, WindStepper, iec_length_scale, kaimal_psd

U, TI, DT, T = 11.4, 0.14, 0.05, 4096.0


@pytest.fixture(scope="module")
def field():
    return WindField(U, TI, seed=7, record_length=T, time_step=DT)


def test_iec_length_scale():
    # IEC 61400-1 Ed. 3: L_u = 8.1 Lambda_1, Lambda_1 = 0.7 z below 60 m, 42 m above
    assert iec_length_scale(90.0) == pytest.approx(340.2)
    assert iec_length_scale(30.0) == pytest.approx(8.1 * 21.0)
    # the Kaimal PSD integrates to sigma^2
    f = np.logspace(-7, 5, 200001)
    assert np.trapezoid(kaimal_psd(f, U, 1.5), f) == pytest.approx(1.5 ** 2, rel=1e-3)


def test_steady_when_turbulence_intensity_is_zero():
    w = WindField(9.0, 0.0)
    assert w.samples is None
    assert {w.speed(t) for t in np.linspace(0.0, 5000.0, 101)} == {9.0}


def test_mean_and_std_over_the_record(field):
    s = field.samples
    assert s.size == round(T / DT)
    assert s.mean() == pytest.approx(U, rel=0.01)
    assert s.std(ddof=1) == pytest.approx(TI * U, rel=0.01)
    # and over the interpolated output sampled off the grid (linear interpolation smooths
    # only the content near the 10 Hz Nyquist frequency, a negligible part of the variance)
    t = np.arange(0.0, T, 0.0317)
    u = np.array([field.speed(x) for x in t])
    assert u.mean() == pytest.approx(U, rel=0.01)
    assert u.std() == pytest.approx(TI * U, rel=0.03)


@pytest.mark.parametrize("band", [(2 / T, 0.01), (0.01, 0.1), (0.1, 1.0), (1.0, 10.0)])
def test_spectrum_follows_kaimal(field, band):
    """Variance in frequency bands (two decades of the energetic range and two of the
    inertial range) equals the IEC Kaimal spectrum's within 5 % (the record's discrete
    spectrum is scaled to sigma^2 over 1/T..10 Hz, 2 % above the continuous integral)."""
    s = field.samples - field.samples.mean()
    f = np.fft.rfftfreq(s.size, DT)
    var = 2.0 * np.abs(np.fft.rfft(s)) ** 2 / s.size ** 2  # variance per bin (one-sided)
    m = (f >= band[0]) & (f < band[1])
    fine = np.linspace(band[0], band[1], 20001)
    target = np.trapezoid(kaimal_psd(fine, U, TI * U), fine)
    assert var[m].sum() == pytest.approx(target, rel=0.05)


def test_same_seed_same_series_different_seed_different_series(field):
    again = WindField(U, TI, seed=7, record_length=T, time_step=DT)
    other = WindField(U, TI, seed=8, record_length=T, time_step=DT)
    np.testing.assert_array_equal(again.samples, field.samples)
    assert abs(np.corrcoef(other.samples, field.samples)[0, 1]) < 0.3
    assert np.abs(other.samples - field.samples).max() > TI * U


def test_global_random_state_is_untouched():
    np.random.seed(123)
    expected = np.random.rand(3)
    np.random.seed(123)
    WindField(8.0, 0.1, seed=5, record_length=200.0)
    np.testing.assert_array_equal(np.random.rand(3), expected)


def test_periodic_record_and_linear_interpolation(field):
    s = field.samples
    assert field.speed(0.0) == s[0] and field.speed(10 * DT) == pytest.approx(s[10])
    assert field.speed(10.5 * DT) == pytest.approx(0.5 * (s[10] + s[11]), rel=1e-12)
    assert field.speed(T + 3.3) == pytest.approx(field.speed(3.3), rel=1e-12)
    # the wrap from the last sample to the first is interpolated too (periodic FFT record)
    assert field.speed(T - 0.5 * DT) == pytest.approx(0.5 * (s[-1] + s[0]), rel=1e-12)


@pytest.mark.parametrize("name, value, allowed", [
    ("mean_wind_speed", 0.0, "[0.5, 50]"),
    ("turbulence_intensity", -0.1, "[0, 0.5]"),
    ("turbulence_intensity", float("nan"), "not NaN"),
    ("wind_seed", 1.5, "integer"),
    ("wind_seed", -1, "[0, 2.14748e+09]"),
    ("time_step", 0.0, "[0.005, 1]"),
])
def test_bad_values_are_refused_naming_the_variable(name, value, allowed):
    w = WindStepper()
    msg = w.set(name, value)
    assert msg is not None and msg.startswith(name) and allowed in msg
    assert w.initialize() == msg
    assert w.step(0.0, 0.1) is not None


# ----------------------------------------------------------------------- FMU
@pytest.fixture(scope="module")
def wind_fmu(tmp_path_factory):
    from floatdamp.harness.fmus.turbine_build import build_wind_fmu

    return build_wind_fmu(tmp_path_factory.mktemp("wind_fmu"))


def test_wind_fmu_validates(wind_fmu):
    from fmpy import read_model_description
    from fmpy.validation import validate_fmu

    assert validate_fmu(str(wind_fmu)) == []
    md = read_model_description(str(wind_fmu))
    got = {v.name: (v.causality, v.type) for v in md.modelVariables}
    assert got["wind_speed"] == ("output", "Real")
    assert got["wind_seed"] == ("parameter", "Integer")
    assert got["mean_wind_speed"][0] == got["turbulence_intensity"][0] == "parameter"


def test_wind_fmu_equals_the_core_through_fmpy(wind_fmu):
    from fmpy import simulate_fmu

    start = {"mean_wind_speed": 10.0, "turbulence_intensity": 0.12, "wind_seed": 42,
             "record_length": 600.0}
    res = simulate_fmu(str(wind_fmu), stop_time=100.0, step_size=0.025, output_interval=0.025,
                       start_values=start, output=["wind_speed"])
    ref = WindField(10.0, 0.12, seed=42, record_length=600.0)
    np.testing.assert_allclose(res["wind_speed"], [ref.speed(t) for t in res["time"]],
                               rtol=1e-12)
    steady = simulate_fmu(str(wind_fmu), stop_time=10.0, step_size=0.5,
                          start_values={"mean_wind_speed": 7.0}, output=["wind_speed"])
    assert set(steady["wind_speed"]) == {7.0}


def test_wind_fmu_refuses_bad_parameters_with_a_logged_error(wind_fmu):
    from fmpy.fmi1 import FMICallException
    from floatdamp.harness.evaluation.fmu_runner import FMURunner

    r = FMURunner(wind_fmu, instance_name="wind_bad")
    try:
        s = r.slave
        s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
        with pytest.raises(FMICallException):  # fmi2Error, from the guard
            s.setReal([r.vr["turbulence_intensity"]], [2.0])
        assert any("turbulence_intensity" in m and "[0, 0.5]" in m for m in r.messages)
        assert math.isfinite(s.getReal([r.vr["wind_speed"]])[0])
        with pytest.raises(FMICallException):  # the instance stays refused
            s.exitInitializationMode()
            s.doStep(0.0, 0.1)
    finally:
        r.close()


def test_output_before_initialisation_is_the_mean_speed():
    """Hosts read outputs during initialisation: the wind output must already be the mean
    speed that was set, not the default."""
    from floatdamp.aero.wind import WindStepper

    w = WindStepper()
    assert w.set("mean_wind_speed", 12.0) is None
    assert w.get("wind_speed") == 12.0
