"""The designer's numbers of an optimum: strokes, forces, tuned mode, mistuning, column fit."""
import json
import subprocess
import sys

import pytest

from floatdamp.platform import OC4
from floatdamp.harness.design.metrics import free_stroke


def test_free_stroke_is_the_room_of_the_upper_column():
    # 26 m of upper column (z = +12 m down to the base column top at -14 m)
    assert free_stroke() == pytest.approx(min(OC4.L_mass0, 26.0 - OC4.L_mass0))


@pytest.fixture(scope="module")
def tmd_pitch():
    proc = subprocess.run([sys.executable, "-m", "floatdamp.harness.cli", "optimize", "--config", "tmd",
                           "--test", "pitch", "--mass-ratio", "0.03", "--json"],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout)


def test_an_optimum_is_a_minimum_of_mistuning(tmd_pitch):
    mis = tmd_pitch["design"]["mistuning_rms_change_pct"]
    assert mis["k-10%"] > 0 and mis["k+10%"] > 0


def test_the_tuned_mode_sits_at_the_pitch_resonance_and_is_damped(tmd_pitch):
    tm = tmd_pitch["design"]["tuned_mode"]
    # the baseline pitch mode is at 0.238 rad/s; a TMD splits it into two close modes
    assert 0.8 * 0.238 < tm["omega_rad_s"] < 1.2 * 0.238
    assert tm["damping_ratio"] > 0.01  # the baseline pitch mode has almost none


def test_strokes_and_forces_are_reported_with_the_column_check(tmd_pitch):
    d = tmd_pitch["design"]
    assert d["stroke_max_m"] >= d["stroke_rms_m"] > 0
    assert d["damper_force_max_N"] > 0
    assert d["exceeds_free_stroke"] == (d["stroke_max_m"] > d["free_stroke_m"])
