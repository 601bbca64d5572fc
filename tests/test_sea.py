"""The frequency-domain sea response (floatdamp.dynamics.spectral) against the time domain
of the same linear model, and its equivalent linearisation of drag."""
import json
import math
import subprocess
import sys

import numpy as np
import pytest

from floatdamp.dynamics.model import SemisubModel
from floatdamp.dynamics.spectral import LinearResponse, sea_response
from python_reference.engine import PlatformStepper
from floatdamp.hydrodynamics.hydro import shipped_table
from floatdamp.platform import OC4

HS, TP = 3.0, 8.0
OC4_LINEAR = dict(radiation="cummins", mooring="linear")


@pytest.fixture(scope="module")
def table():
    t = shipped_table()
    assert t.X is not None, "the shipped dataset has the wave excitation"
    return t


def _time_domain_std(config, seed, hours=1.5, dt=0.1, transient=0.0, **values):
    s = PlatformStepper(config)
    for name, v in dict(wave_model=2, wave_height=HS, wave_period=TP, wave_seed=seed,
                        radiation_model=1, mooring_model=1, **values).items():
        assert s.set(name, v) is None
    assert s.initialize() is None
    # start on the steady state of the sea's components: the slow surge and pitch modes
    # (113 s, 26 s, outside the wave band and almost undamped) would otherwise ring for hours
    # with the start-up transient, which no spectral integral of the sea contains
    sea, F = s.sea, s._excitation._F  # component load amplitudes, Re(F_j e^{i w_j t})
    xhat = s.model.linear().frequency_response(sea.omega)  # (N, ns, 3)
    s.x = np.einsum("jsk,jk->s", xhat, F).real
    s._update_outputs(s._inputs())
    names = s.output_names
    keep = [names.index(n) for n in ("surge", "heave", "pitch")]
    n = int(round(hours * 3600 / dt))
    out = np.empty((n, 3))
    for i in range(n):
        assert s.step(i * dt, dt) is None
        out[i] = [s.outputs[j] for j in keep]
    out = out[int(transient / dt):]
    return {"surge_m": out[:, 0].std(), "heave_m": out[:, 1].std(),
            "pitch_deg": math.degrees(out[:, 2].std())}


@pytest.mark.parametrize("config", ["baseline", "tmd"])
def test_sea_std_equals_a_long_time_domain_run_of_the_linear_model(table, config):
    kw = {} if config == "baseline" else dict(mass_ratio=0.05, k=2.8e4, c=2.1e4)
    fd = sea_response(config, hs=HS, tp=TP, **OC4_LINEAR, **kw)["std"]
    td = _time_domain_std(config, seed=5, **kw)
    for key in ("surge_m", "heave_m", "pitch_deg"):
        assert td[key] == pytest.approx(fd[key], rel=0.02), (key, td[key], fd[key])


@pytest.mark.parametrize("config,kw", [
    ("baseline", {}), ("tmd", dict(mass_ratio=0.05, k=4e4, c=2e4)),
    ("tid", dict(mass_ratio=0.03)), ("tid", dict(mass_ratio=0.0)),
    ("tid", dict(mass_ratio=0.05, c=0.0, extra_damping=np.diag([1e5, 2e5, 3e8])))])
def test_receptance_and_modal_paths_equal_a_direct_solve(table, config, kw):
    """The sea response's dynamic-stiffness solve (damper blocks eliminated in closed form,
    Cummins memory by its kernel) and the eigen-decomposition path both equal a direct solve
    of (i w I - A) x = B X per frequency."""
    model = SemisubModel(config, linearized=True, **OC4_LINEAR, **kw)
    lin = model.linear()
    A, B = lin.state_space()
    w = np.linspace(0.3, 2.0, 9)
    X = table.excitation(w, OC4)
    direct = np.array([np.linalg.solve(1j * wi * np.eye(len(A)) - A, B @ x) for wi, x in zip(w, X)])
    tol = dict(rtol=1e-9, atol=1e-12 * np.abs(direct).max())
    assert np.allclose(LinearResponse(model).response(w, X), direct, **tol)
    assert np.allclose(lin.receptance(w, X), direct[:, :lin.n], **tol)


def test_receptance_of_uncoupled_oscillators_is_analytic():
    """Three independent oscillators: q = F u / (k - w^2 m + i w c); and a fully coupled
    system (no damper blocks) takes the dense solve, equal to the state-space response."""
    from floatdamp.mechanics.linear import LinearSystem

    m, c, k = np.array([2.0, 3.0, 5.0]), np.array([0.1, 0.0, 2.0]), np.array([7.0, 1.0, 4.0])
    sys3 = LinearSystem(np.diag(m), np.diag(c), np.diag(k), np.eye(3))
    w = np.array([0.3, 1.1, 2.5])
    u = np.array([[1.0, 2.0, 3.0], [0.5j, 1.0, -1.0], [1.0, 1j, 0.0]])
    assert np.allclose(sys3.receptance(w, u), u / (k - w[:, None] ** 2 * m + 1j * w[:, None] * c),
                       rtol=1e-13)
    rng = np.random.default_rng(3)
    R = rng.normal(size=(6, 6))
    M, K = R @ R.T + 6 * np.eye(6), R.T @ R + np.eye(6)
    dense = LinearSystem(M, 0.1 * K, K, rng.normal(size=(6, 2)))
    u = rng.normal(size=(3, 2)) + 1j * rng.normal(size=(3, 2))
    ref = np.einsum("wsj,wj->ws", dense.frequency_response(w), u)[:, :6]
    assert np.allclose(dense.receptance(w, u), ref, rtol=1e-11, atol=1e-14)


def test_without_drag_it_is_the_exact_linear_response(table):
    """The integral converges on the grid it reports."""
    res = sea_response("tid", hs=HS, tp=TP, mass_ratio=0.03, **OC4_LINEAR)
    assert res["drag_iterations"] == 0 and res["equivalent_damping"] == [[0.0] * 3] * 3
    finer = sea_response("tid", hs=HS, tp=TP, mass_ratio=0.03, level=4 * res["grid_level"],
                         **OC4_LINEAR)
    for k, v in res["std"].items():
        assert finer["std"][k] == pytest.approx(v, rel=2e-3)


def test_equivalent_linearisation_converges_to_its_fixed_point(table):
    still = sea_response("baseline", hs=HS, tp=TP, **OC4_LINEAR)
    drag = sea_response("baseline", hs=HS, tp=TP, drag=True, drag_tol=1e-8, **OC4_LINEAR)
    assert 1 <= drag["drag_iterations"] < 100
    loose = sea_response("baseline", hs=HS, tp=TP, drag=True, drag_tol=1e-3, **OC4_LINEAR)
    assert loose["drag_iterations"] < drag["drag_iterations"]
    for k, v in drag["std"].items():  # the tolerance is the error: a tighter one moves little
        assert loose["std"][k] == pytest.approx(v, rel=2e-3)
    B = np.array(drag["equivalent_damping"])
    assert np.allclose(B, B.T) and np.all(np.linalg.eigvalsh(B) >= -1e-9 * np.abs(B).max())
    assert B[1, 1] > 0 and np.all(np.array(drag["element_coefficients"]) > 0)
    # drag acts (damping and its own wave excitation): the answer differs from the still one
    assert abs(drag["std"]["heave_m"] / still["std"]["heave_m"] - 1) > 0.01
    # without drag the response is linear in the wave height; with it, it is not
    lin2 = sea_response("baseline", hs=2 * HS, tp=TP, **OC4_LINEAR)
    assert lin2["std"]["heave_m"] == pytest.approx(2 * still["std"]["heave_m"], rel=1e-9)
    big = sea_response("baseline", hs=2 * HS, tp=TP, drag=True, **OC4_LINEAR)
    assert abs(big["std"]["heave_m"] / drag["std"]["heave_m"] - 2.0) > 1e-3


def test_sea_command_prints_the_stds_and_refuses_a_bad_sea():
    def cli(*args):
        return subprocess.run([sys.executable, "-m", "floatdamp.harness.cli", "sea", *args],
                              capture_output=True, text=True, timeout=300)

    proc = cli("--config", "tmd", "--model", "oc4", "--hs", "3", "--tp", "8", "--json")
    assert proc.returncode == 0, proc.stderr
    res = json.loads(proc.stdout)
    assert set(res["std"]) == {"surge_m", "surge_swl_m", "heave_m", "pitch_deg",
                               "nacelle_acceleration_m_s2", "stroke_2_m", "stroke_3_m",
                               "stroke_4_m"}
    assert res["drag_iterations"] >= 1 and all(v > 0 for v in res["std"].values())
    bad = cli("--config", "baseline", "--hs", "4", "--tp", "2")
    assert bad.returncode == 2 and "--hs = 4.0 is not allowed" in bad.stderr


def test_equivalent_linearisation_against_a_monte_carlo_of_the_nonlinear_model(native_dir,
                                                                                 table):
    """Heave and pitch standard deviations with Morison drag: the frequency-domain
    linearisation against time-domain runs of the nonlinear model (native FMU: Cummins,
    quadratic drag on the relative velocity with the wave kinematics, linearised mooring)
    over two seeds of 40 min, within 5 %. Surge is not compared: quadratic drag drives
    slow surge at difference frequencies, which no linearisation has."""
    from floatdamp.harness.evaluation.fmu_runner import FMURunner
    from test_native import simulate_with

    fd = sea_response("baseline", hs=HS, tp=TP, drag=True, **OC4_LINEAR)["std"]
    runner = FMURunner(native_dir / "SemisubBaseline.fmu", "monte_carlo")
    dt, n, skip = 0.05, 48000, 6000  # 40 min after a 5 min start
    stds = {"heave_m": [], "pitch_deg": []}
    try:
        for seed in (1, 2):
            out = simulate_with(runner, dict(wave_model=2, wave_height=HS, wave_period=TP,
                                             wave_seed=seed, radiation_model=1,
                                             viscous_drag=True, mooring_model=1),
                                n + skip, dt, ("heave", "pitch"))[skip:]
            stds["heave_m"].append(out[:, 0].std())
            stds["pitch_deg"].append(math.degrees(out[:, 1].std()))
    finally:
        runner.close()
    for key, values in stds.items():
        assert np.mean(values) == pytest.approx(fd[key], rel=0.05), (key, values, fd[key])
