"""Rotor states (issue 18 item 2): parked (feathered to 90 deg, held) and idling (feathered,
free to spin). Feathered blades are beyond ROSCO's Cp/Ct/Cq tables (pitch up to 30 deg):
their load is not modelled (thrust and torque 0, floatdamp.aero.rotor), and ROSCO is not
called."""
import zipfile

import numpy as np
import pytest

from floatdamp.aero.rotor import RotorStepper, installed_rosco_files

try:
    FILES = installed_rosco_files()
except FileNotFoundError as exc:  # pragma: no cover - ROSCO's files not unpacked
    pytest.skip(str(exc), allow_module_level=True)

from floatdamp.harness.system import ssp  # noqa: E402

STEP = 0.025


@pytest.mark.parametrize("state, speed_rpm", [(1, 0.0), (2, 0.0), (2, 6.0)])
def test_feathered_rotor_has_no_load_and_no_controller(state, speed_rpm):
    s = RotorStepper(FILES)
    for name, value in (("rotor_state", state), ("wind_speed", 18.0),
                        ("initial_rotor_speed", speed_rpm), ("hub_velocity", 0.5)):
        assert s.set(name, value) is None
    try:
        assert s.initialize() is None
        assert s.controller is None   # ROSCO not loaded, never called
        for _ in range(200):
            assert s.step(s.time, STEP) is None
        out = {k: s.get(k) for k in ("thrust", "aero_power", "generator_power",
                                     "generator_torque", "blade_pitch", "rotor_speed")}
    finally:
        s.close()
    assert out["blade_pitch"] == 90.0
    assert out["thrust"] == out["aero_power"] == out["generator_power"] == 0.0
    assert out["generator_torque"] == 0.0
    # parked: held at zero speed whatever the initial speed; idling: no torque either side,
    # so the free rotor keeps its speed
    assert out["rotor_speed"] == pytest.approx(0.0 if state == 1 else speed_rpm, abs=1e-12)


def test_rotor_state_field_is_checked_and_written():
    with pytest.raises(ssp.FloatdampInputError, match="--rotor"):
        ssp.SystemSpec("baseline", rotor="stopped").checked()
    spec = ssp.SystemSpec("baseline", model="oc4", rotor="parked").checked()
    assert ssp.rotor_parameters(spec)["rotor_state"] == 1
    # a feathered rotor has no thrust: the equilibrium start is the platform at rest
    assert ssp.steady_thrust(18.0, rotor="parked") == 0.0
    assert ssp.steady_thrust(18.0) > 3e5


@pytest.fixture(scope="module")
def fmus(tmp_path_factory):
    from floatdamp.harness.fmus.native import build_native_fmu
    from floatdamp.harness.fmus.turbine_build import build_rotor_fmu, build_wind_fmu

    d = tmp_path_factory.mktemp("fmus")
    return {ssp.WIND: build_wind_fmu(d), ssp.ROTOR: build_rotor_fmu(d),
            ssp.PLATFORM: build_native_fmu("baseline", d)}


def test_parked_rotor_in_waves_is_the_platform_alone(tmp_path, fmus):
    """Parked rotor, 12 m/s wind, JONSWAP Hs 2 m Tp 10 s (oc4, native, catenary lines): the
    thrust is zero throughout and the platform's wave response equals the platform FMU run
    alone with the same parameters (fmpy) within 1 %."""
    from fmpy import simulate_fmu

    from floatdamp.harness.system.cosim import run

    stop = 300.0
    spec = ssp.SystemSpec("baseline", native=True, model="oc4", mooring="catenary",
                          wind=12.0, hs=2.0, tp=10.0, rotor="parked", start="equilibrium")
    files = ssp.write_system(spec, tmp_path / "FloatingTurbine_baseline.ssp", fmus=fmus)
    r = run(files.ssp, stop, STEP, engine="libcosim")
    assert np.all(r.series["thrust"] == 0.0)
    assert np.all(r.series["rotor_speed"] == 0.0)
    assert np.all(r.series["blade_pitch"] == 90.0)

    with zipfile.ZipFile(files.ssp) as z:
        params = ssp.ssv_parameters(z.read(ssp.SSV_FILES[ssp.PLATFORM]))
    platform = ssp.fmu_variables(fmus[ssp.PLATFORM])
    start = {k: v for k, (_t, v, _u) in params.items() if k in platform}
    start = {k: (v.lower() == "true" if platform[k].type == "Boolean" else
                 int(v) if platform[k].type == "Integer" else float(v))
             for k, v in start.items()}
    assert start["wave_height"] == 2.0 and "theta1_0" in start
    alone = simulate_fmu(str(fmus[ssp.PLATFORM]), stop_time=stop, step_size=STEP,
                         output_interval=STEP, start_values=start,
                         output=["surge", "heave", "pitch"])
    keep_sys = r.time >= 50.0
    keep_alone = alone["time"] >= 50.0 - 1e-9
    for name, factor in (("surge", 1.0), ("heave", 1.0), ("pitch", 180.0 / np.pi)):
        a = r.series[name][keep_sys]
        b = alone[name][keep_alone][-a.size:] * factor
        assert np.std(b) > 0.0
        assert np.std(a) == pytest.approx(np.std(b), rel=0.01), name
        assert np.max(np.abs(a - b)) <= 0.01 * np.max(np.abs(b - np.mean(b))), name
