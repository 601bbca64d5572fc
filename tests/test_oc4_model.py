"""The platform as it floats (`oc4` model): Cummins radiation, viscous drag, MoorDyn mooring
and ballast compensation, each against an independent physical fact."""
import math

import numpy as np
import pytest

from floatdamp.dynamics.analysis import log_decrement_damping, zero_upcrossing_period
from floatdamp.dynamics.model import MODELS, SemisubModel, model_options
from floatdamp.dynamics.modes import natural_modes
from python_reference.simulate import free_decay, linear_mechanics, simulate
from floatdamp.hydrodynamics.hydro import shipped_table
from floatdamp.platform import OC4

TABLE = shipped_table()


def _frequency_domain(model_const_at, omega, F, extra):
    """[-w^2 (M + A(w)) + i w (B(w) + extra) + K]^-1 F of the rigid platform (BEM A, B)."""
    m = model_const_at(omega)
    lin = m.linear()
    Z = -omega ** 2 * lin.M + 1j * omega * (lin.C + extra) + lin.K
    return np.linalg.solve(Z, F)


def test_cummins_forced_response_matches_frequency_domain():
    """A harmonic surge force, heave force or pitch moment at ten frequencies over 0.1-1.5
    rad/s: the Cummins time-domain response of the loaded DOF settles to the
    frequency-domain amplitude and phase built from the BEM A(w), B(w) within 1 %. The same
    extra linear damping (10 % of critical on each DOF) is added to both so that transients
    die out in the run."""
    cummins = SemisubModel("baseline", radiation="cummins", mooring="linear")
    lin0 = cummins.linear()
    wn = np.sqrt(np.diag(lin0.K) / np.diag(lin0.M))
    extra = np.diag(2 * 0.10 * wn * np.diag(lin0.M))
    cummins = SemisubModel("baseline", radiation="cummins", mooring="linear",
                           extra_damping=extra)
    dt = 0.05
    n_settle = int(round(8 / (0.10 * wn.min()) / dt))  # eight time constants
    for omega in np.linspace(0.1, 1.5, 10):
        n_fit = int(round(4 * 2 * math.pi / omega / dt))
        n = n_settle + n_fit
        t_hold = dt * np.arange(n)  # ZOH: the load over step i is its value at t_i
        t = dt * np.arange(1, n + 1)[-n_fit:]
        # a ZOH input lags the continuous one by dt/2
        basis = np.column_stack([np.cos(omega * (t - dt / 2)), np.sin(omega * (t - dt / 2))])
        for dof, amplitude in enumerate((2e5, 1e6, 3e7)):
            F = np.zeros(3)
            F[dof] = amplitude
            loads = np.outer(np.cos(omega * t_hold), F)
            traj = simulate(cummins, cummins.initial_state(), n, dt, inputs=loads)
            a, b = np.linalg.lstsq(basis, traj.y[-n_fit:, dof], rcond=None)[0]
            X_td = a - 1j * b
            X_fd = _frequency_domain(
                lambda w: SemisubModel("baseline", omega=w, mooring="linear"), omega, F,
                extra)[dof]
            assert abs(X_td - X_fd) / abs(X_fd) < 0.01, (omega, dof, X_td, X_fd)


def test_cummins_heave_decay_period_equals_self_consistent_period():
    """Without drag the Cummins heave decay oscillates at the constant-coefficient model's
    self-consistent natural period (coefficients at the mode's own frequency) within 1 %."""
    model = SemisubModel("baseline", radiation="cummins")
    traj = free_decay(model, "heave")
    T_decay = zero_upcrossing_period(traj.t, traj.heave)
    modes = natural_modes("baseline")
    i = int(np.argmin(np.abs(np.array(modes["periods_s"]) - 17.3)))
    zeta = modes["damping_ratios"][i]
    T_damped = modes["periods_s"][i] / math.sqrt(1 - zeta ** 2)
    assert T_decay == pytest.approx(T_damped, rel=0.01)


def test_drag_damping_grows_with_amplitude():
    """Quadratic drag: the heave decay's log-decrement damping ratio is larger from a 2 m
    release than from a 0.5 m release, and both exceed the drag-free one."""
    zetas = []
    for z0, drag in ((0.5, False), (0.5, True), (2.0, True)):
        model = SemisubModel("baseline", radiation="cummins", drag=drag)
        y0 = model.initial_state(z1_0=z0)
        traj = simulate(model, y0, 2400, 0.05, nonlinear=True)
        zetas.append(log_decrement_damping(traj.t, traj.heave, cycles=3))
    free, small, large = zetas
    assert small > 2 * free
    assert large > 1.5 * small


def test_moordyn_decay_period_matches_linearised_mooring():
    """Small pitch decay (1 deg): MoorDyn lines and the OC4 linearised mooring matrix give
    the pitch period within 2 %, while leaving the mooring out changes it by more."""
    periods = {}
    for mooring in ("linear", "moordyn", "none"):
        model = SemisubModel("baseline", mooring=mooring)
        y0 = model.initial_state(theta1_0=math.radians(1.0))
        traj = simulate(model, y0, 1600, 0.1, nonlinear=True)
        periods[mooring] = zero_upcrossing_period(traj.t, traj.pitch)
    assert periods["moordyn"] == pytest.approx(periods["linear"], rel=0.02)
    assert abs(periods["none"] / periods["linear"] - 1) > 0.02


@pytest.mark.parametrize("config", ["tmd", "tid"])
def test_ballast_compensation_keeps_the_rigid_mass_properties(config):
    """Dampers that replace ballast leave the system's rigid-body mass matrix (dampers
    locked at rest) equal to the undamped platform's: the equilibrium cannot move."""
    base = SemisubModel("baseline", omega=0.36).linear().M
    model = SemisubModel(config, mass_ratio=0.07, omega=0.36, ballast_compensation=True)
    lin = model.linear()
    R = np.zeros((lin.n, 3))
    R[:3, :3] = np.eye(3)  # damper coordinates locked (zero stroke)
    # the damper masses' own pitch inertia is counted in J1 as ballast would be
    rigid = R.T @ lin.M @ R
    np.testing.assert_allclose(rigid, base, rtol=1e-12, atol=1e-6 * np.abs(base).max())
    paper = SemisubModel(config, mass_ratio=0.07, omega=0.36).linear()
    assert (R.T @ paper.M @ R)[0, 0] == pytest.approx(base[0, 0] + 0.07 * OC4.m1, rel=1e-9)


def test_parameters_are_packed_by_name_with_the_body_from_the_closed_form():
    """The equations' parameters: the platform's values of their names, the damper mass
    mu m1 / 3, the network's damper values (a built-in one the TMD lacks: 0), zP = 0 and the
    body's m1, J1 unchanged without ballast compensation; with it the body keeps what the
    dampers do not replace (mass and the system CG conserved)."""
    tmd = SemisubModel("tmd", mass_ratio=0.05, omega=0.36, k=3e4, c=2e4)
    p = dict(zip(tmd.eom.PARAMETERS, tmd.p))
    for name in ("m1", "J1", "J_damper", "Lx", "Lz", "L_mass0", "L_inter0"):
        assert p[name] == getattr(OC4, name), name
    assert p["m_damper"] == pytest.approx(0.05 * OC4.m1 / 3, rel=1e-15)
    assert (p["k"], p["c"], p["b"], p["kd"], p["zP"]) == (3e4, 2e4, 0.0, 0.0, 0.0)
    comp = SemisubModel("tmd", mass_ratio=0.05, omega=0.36, ballast_compensation=True)
    q = dict(zip(comp.eom.PARAMETERS, comp.p))
    assert q["m1"] + 3 * q["m_damper"] == pytest.approx(OC4.m1, rel=1e-14)
    z_r = OC4.Lz - OC4.L_mass0  # each replaced ballast mass's height above the CG
    assert q["m1"] * q["zP"] + 3 * q["m_damper"] * z_r == pytest.approx(0.0, abs=1e-6 * OC4.m1)
    assert 0 < q["J1"] < OC4.J1


def test_presets():
    assert model_options("paper") == MODELS["paper"]
    assert model_options("oc4", drag=False)["drag"] is False
    assert model_options("oc4")["radiation"] == "cummins"


def test_drag_held_per_step_equals_drag_inside_the_integrator():
    """Coupling the drag once per 0.0125 s step (as the FMUs do) changes a heave decay's
    RMS by less than 0.05 % against drag evaluated at every integrator stage."""
    rms = {}
    for coupling in ("step", "continuous"):
        model = SemisubModel("tmd", mass_ratio=0.05, drag=True, drag_coupling=coupling)
        traj = free_decay(model, "heave", duration=40.0, dt=0.0125)
        rms[coupling] = traj.heave_rms()
    assert rms["step"] == pytest.approx(rms["continuous"], rel=5e-4)


@pytest.mark.parametrize("config, options, linear", [
    ("baseline", model_options("oc4"), True),
    ("baseline", model_options("paper", drag=True), True),
    ("tmd", {"mass_ratio": 0.0, "drag": True}, True),     # dampers frozen: the bare platform
    ("tmd", model_options("oc4", mooring="catenary"), False),  # columns tilt the dampers
    ("tid", {"mass_ratio": 0.05, "drag": True}, False),
    ("baseline", {"drag": True, "drag_coupling": "continuous"}, False),
])
def test_exact_step_of_linear_mechanics_equals_the_integrator(config, options, linear):
    """The bare platform's exact equations of motion are linear (mass matrix free of the
    pose, no velocity forces): with the drag and the mooring held over a step its nonlinear
    path takes the exact zero-order-hold step, equal to adaptive Dormand-Prince to 1e-10
    relative RMS of the excited DOF over 40 s of heave and pitch decays, every state to 1e-9
    of the largest (the damped models and the continuous drag still integrate)."""
    model = SemisubModel(config, **options)
    assert linear_mechanics(model) is linear
    if not linear:
        return
    for test in ("heave", "pitch"):
        exact = free_decay(model, test, duration=40.0, dt=0.0125)
        model._linear_mech = False  # force the integrator
        dopri = free_decay(model, test, duration=40.0, dt=0.0125)
        model._linear_mech = True
        a, b = getattr(exact, test), getattr(dopri, test)
        assert math.sqrt(np.mean((a - b) ** 2)) <= 1e-10 * math.sqrt(np.mean(b ** 2))
        assert np.abs(exact.y - dopri.y).max() <= 1e-9 * np.abs(dopri.y).max()


def test_an_overflowing_step_is_refused_as_non_finite():
    """The generated equations take Python floats, which overflow with an exception rather
    than to inf: a step driven that far is still refused as a non-finite state (not as a
    mooring failure, there is none), and leaves no trace."""
    from python_reference.engine import PlatformStepper

    e = PlatformStepper("tmd")
    for name, value in (("nonlinear", True), ("M_pitch", 1e200)):
        assert e.set(name, value) is None
    assert e.initialize() is None
    x0 = e.full_state().copy()
    msg = e.step(0.0, 1.0)
    assert "non-finite state" in msg and "mooring" not in msg
    assert e.time == 0.0 and np.array_equal(e.full_state(), x0)
