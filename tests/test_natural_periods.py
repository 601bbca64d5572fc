"""OC4 Phase II natural periods from both hydro sources (coefficients at each mode's own
frequency): heave 17.3 s, pitch 26.8 s."""
import numpy as np
import pytest

from floatdamp.dynamics.modes import natural_modes

HEAVE_OC4, PITCH_OC4 = 17.3, 26.8


def _closest(periods, target):
    periods = np.asarray(periods)
    return float(periods[np.argmin(np.abs(periods - target))])


@pytest.mark.parametrize("mooring", [False, True])
def test_heave_period_within_2_percent(any_ds, mooring):
    res = natural_modes("baseline", hydro=any_ds, mooring=mooring)
    T = _closest(res["periods_s"], HEAVE_OC4)
    assert abs(T / HEAVE_OC4 - 1) < 0.02, res


def test_pitch_period_without_mooring_within_3_percent(any_ds):
    res = natural_modes("baseline", hydro=any_ds)
    assert len(res["periods_s"]) == 2  # heave and pitch; surge has no restoring
    T = _closest(res["periods_s"], PITCH_OC4)
    assert abs(T / PITCH_OC4 - 1) < 0.03, res


def test_mooring_shortens_pitch_by_a_few_percent(any_ds):
    free = _closest(natural_modes("baseline", hydro=any_ds)["periods_s"], PITCH_OC4)
    moored = natural_modes("baseline", hydro=any_ds, mooring=True)
    assert len(moored["periods_s"]) == 3  # the mooring adds the surge mode
    assert moored["periods_s"][-1] > 100.0  # surge, OC4 ~ 107-113 s
    T = _closest(moored["periods_s"], PITCH_OC4)
    assert 0.01 < 1 - T / free < 0.08


def test_self_consistent_frequency_matches_period(any_ds):
    res = natural_modes("baseline", hydro=any_ds)
    for T, w in zip(res["periods_s"], res["omega_rad_s"]):
        assert 2 * np.pi / T == pytest.approx(w, rel=1e-6)


def test_modes_cli_json_keys_and_order():
    import json
    import subprocess
    import sys

    out = subprocess.run([sys.executable, "-m", "floatdamp.harness.cli", "modes", "--config", "tid",
                          "--mass-ratio", "0.03", "--mooring", "linear", "--json"], capture_output=True,
                         text=True, check=True).stdout
    res = json.loads(out)
    assert res["config"] == "tid"
    T, z = res["periods_s"], res["damping_ratios"]
    assert len(T) == len(z) >= 5 and T == sorted(T)
    assert all(0 <= v < 1 for v in z)
    # fixed-frequency mode: every mode at the same frequency
    res2 = json.loads(subprocess.run([sys.executable, "-m", "floatdamp.harness.cli", "modes", "--config",
                                      "baseline", "--omega", "0.3", "--json"],
                                     capture_output=True, text=True, check=True).stdout)
    assert set(res2["omega_rad_s"]) == {0.3}
