"""Rotor thrust at the hub: its load about the CG follows the lever arm on the exact pose."""
import math

import numpy as np
import pytest

from python_reference.engine import PlatformStepper
from floatdamp.platform import OC4

F = 8e5  # N, about the NREL 5 MW rated thrust
DT = 0.05


def _run(config, nonlinear, feed, n=300):
    s = PlatformStepper(config)
    s.set("nonlinear", nonlinear)
    assert s.initialize() is None
    rows = []
    for i in range(n):
        out = dict(zip(s.output_names, s.outputs))
        feed(s, out)
        assert s.step(i * DT, DT) is None
        rows.append(dict(zip(s.output_names, s.outputs)))
    return rows


@pytest.mark.parametrize("config", ["baseline", "tid"])
def test_hub_thrust_is_a_surge_force_and_its_lever_moment(config):
    lever = OC4.hub_height - OC4.zG
    assert lever == pytest.approx(99.89)
    # linear model: F_hub == (F_surge, M_pitch) = (F, lever F)
    hub = _run(config, False, lambda s, o: s.set("F_hub", F))
    equiv = _run(config, False, lambda s, o: (s.set("F_surge", F), s.set("M_pitch", lever * F)))
    for a, b in zip(hub, equiv):
        # the motion is the same; the tower's internal moment is not (a thrust at the hub
        # bends the tower, the same load applied at the CG does not)
        for k in set(a) - {"tower_base_moment"}:
            assert a[k] == pytest.approx(b[k], rel=1e-10, abs=1e-12)
    # nonlinear model: the moment is lever cos(pitch) F with the pitch at the step start
    hub = _run(config, True, lambda s, o: s.set("F_hub", F))
    equiv = _run(config, True, lambda s, o: (
        s.set("F_surge", F), s.set("M_pitch", lever * math.cos(o["pitch"]) * F)))
    for a, b in zip(hub, equiv):
        assert a["pitch"] == pytest.approx(b["pitch"], rel=1e-9, abs=1e-14)
    last = hub[-1]
    assert abs(last["pitch"]) > 0.02  # the thrust did pitch the platform
    assert last["hub_surge"] == pytest.approx(last["surge"] + lever * math.sin(last["pitch"]),
                                              rel=1e-12)
    assert last["hub_velocity"] == pytest.approx(
        last["surge_velocity"] + lever * math.cos(last["pitch"]) * last["pitch_velocity"],
        rel=1e-9)


# ------------------------------------------------------------------ aerodynamic damping
def _coupled_pitch_decay(wind, offset_deg=3.0, duration=160.0, h=0.025):
    """Platform (paper model, linearised mooring) coupled to the NREL 5 MW rotor with ROSCO
    (hub velocity to the rotor, thrust to F_hub, Jacobi exchange per step, as libcosim),
    released ``offset_deg`` of pitch away from its static equilibrium under the steady
    thrust; ``wind`` None: no rotor. Returns (t, pitch - equilibrium pitch) in rad."""
    from floatdamp.aero.rotor import RotorStepper, installed_rosco_files
    try:
        installed_rosco_files()
    except FileNotFoundError as exc:  # names `floatdamp install-rosco`
        pytest.skip(str(exc))
    from floatdamp.harness.system.ssp import static_response, steady_thrust

    p = PlatformStepper("baseline")
    assert p.set("mooring_model", 1) is None
    thrust0 = 0.0 if wind is None else steady_thrust(wind)
    x0, z0, th0 = static_response(p._make_model(), thrust0)
    for name, v in (("x1_0", x0), ("z1_0", z0), ("theta1_0", th0 + math.radians(offset_deg))):
        assert p.set(name, v) is None
    assert p.initialize() is None
    rotor = None
    if wind is not None:
        rotor = RotorStepper()
        assert rotor.set("wind_speed", wind) is None
        assert rotor.initialize(0.0) is None
    names = p.output_names
    t, pitch = [], []
    for i in range(int(round(duration / h))):
        out = dict(zip(names, p.outputs))
        if rotor is not None:
            assert rotor.set("hub_velocity", out["hub_velocity"]) is None
            assert p.set("F_hub", rotor.get("thrust")) is None
            assert rotor.step(i * h, h) is None
        assert p.step(i * h, h) is None
        t.append((i + 1) * h)
        pitch.append(p.outputs[names.index("pitch")] - th0)
    if rotor is not None:
        rotor.close()
    return np.array(t), np.array(pitch)


def test_a_pitch_decay_in_8_m_s_wind_decays_faster_than_without_wind():
    from floatdamp.dynamics.analysis import log_decrement_damping

    t0, still = _coupled_pitch_decay(None)
    t1, wind = _coupled_pitch_decay(8.0)
    z_still = log_decrement_damping(t0, still, cycles=4)
    z_wind = log_decrement_damping(t1, wind, cycles=4)
    # the paper model has almost no pitch damping of its own (radiation at one frequency)
    assert z_still < 0.01
    # below rated the rotor's thrust falls as the hub moves downwind: aerodynamic damping
    # (about 66 kN s/m at the hub, tests/test_rotor.py) adds a few percent of critical
    assert z_wind > z_still + 0.01, (z_still, z_wind)
    # and the late amplitude is smaller
    late = t0 > 100.0
    assert np.max(np.abs(wind[late])) < 0.8 * np.max(np.abs(still[late]))
