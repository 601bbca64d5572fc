"""The pitch-loop tuning reproduces ROSCO's own NREL 5 MW gain schedule at the land tuning,
places the closed loop where asked on the plant it controls, and writes a DISCON.IN that
ROSCO accepts."""
import numpy as np
import pytest

from floatdamp.aero.rotor import (GEARBOX_RATIO, J_DRIVETRAIN, ControllerSettings,
                                  DisconFile, PerformanceTables, Rotor, installed_rosco_files,
                                  operating_point)
from floatdamp.aero.tuning import (FLOATING_FEEDBACK_WIND, LAND, linearise_rotor,
                                   schedule_speeds, tune_pitch_loop)

FILES = installed_rosco_files()
DISCON = DisconFile.read(FILES.discon)
ROTOR = Rotor(PerformanceTables.read(FILES.performance))


def test_land_tuning_reproduces_roscos_shipped_schedule():
    # same method, our plant (Cq table bilinear, generator efficiency in the torque balance)
    # against the toolbox's (Cp spline): the schedule agrees within the interpolation's spread
    t = tune_pitch_loop(ROTOR, DISCON, **LAND)
    assert len(t.angles) == DISCON.float("PC_GS_n") == 30
    np.testing.assert_allclose(t.angles, DISCON.floats("PC_GS_angles"), atol=0.005)  # 0.3 deg
    np.testing.assert_allclose(t.kp, DISCON.floats("PC_GS_KP"), rtol=0.06)
    np.testing.assert_allclose(t.ki, DISCON.floats("PC_GS_KI"), rtol=0.02)


@pytest.mark.parametrize("omega_pc, zeta_pc", [(0.6, 0.7), (0.2, 0.7), (0.15, 1.0)])
def test_closed_loop_on_the_unfitted_plant_is_where_it_was_placed(omega_pc, zeta_pc):
    # ROSCO's PI on omega_ref - omega_g closes s^2 + (B Kp - A) s + B Ki. On the plant fitted
    # by lines in V the poles are placed exactly; on each point's own A, B (the real plant)
    # they are within 10 % except next to rated, where the fit is worst (the
    # toolbox's linearize=True behaves the same)
    t = tune_pitch_loop(ROTOR, DISCON, omega_pc, zeta_pc)
    for a, b, kp, ki in zip(t.a, t.b, t.kp, t.ki):
        # s^2 + 2 zeta w s + w^2: the product of the poles is w^2, their sum -2 zeta w
        assert b * ki == pytest.approx(omega_pc ** 2, rel=1e-12)
        assert b * kp - a == pytest.approx(2 * zeta_pc * omega_pc, rel=1e-12)
    settings = ControllerSettings.from_discon(DISCON)
    lin = linearise_rotor(ROTOR, settings, schedule_speeds())
    a = (lin.dq_domega + settings.rated_power / (settings.efficiency * lin.rotor_speed ** 2)) \
        / J_DRIVETRAIN
    b = GEARBOX_RATIO * lin.dq_dbeta / J_DRIVETRAIN
    assert np.all(b < 0) and np.all(t.ki < 0)
    wn = np.sqrt(b * t.ki)
    zeta = (b * t.kp - a) / (2 * wn)
    assert np.all(zeta > 0)                                  # stable at every point
    np.testing.assert_allclose(wn, omega_pc, rtol=0.25)
    np.testing.assert_allclose(zeta, zeta_pc, rtol=0.25)
    above = lin.wind_speed >= 12.5
    np.testing.assert_allclose(wn[above], omega_pc, rtol=0.1)
    np.testing.assert_allclose(zeta[above], zeta_pc, rtol=0.1)


def test_floating_feedback_gain_is_the_torque_sensitivity_ratio():
    settings = ControllerSettings.from_discon(DISCON)
    t = tune_pitch_loop(ROTOR, DISCON, 0.2, 0.7)
    omega, beta, _ = operating_point(ROTOR, settings, FLOATING_FEEDBACK_WIND, peak_shaving=False)
    v = FLOATING_FEEDBACK_WIND
    # independent finite differences of the plant torque, two grid steps wide
    dq_dv = (ROTOR.torque(omega, beta, v + 0.2) - ROTOR.torque(omega, beta, v - 0.2)) / 0.4
    h = np.radians(2.0)
    dq_db = (ROTOR.torque(omega, beta + h, v) - ROTOR.torque(omega, beta - h, v)) / (2 * h)
    assert t.fl_kp == pytest.approx(dq_dv / dq_db, rel=0.1)
    assert -0.1 < t.fl_kp < -0.04          # s (README: about -0.07 s)


def test_tuned_discon_changes_only_the_tuned_entries():
    t = tune_pitch_loop(ROTOR, DISCON, 0.2, 0.7)
    out = t.apply(DISCON, floating_feedback=True)
    assert out.float("Fl_Mode") == 1 and out.float("Fl_Kp") == pytest.approx(t.fl_kp, rel=1e-9)
    np.testing.assert_allclose(out.floats("PC_GS_KP"), t.kp, rtol=1e-9)
    def value(d, name):
        try:
            return tuple(d.floats(name))
        except ValueError:          # a file name or a flag word
            return d.raw(name)
    changed = {name for name in DISCON.index if value(DISCON, name) != value(out, name)}
    assert changed == {"PC_GS_angles", "PC_GS_KP", "PC_GS_KI", "Fl_Mode", "Fl_Kp"}
    assert len(out.lines) == len(DISCON.lines)


def test_bad_targets_are_refused():
    with pytest.raises(ValueError, match="omega_pc"):
        tune_pitch_loop(ROTOR, DISCON, 0.0, 0.7)
    with pytest.raises(ValueError, match="zeta_pc"):
        tune_pitch_loop(ROTOR, DISCON, 0.2, float("nan"))
