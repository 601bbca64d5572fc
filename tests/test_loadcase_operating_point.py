"""Load cases that measure the sea (issue 18 item 6): the operating-point start, the
default transient's rule, the drift check and the sea-optimum dampers."""
import math

import numpy as np
import pytest

from floatdamp.errors import FloatdampInputError


from conftest import need_rosco

need_rosco()


def _case(**kw):
    from floatdamp.harness.system.loadcase import LoadCase

    args = dict(wind=11.4, ti=0.0, hs=2.0, tp=10.0, duration=900.0, seeds=1,
                mass_ratio=0.02, tmd={"k": 3e4, "c": 2e4},
                tid={"k": 3e4, "c": 2e4, "b": 2e5, "kd": 1e5})
    args.update(kw)
    return LoadCase(**args).checked()


def test_load_cases_start_at_the_operating_point():
    lc = _case()
    assert lc.start == "equilibrium"
    from floatdamp.harness.system.ssp import static_response, steady_thrust

    spec = lc.spec("baseline", 1).checked()
    x, _z, th = static_response(spec.platform_model(), steady_thrust(11.4))
    # the mean thrust (about 580 kN at rated) pushes the platform metres downwind and tilts it
    assert x > 3.0 and math.degrees(th) > 1.0


def test_the_aerodynamic_damping_is_the_thrust_slope_at_the_operating_point():
    from floatdamp.harness.system.loadcase import aero_damping
    from floatdamp.aero import rotor as aero

    c = aero_damping(11.4)
    files = aero.installed_rosco_files()
    settings = aero.ControllerSettings.from_discon(aero.DisconFile.read(files.discon))
    r = aero.Rotor(aero.PerformanceTables.read(files.performance))
    om, beta, _ = aero.operating_point(r, settings, 11.4, True)
    slope = (r.loads(om, beta, 11.5)[0] - r.loads(om, beta, 11.3)[0]) / 0.2
    assert c == pytest.approx(slope, rel=5e-3) and 2e4 < c < 2e5
    assert aero_damping(11.4, rotor="parked") == 0.0


def test_default_transient_is_three_e_foldings_of_the_slowest_mode_capped_at_half():
    from floatdamp.harness.system.loadcase import TRANSIENT_EFOLDINGS, default_transient, slowest_mode

    long = _case(duration=7200.0)
    t_long, rule = default_transient(long)
    taus = {c: slowest_mode(long, c) for c in ("baseline", "tmd", "tid")}
    for m in taus.values():
        # e-folding time of a mode of period T and damping ratio zeta
        assert m["efolding_s"] == pytest.approx(m["period_s"] / (2 * math.pi * m["damping_ratio"]))
    tau = max(m["efolding_s"] for m in taus.values())
    assert t_long == pytest.approx(TRANSIENT_EFOLDINGS * tau, abs=long.step)
    # the slowest thrust-driven mode of the floating turbine is surge (~115 s), damped by the
    # rotor only: e-folding several hundred seconds, more than the old 180 s default
    assert rule["slowest_modes"]["baseline"]["dof"] == "surge"
    assert 200 < tau < 2000
    short, _ = default_transient(_case(duration=900.0))
    assert short == pytest.approx(450.0)


def test_damper_values_default_to_the_sea_optimum_and_are_recorded():
    from floatdamp.harness.system.loadcase import LoadCase, resolve
    from floatdamp.harness.design.sea_design import SeaState, optimize_sea

    lc = LoadCase(wind=11.4, ti=0.0, hs=2.0, tp=10.0, duration=900.0, seeds=1,
                  mass_ratio=0.02, tid={"k": 3e4, "c": 2e4, "b": 2e5, "kd": 1e5}).checked()
    used, how = resolve(lc, None, progress=lambda m: None)
    ref = optimize_sea("tmd", 0.02, [SeaState(2.0, 10.0)], model="paper",
                       options={"mooring": "linear"})["parameters"]
    assert used.tmd == pytest.approx(ref, rel=0, abs=0)
    assert how["dampers"] == {"tmd": "sea optimum (floatdamp.harness.design.sea_design.optimize_sea)",
                              "tid": "given"}
    assert used.tid == lc.tid
    # in still water there is no sea to tune for: refused by the flag
    still = LoadCase(wind=11.4, ti=0.0, hs=0.0, tp=None, duration=900.0, seeds=1).checked()
    with pytest.raises(FloatdampInputError) as exc:
        resolve(still, None, progress=lambda m: None)
    assert exc.value.field == "--tmd-k"


def test_the_drift_check_flags_a_record_that_has_not_settled():
    from floatdamp.harness.system.loadcase import DRIFT_TOLERANCE, drift_check

    settled = drift_check([(1.0, 1.03), (0.98, 1.0)])
    assert settled["ok"] and abs(settled["change_pct"]) < 100 * DRIFT_TOLERANCE
    decaying = drift_check([(2.0, 1.0)])
    assert not decaying["ok"] and decaying["change_pct"] == pytest.approx(-200 / 3)


@pytest.fixture(scope="module")
def fmus(tmp_path_factory):
    """Wind, Rotor5MW and the native baseline platform FMU (one build: the model and the
    mooring are parameters)."""
    from floatdamp.harness.fmus.native import build_native_fmu
    from floatdamp.harness.system.ssp import PLATFORM, ROTOR, WIND
    from floatdamp.harness.fmus.turbine_build import build_rotor_fmu, build_wind_fmu

    d = tmp_path_factory.mktemp("fmus")
    return {WIND: build_wind_fmu(d), ROTOR: build_rotor_fmu(d),
            PLATFORM: build_native_fmu("baseline", d)}


@pytest.mark.parametrize("config", ["baseline", "tmd", "tid"])
def test_the_static_equilibrium_with_catenary_lines_balances_every_load(config):
    """Every configuration, cut-in to cut-out thrust: at static_response the hydrostatics
    and springs balance the thrust on the pitched pose and the lines' own load (the TID and
    low winds stalled scipy's fsolve before)."""
    from floatdamp.hydrodynamics.mooring import QuasiStaticCatenary
    from floatdamp.harness.system.ssp import SystemSpec, static_response, steady_thrust

    damper = {"tmd": {"mass_ratio": 0.05, "k": 3e4, "c": 2e4},
              "tid": {"mass_ratio": 0.05, "k": 3e4, "c": 2e4, "b": 2e5, "kd": 1e5}}
    model = SystemSpec(config, mooring="catenary", **damper.get(config, {})).checked() \
        .platform_model()
    base, lines = model.held_load_system(), QuasiStaticCatenary(model.platform)
    for wind in (4.0, 8.0, 11.4, 16.0, 24.0):
        thrust = steady_thrust(wind)
        x, z, th = static_response(model, thrust)
        load = np.asarray(model.platform.hub_load(thrust, th)) + lines.load((x, z, th))
        f, K, p = base.F @ load, base.K, np.array([x, z, th])
        # the damper coordinates (rows 3..) balance their own springs; then the platform's
        K_dd, K_dp, K_pd = K[3:, 3:], K[3:, :3], K[:3, 3:]
        q_d = np.linalg.solve(K_dd, f[3:] - K_dp @ p) if len(f) > 3 else np.zeros(0)
        residual = K[:3, :3] @ p + K_pd @ q_d - f[:3]
        assert np.abs(residual).max() < 1e-6 * np.abs(f[:3]).max(), (wind, residual)
        assert x > 0.5 and th > 0.0


def test_the_catenary_equilibrium_under_thrust_holds_still(fmus):
    """The platform FMU alone (oc4, catenary lines, still water) under the steady rated
    thrust at its hub: started at floatdamp.harness.system.ssp.static_response (the lines' own load at the
    offset) it stays within a centimetre over 200 s; started at the linear answer (the
    lines' stiffness at rest) it swings by more than half a metre."""
    from floatdamp.harness.evaluation.fmu_runner import FMURunner
    from floatdamp.harness.system.ssp import PLATFORM, SystemSpec, static_response, steady_thrust
    from test_native import simulate_with

    thrust = steady_thrust(11.4)
    model = SystemSpec("baseline", model="oc4", mooring="catenary").checked().platform_model()
    lin = model.linear()
    lever = model.platform.hub_height - model.platform.zG
    q_lin = np.linalg.solve(lin.K, lin.F @ np.array([thrust, 0.0, lever * thrust]))[:3]
    runner = FMURunner(fmus[PLATFORM], "catenary_statics")
    swing = {}
    try:
        for name, start in (("nonlinear", static_response(model, thrust)), ("linear", q_lin)):
            values = {"radiation_model": 1, "viscous_drag": True, "mooring_model": 3,
                      "F_hub": thrust, "x1_0": start[0], "z1_0": start[1],
                      "theta1_0": start[2]}
            out = simulate_with(runner, values, 2000, 0.1, ("surge", "pitch"))
            swing[name] = float(np.ptp(out[:, 0]))
    finally:
        runner.close()
    assert swing["nonlinear"] < 0.01, swing
    assert swing["linear"] > 0.5, swing


def _run_baseline(lc, fmus, folder):
    from floatdamp.harness.system.loadcase import case_loads, run_case
    from floatdamp.harness.system.ssp import write_system

    ssp = folder / "FloatingTurbine.ssp"
    write_system(lc.spec("baseline", 1), ssp, fmus=fmus)
    run_case(str(ssp), str(folder / "c.json"), str(folder / "c.csv"), lc.duration, lc.step,
             lc.transient)
    return case_loads(lc, folder / "c.csv")


def test_the_operating_point_start_removes_the_thrust_transient(tmp_path, fmus):
    """Steady 11.4 m/s, still water: started at rest the mean thrust (about 580 kN) swings
    the platform by metres in surge; started at the operating point a tenth of that (what
    is left: the rotor starts at the Wind FMU's 8 m/s before its first step, floatdamp.harness.system.ssp)."""
    from floatdamp.harness.system.cosim import read_csv

    swing = {}
    for start in ("rest", "equilibrium"):
        lc = _case(hs=0.0, tp=None, duration=120.0, transient=100.0, native=True, start=start)
        (tmp_path / start).mkdir()
        _run_baseline(lc, fmus, tmp_path / start)
        t, s = read_csv(tmp_path / start / "c.csv")
        swing[start] = float(np.ptp(s["surge"][t <= 100.0]))
    assert swing["rest"] > 3.0
    assert swing["equilibrium"] < 0.1 * swing["rest"]


# The sea is a random record: its elevation std over the window's halves (225 s each) is
# 0.451 and 0.562 m for seed 1 (22 %), so the halves are compared with the sea's own change
# taken out (floatdamp.harness.system.loadcase.sea_halves). Measured, native FMUs, seed 1: started at rest in a
# sea switched on at t = 0 the surge halves differed by 34 % (paper) and 40 % (oc4 catenary);
# the start in the steady wave response and at the catenary's own equilibrium removed it.
@pytest.mark.parametrize("model, mooring", [("paper", "linear"), ("oc4", "catenary")])
def test_a_case_started_at_the_operating_point_has_settled_halves(tmp_path, fmus, model,
                                                                  mooring):
    """Issue 18: surge and pitch std over the first and the second half of the window agree
    within 5 % (900 s, Hs 2 m, Tp 10 s, 11.4 m/s, steady wind, baseline), the sea's own
    change between the halves taken out."""
    from floatdamp.harness.system.loadcase import drift_check, resolve, sea_halves

    lc = _case(model=model, mooring=mooring, native=True)
    used, _ = resolve(lc, None, progress=lambda m: None)
    halves = _run_baseline(used, fmus, tmp_path)["halves_std"]
    sea = sea_halves(used, "baseline", 1)
    assert drift_check([sea["surge"]])["change_pct"] > 10.0  # the record itself changes
    for sig in ("surge", "pitch"):
        d = drift_check([halves[sig]], [sea[sig]])
        assert d["ok"], (sig, halves[sig], sea[sig], d)
