"""Rotor5MW: quasi-steady NREL 5 MW rotor with ROSCO against the published steady curves,
aerodynamic damping, controller sampling, instance isolation and the FMU."""
import math
import os
import tempfile

import numpy as np
import pytest

from floatdamp.aero.rotor import (GEARBOX_RATIO, J_DRIVETRAIN, ROTOR_VARIABLES,
                                  ControllerSettings, DisconFile, PerformanceTables, Rotor,
                                  RotorStepper, installed_rosco_files, operating_point)

FILES = installed_rosco_files()

# Published NREL 5 MW steady operation (Jonkman et al. 2009, NREL/TP-500-38060):
#  rotor speed 12.1 rpm from rated 11.4 m/s on (Table 1-1); at 8 m/s the region-2 optimum
#  TSR 7.55 gives 7.55 x 8 / 63 rad/s = 9.16 rpm (Sec. 7.2); region-3 pitch from Table 7-2;
#  electrical power 5 MW above rated; below rated and thrust from NREL's tabulation of the
#  report's curves, github.com/NREL/turbine-models Offshore/NREL_5MW_126_RWT_corrected.csv
#  (the version FLORIS uses; its predecessor NREL_5MW_126_RWT.csv has thrust ~13-35 % higher).
PUBLISHED = {  # V: (rotor speed rpm, pitch deg, power kW, thrust kN)
    5.0: (None, 0.0, 403.9, None),
    8.0: (9.16, 0.0, 1771.17, 384.00),
    11.4: (12.1, 0.0, 5000.0, 711.09),
    15.0: (12.1, 10.45, 5000.0, 426.43),
    20.0: (12.1, 17.47, 5000.0, 324.77),
    25.0: (12.1, 23.47, 5000.0, 275.29),
}


def run(stepper, duration, h=0.025, hub=None, t0=0.0):
    """Step ``duration`` s; returns the outputs after each step as an (n, 6) array."""
    n = int(round(duration / h))
    out = np.empty((n, len(stepper.outputs)))
    for i in range(n):
        t = t0 + i * h
        if hub is not None:
            assert stepper.set("hub_velocity", hub(t + 0.5 * h)) is None
        msg = stepper.step(t, h)
        assert msg is None, msg
        out[i] = list(stepper.outputs.values())
    return out


def started(**values):
    r = RotorStepper()
    for k, v in values.items():
        assert r.set(k, v) is None
    msg = r.initialize(0.0)
    assert msg is None, msg
    return r


OUT = [v.name for v in ROTOR_VARIABLES if v.causality == "output"]


def column(name):
    """Column of an output in the arrays that ``run`` returns."""
    return OUT.index(name)


# ----------------------------------------------------------------------- tables
def test_performance_tables_interpolate_bilinearly_and_clip():
    t = PerformanceTables.read(FILES.performance)
    assert t.table.shape == (26, 36, 3)
    i, j = list(t.tsr).index(7.5), int(np.argmin(abs(t.pitch)))
    assert t.coefficients(7.5, 0.0) == pytest.approx(tuple(t.table[i, j]), abs=1e-12)
    # the midpoint of a cell is the mean of its four corners
    mid = t.coefficients(0.5 * (t.tsr[i] + t.tsr[i + 1]), 0.5 * (t.pitch[j] + t.pitch[j + 1]))
    np.testing.assert_allclose(mid, t.table[i:i + 2, j:j + 2].mean(axis=(0, 1)), rtol=1e-12)
    # outside the table: the nearest edge
    assert t.coefficients(30.0, 1.0) == pytest.approx(tuple(t.table[-1, -1]), abs=1e-12)
    assert t.coefficients(0.5, -1.0) == pytest.approx(tuple(t.table[0, 0]), abs=1e-12)
    # the file's Cq is Cp / TSR (to its printed digits): one surface, two forms
    cp, cq = t.table[..., 0], t.table[..., 2]
    assert np.abs(cq - cp / t.tsr[:, None]).max() < 1e-3
    # peak Cp at the TSR that ROSCO tracks (DISCON.IN VS_TSRopt = 7.5), fine pitch
    k = np.unravel_index(cp.argmax(), cp.shape)
    assert t.tsr[k[0]] == DisconFile.read(FILES.discon).float("VS_TSRopt")
    assert t.pitch[k[1]] == pytest.approx(0.0)


def test_drivetrain_inertia_is_jonkman_total():
    # Jonkman et al. 2009 Sec. 7.3: 38,759,228 + 97^2 x 534.116 = 43,784,725 kg m^2
    assert J_DRIVETRAIN == pytest.approx(43_784_725, abs=1.0)
    # and ROSCO's own estimate (DISCON.IN WE_Jtot) is within 0.2 %
    assert DisconFile.read(FILES.discon).float("WE_Jtot") == pytest.approx(J_DRIVETRAIN,
                                                                          rel=2e-3)


# ----------------------------------------------------------------------- steady curves
@pytest.fixture(scope="module")
def steady():
    """Settled operation without peak shaving (Jonkman's baseline controller has none),
    started off the operating point (9 rpm) so that ROSCO has to bring it there."""
    res = {}
    for v in PUBLISHED:
        r = started(wind_speed=v, peak_shaving=0, initial_rotor_speed=9.0)
        out = run(r, 300.0)
        r.close()
        last = out[-800:]  # the last 20 s
        assert np.all(last.std(axis=0) <= 1e-3 * np.abs(last.mean(axis=0)) + 1e-6)  # settled
        res[v] = dict(zip(OUT, last.mean(axis=0)))
    return res


@pytest.mark.parametrize("v", list(PUBLISHED))
def test_steady_state_matches_published_nrel_5mw(steady, v):
    """Tolerances (a quasi-steady table model vs FAST/AeroDyn with an elastic turbine):
    rotor speed 1.5 %; pitch 0.75 deg; power 6 % up to rated (the ROSCO CCBlade surface peaks
    at Cp 0.466, 3.3 % under Jonkman's 0.482, so rated power comes at 11.5 instead of 11.4 m/s,
    and at 5 m/s Jonkman's region 1.5 runs faster than TSR tracking) and 1 % above;
    thrust 8 % (same Ct surface difference)."""
    rpm, pitch, power, thrust = PUBLISHED[v]
    got = steady[v]
    if rpm is not None:
        assert got["rotor_speed"] == pytest.approx(rpm, rel=0.015)
    else:  # 5 m/s: ROSCO tracks TSR 7.5 (Jonkman's region 1.5 gives about 7.5 rpm instead)
        assert got["rotor_speed"] == pytest.approx(7.5 * v / 63.0 * 60 / (2 * math.pi),
                                                   rel=0.01)
    assert got["blade_pitch"] == pytest.approx(pitch, abs=0.75)
    rel = 0.06 if v <= 11.4 else 0.01  # 11.4 m/s: just under rated here (next test)
    assert got["generator_power"] == pytest.approx(power * 1e3, rel=rel)
    if thrust is not None:
        assert got["thrust"] == pytest.approx(thrust * 1e3, rel=0.08)
    # steady power balance: shaft power = generator shaft power, electrical = 94.4 % of it
    mech = got["generator_torque"] * GEARBOX_RATIO * got["rotor_speed"] * 2 * math.pi / 60
    assert got["aero_power"] == pytest.approx(mech, rel=1e-3)  # (5 m/s still settles slowly)
    assert got["generator_power"] == pytest.approx(0.944 * mech, rel=1e-9)


def test_rated_wind_speed_is_within_2_percent_of_11_4():
    """Rated: the lowest wind at which the pitch leaves fine pitch (no peak shaving)."""
    rotor = Rotor(PerformanceTables.read(FILES.performance))
    settings = ControllerSettings.from_discon(DisconFile.read(FILES.discon))
    winds = np.arange(10.0, 13.0, 0.01)
    pitch = [operating_point(rotor, settings, v, peak_shaving=False)[1] for v in winds]
    rated = winds[np.argmax(np.array(pitch) > 1e-6)]
    assert rated == pytest.approx(11.4, rel=0.02)
    # the peak Cp of the surface vs Jonkman's 0.482 (2009, Sec. 7.2) explains the shift
    cp_max = rotor.tables.table[..., 0].max()
    assert rated == pytest.approx(11.4 * (0.482 / cp_max) ** (1 / 3), rel=0.01)


def test_thrust_peaks_at_rated(steady):
    thrust = {v: s["thrust"] for v, s in steady.items()}
    assert max(thrust, key=thrust.get) == 11.4
    assert 650e3 < thrust[11.4] < 850e3


def test_peak_shaving_as_shipped_caps_rated_thrust(steady):
    """ROSCO's DISCON.IN has PS_Mode = 1: a minimum pitch schedule of the estimated wind
    (3.0 deg at 11.4 m/s) that trades power for a lower thrust peak."""
    r = started(wind_speed=11.4, initial_rotor_speed=9.0)  # shipped settings
    out = run(r, 300.0)[-800:].mean(axis=0)
    r.close()
    d = DisconFile.read(FILES.discon)
    ps_min = math.degrees(np.interp(11.4, d.floats("PS_WindSpeeds"), d.floats("PS_BldPitchMin")))
    assert out[column("blade_pitch")] == pytest.approx(ps_min, abs=0.2)
    assert out[column("thrust")] < 0.85 * steady[11.4]["thrust"]
    assert out[column("generator_power")] < steady[11.4]["generator_power"]


def test_operating_point_is_the_controller_equilibrium(steady):
    rotor = Rotor(PerformanceTables.read(FILES.performance))
    settings = ControllerSettings.from_discon(DisconFile.read(FILES.discon))
    for v, got in steady.items():
        omega, pitch, q_gen = operating_point(rotor, settings, v, peak_shaving=False)
        assert omega * 60 / (2 * math.pi) == pytest.approx(got["rotor_speed"], rel=2e-3)
        assert math.degrees(pitch) == pytest.approx(got["blade_pitch"], abs=0.05)
        assert q_gen == pytest.approx(got["generator_torque"], rel=5e-3)


# ----------------------------------------------------------------------- damping
def aero_damping(v, freq, amp=0.5, h=0.05, cycles=4, settle=100.0, **values):
    """Equivalent linear damping (N s/m) of the hub motion amp sin(2 pi f t): the work of the
    thrust on the hub over whole cycles, W = -c amp^2 pi / omega."""
    r = started(wind_speed=v, **values)
    run(r, settle, h)
    w = 2 * math.pi * freq

    out = run(r, cycles / freq, h, hub=lambda t: amp * math.sin(w * (t - settle)), t0=settle)
    r.close()
    t = settle + (np.arange(out.shape[0]) + 0.5) * h
    work = np.sum(out[:, column("thrust")] * amp * np.sin(w * (t - settle))) * h
    return -work / cycles * w / (math.pi * amp ** 2), out


def frozen_derivatives(v, peak_shaving=True):
    """dT/dV and dQ/dV at fixed speed and pitch, dT/dbeta and dQ/dbeta, at ROSCO's point."""
    rotor = Rotor(PerformanceTables.read(FILES.performance))
    settings = ControllerSettings.from_discon(DisconFile.read(FILES.discon))
    om, beta, _ = operating_point(rotor, settings, v, peak_shaving)
    dv, db = 1e-3, 1e-5
    tv = (rotor.loads(om, beta, v + dv)[0] - rotor.loads(om, beta, v - dv)[0]) / (2 * dv)
    qv = (rotor.loads(om, beta, v + dv)[1] - rotor.loads(om, beta, v - dv)[1]) / (2 * dv)
    tb = (rotor.loads(om, beta + db, v)[0] - rotor.loads(om, beta - db, v)[0]) / (2 * db)
    qb = (rotor.loads(om, beta + db, v)[1] - rotor.loads(om, beta - db, v)[1]) / (2 * db)
    return tv, qv, tb, qb


def test_aerodynamic_damping_below_rated():
    """8 m/s, hub velocity 0.5 m/s at 0.04 Hz: the thrust falls as the hub moves downwind,
    so the thrust does negative work on the hub (damping), about dT/dV at frozen rotor
    speed (the rotor's inertia keeps its speed nearly constant at 0.04 Hz)."""
    c, out = aero_damping(8.0, 0.04)
    tv = frozen_derivatives(8.0)[0]
    assert c > 0.0
    assert c == pytest.approx(tv, rel=0.15)
    assert np.ptp(out[:, column("blade_pitch")]) == 0.0  # region 2


def test_negative_aerodynamic_damping_above_rated():
    """15 m/s: ROSCO's pitch loop holds rotor speed, so as the hub moves downwind it lowers
    the pitch and the thrust rises: negative damping (the floating-turbine problem). At
    0.01 Hz it is the quasi-static value dT/dV at constant torque,
    dT/dV - dT/dbeta (dQ/dV / dQ/dbeta) < 0."""
    c_slow, _ = aero_damping(15.0, 0.01, cycles=2)
    c_04, _ = aero_damping(15.0, 0.04)
    tv, qv, tb, qb = frozen_derivatives(15.0)
    quasi_static = tv - tb * qv / qb
    assert quasi_static < 0.0
    assert c_slow == pytest.approx(quasi_static, rel=0.15)
    assert c_04 < 0.0


def test_floating_feedback_reduces_the_negative_damping():
    """ROSCO Fl_Mode 1 with the ROSCO toolbox's gain Fl_Kp = (dQ/dV) / (dQ/dbeta) at
    1.05 x rated wind: the pitch anticipates the nacelle velocity; at 0.1 Hz the negative
    damping shrinks by at least a quarter (measured: about 40 %)."""
    _, qv, _, qb = frozen_derivatives(1.05 * 11.4)
    gain = qv / qb
    assert -0.2 < gain < 0.0
    c_off, _ = aero_damping(15.0, 0.1, cycles=8)
    c_on, _ = aero_damping(15.0, 0.1, cycles=8, floating_feedback_gain=gain)
    assert c_off < 0.0
    assert c_on > 0.75 * c_off


# ----------------------------------------------------------------------- sampling, isolation
def test_result_does_not_depend_on_the_host_step():
    """The controller samples at controller_dt whatever the communication step, so steps of
    1x and 4x the sample time give the same trajectory (same arithmetic, to rounding)."""
    a = started(wind_speed=15.0, initial_rotor_speed=10.0)
    b = started(wind_speed=15.0, initial_rotor_speed=10.0)
    fine = run(a, 20.0, h=0.0125)[3::4]
    coarse = run(b, 20.0, h=0.05)
    a.close(), b.close()
    np.testing.assert_allclose(coarse, fine, rtol=1e-12, atol=1e-9)
    assert a.controller is None and b.controller is None


def test_two_instances_do_not_share_controller_state():
    solo = {}
    for v in (8.0, 15.0):
        r = started(wind_speed=v, initial_rotor_speed=10.0)
        solo[v] = run(r, 30.0)
        r.close()
    a = started(wind_speed=8.0, initial_rotor_speed=10.0)
    b = started(wind_speed=15.0, initial_rotor_speed=10.0)
    got = {8.0: [], 15.0: []}
    for i in range(1200):  # interleaved steps
        for v, r in ((8.0, a), (15.0, b)):
            assert r.step(i * 0.025, 0.025) is None
            got[v].append(list(r.outputs.values()))
    a.close(), b.close()
    for v in solo:
        np.testing.assert_array_equal(np.array(got[v]), solo[v])


def test_no_files_are_left_behind(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    tmp_root = tempfile.gettempdir()
    before = {p for p in os.listdir(tmp_root) if p.startswith("floatdamp_rosco_")}
    r = started(wind_speed=12.0)
    run(r, 20.0)
    r.close()
    r.close()  # idempotent
    after = {p for p in os.listdir(tmp_root) if p.startswith("floatdamp_rosco_")}
    assert list(tmp_path.iterdir()) == []
    assert after <= before


@pytest.mark.parametrize("name, value, allowed", [
    ("controller_dt", 0.0, "[0.001, 0.1]"),
    ("controller_dt", float("nan"), "not NaN"),
    ("initial_rotor_speed", -1.0, "[0, 20]"),
    ("peak_shaving", 2, "[0, 1]"),
    ("peak_shaving", 0.5, "integer"),
    ("floating_feedback_gain", 5.0, "[-1, 1]"),
    ("wind_speed", float("inf"), "[-50, 80]"),
])
def test_bad_values_are_refused_naming_the_variable(name, value, allowed):
    r = RotorStepper()
    msg = r.set(name, value)
    assert msg is not None and msg.startswith(name) and allowed in msg
    assert r.get(name) == next(v.start for v in r.store.variables.values() if v.name == name)
    assert r.initialize() == msg  # refuses to start while the bad value stands
    assert r.step(0.0, 0.025) is not None


def test_bad_input_mid_run_rejects_the_step_and_keeps_the_state():
    r = started(wind_speed=12.0)
    run(r, 1.0)
    before = dict(r.outputs)
    assert r.set("hub_velocity", float("nan")) is not None
    assert r.step(1.0, 0.025) is not None
    assert r.outputs == before
    assert r.set("hub_velocity", 0.0) is None
    assert r.step(1.0, 0.025) is None
    assert r.set("controller_dt", 0.02) is not None  # fixed after initialisation
    r.close()


# ----------------------------------------------------------------------- FMU
@pytest.fixture(scope="module")
def rotor_fmu(tmp_path_factory):
    from floatdamp.harness.fmus.turbine_build import build_rotor_fmu

    return build_rotor_fmu(tmp_path_factory.mktemp("rotor_fmu"))


def test_rotor_fmu_validates(rotor_fmu):
    from fmpy import read_model_description
    from fmpy.validation import validate_fmu

    assert validate_fmu(str(rotor_fmu)) == []
    md = read_model_description(str(rotor_fmu))
    got = {v.name: (v.causality, v.unit) for v in md.modelVariables}
    assert got["wind_speed"] == ("input", "m/s") and got["hub_velocity"] == ("input", "m/s")
    for name, unit in (("thrust", "N"), ("rotor_speed", "rpm"), ("blade_pitch", "deg"),
                       ("generator_torque", "N.m"), ("generator_power", "W")):
        assert got[name] == ("output", unit)
    # self-contained: ROSCO's library, its runtime and input files travel in the FMU
    import zipfile

    with zipfile.ZipFile(rotor_fmu) as z:
        names = set(z.namelist())
    for f in ("libdiscon.so", "DISCON.IN", "Cp_Ct_Cq.NREL5MW.txt"):
        assert f"resources/rosco/{f}" in names
    assert {f"resources/rosco/runtime/{p.name}" for p in FILES.runtime} <= names
    assert any(n.startswith("resources/rotor5mw_core_") for n in names)


def test_rotor_fmu_equals_the_core_through_fmpy(rotor_fmu, tmp_path, monkeypatch):
    from fmpy import simulate_fmu

    monkeypatch.chdir(tmp_path)
    res = simulate_fmu(str(rotor_fmu), stop_time=60.0, step_size=0.025, output_interval=0.025,
                       start_values={"wind_speed": 15.0, "initial_rotor_speed": 10.0},
                       output=["thrust", "rotor_speed", "blade_pitch", "generator_power"])
    r = started(wind_speed=15.0, initial_rotor_speed=10.0)
    ref = run(r, 60.0)
    r.close()
    for name in ("thrust", "rotor_speed", "blade_pitch", "generator_power"):
        np.testing.assert_allclose(res[name][1:], ref[:, column(name)], rtol=1e-12)
    assert res["rotor_speed"][-1] == pytest.approx(12.1, rel=1e-3)
    assert list(tmp_path.iterdir()) == []


def test_two_fmu_instances_in_one_process_are_independent(rotor_fmu):
    from floatdamp.harness.evaluation.fmu_runner import FMURunner

    runners = [FMURunner(rotor_fmu, instance_name=f"rotor_{i}") for i in range(2)]
    winds = (8.0, 15.0)
    try:
        slaves = [r.slave for r in runners]
        for r, s, v in zip(runners, slaves, winds):
            s.setupExperiment(startTime=0.0)
            s.enterInitializationMode()
            s.setReal([r.vr["wind_speed"], r.vr["initial_rotor_speed"]], [v, 10.0])
            s.exitInitializationMode()
        got = [[], []]
        for i in range(400):
            for k, (r, s) in enumerate(zip(runners, slaves)):
                s.doStep(i * 0.025, 0.025)
                got[k].append(s.getReal([r.vr["rotor_speed"], r.vr["blade_pitch"]]))
        for s in slaves:
            s.terminate()
    finally:
        for r in runners:
            r.close()
    for k, v in enumerate(winds):
        ref_r = started(wind_speed=v, initial_rotor_speed=10.0)
        ref = run(ref_r, 10.0)
        ref_r.close()
        np.testing.assert_array_equal(np.array(got[k]),
                                      ref[:, [column("rotor_speed"),
                                              column("blade_pitch")]])


def test_rotor_fmu_refuses_bad_parameters_with_a_logged_error(rotor_fmu):
    from fmpy.fmi1 import FMICallException
    from floatdamp.harness.evaluation.fmu_runner import FMURunner

    r = FMURunner(rotor_fmu, instance_name="rotor_bad")
    try:
        s = r.slave
        s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
        with pytest.raises(FMICallException):  # fmi2Error, from the guard
            s.setReal([r.vr["controller_dt"]], [-0.01])
        assert any("controller_dt" in m and "[0.001, 0.1]" in m for m in r.messages)
        assert all(math.isfinite(x) for x in s.getReal([r.vr["thrust"], r.vr["rotor_speed"]]))
        with pytest.raises(FMICallException):  # the instance stays refused
            s.exitInitializationMode()
            s.doStep(0.0, 0.025)
    finally:
        r.close()
    r = FMURunner(rotor_fmu, instance_name="rotor_bad_integer")
    try:
        s = r.slave
        s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
        with pytest.raises(FMICallException):
            s.setInteger([r.vr["peak_shaving"]], [3])
        assert any("peak_shaving" in m and "[0, 1]" in m for m in r.messages)
    finally:
        r.close()


def test_rosco_output_goes_to_the_log_not_to_stdout(capfd):
    r = started(wind_speed=12.0)
    run(r, 1.0)
    r.close()
    out, _ = capfd.readouterr()
    assert "ROSCO" not in out
    messages = r.messages()
    text = "\n".join(t for _, t in messages)
    assert "Running ROSCO-" in text
    # the banner and the shipped file's empty-array notes are information, not warnings
    assert [t for warn, t in messages if warn] == []


def test_inputs_removed_before_the_first_call_are_refused_not_a_stopped_process():
    """ROSCO stops the whole process (a Fortran runtime error) when it cannot open its
    DISCON.IN or performance file. Removed from under a controller before its first call
    (as by another process), they are refused with a RuntimeError; the process goes on and
    a new controller runs."""
    import shutil

    from floatdamp.aero.rotor import DisconController, DisconFile

    def first_call(ctl):
        return ctl.call(0, 0.0, gen_speed=1000.0, rotor_speed=1.0, pitch=0.0,
                        gen_torque=3e4, elec_power=3e6, shaft_power=3e6, wind=11.0,
                        fa_acc=0.0, azimuth=0.0)

    ctl = DisconController(FILES, DisconFile.read(FILES.discon), 0.025)
    shutil.rmtree(ctl._tmp)
    with pytest.raises(RuntimeError, match="gone before its first call"):
        first_call(ctl)
    ctl.close()
    ctl = DisconController(FILES, DisconFile.read(FILES.discon), 0.025)
    pitch, torque = first_call(ctl)
    ctl.close()
    assert math.isfinite(pitch) and torque > 0
