"""`floatdamp sea --rao FILE`: response amplitude operators at the CG and at the still-water
reference point (issue 19, item 13)."""
import csv
import math

import numpy as np
import pytest

from floatdamp.dynamics.spectral import response_amplitude_operators, sea_response
from floatdamp.hydrodynamics.waves import jonswap
from floatdamp.platform import OC4
from test_cli import assert_refused, cli


def _read(path):
    with open(path) as f:
        rows = list(csv.DictReader(f))
    return {k: np.array([float(r[k]) for r in rows]) for k in rows[0]}


def test_raos_integrate_to_the_sea_standard_deviations(tmp_path, capsys):
    """The RAOs are the response per metre of amplitude: |RAO|^2 S integrated over the sea's
    band gives the variances `sea` reports, surge at the CG and at the still-water point
    alike; long waves carry the platform with the surface (heave RAO -> 1, in phase)."""
    path = tmp_path / "rao.csv"
    code, out, err = cli(["sea", "--config", "tmd", "--hs", "2", "--tp", "12", "--rao",
                          str(path), "--json"], capsys)
    assert code == 0, err
    rao = _read(path)
    assert list(rao)[:2] == ["omega_rad_s", "period_s"]
    assert {"surge_cg_m_per_m", "surge_swl_phase_deg", "heave_swl_m_per_m",
            "pitch_cg_deg_per_m"} <= set(rao)
    import json

    std = json.loads(out)["std"]
    w = rao["omega_rad_s"]
    assert np.all(np.diff(w) > 0) and np.allclose(rao["period_s"], 2 * math.pi / w)
    lo, hi = 0.5 * 2 * math.pi / 12, 2.0
    inside = (w >= lo) & (w <= hi)
    wb = w[inside]
    S = jonswap(wb, 2.0, 12.0)
    for col, key in (("surge_cg_m_per_m", "surge_m"), ("surge_swl_m_per_m", "surge_swl_m"),
                     ("heave_cg_m_per_m", "heave_m"), ("pitch_cg_deg_per_m", "pitch_deg")):
        var = np.trapezoid(rao[col][inside] ** 2 * S, wb)
        assert math.sqrt(var) == pytest.approx(std[key], rel=0.01), col
    assert rao["heave_cg_m_per_m"][0] == pytest.approx(1.0, abs=0.03)
    assert abs(rao["heave_cg_phase_deg"][0]) < 2.0
    # the two points differ in surge only, by the pitch times their height apart (-zG)
    assert np.allclose(rao["heave_swl_m_per_m"], rao["heave_cg_m_per_m"])
    cg = rao["surge_cg_m_per_m"] * np.exp(1j * np.radians(rao["surge_cg_phase_deg"]))
    th = np.radians(rao["pitch_cg_deg_per_m"]) * np.exp(1j * np.radians(
        rao["pitch_cg_phase_deg"]))
    assert np.allclose(rao["surge_swl_m_per_m"], np.abs(cg - OC4.zG * th), rtol=1e-6)


def test_raos_with_drag_are_those_of_the_sea_linearisation():
    """With drag the RAOs belong to one sea (its equivalent damping): a higher sea damps the
    heave resonance more."""
    opts = dict(radiation="cummins", mooring="linear", drag=True)
    peaks = []
    for hs in (1.0, 4.0):
        res = sea_response("baseline", hs=hs, tp=10.0, **opts)
        rao = response_amplitude_operators("baseline", res, **opts)
        near = (rao["omega_rad_s"] > 0.3) & (rao["omega_rad_s"] < 0.45)
        peaks.append(rao["heave_cg_m_per_m"][near].max())
    assert peaks[1] < 0.9 * peaks[0]


def test_a_refused_rao_path_leaves_nothing(tmp_path, capsys):
    bad = tmp_path / "missing" / "rao.csv"
    code, out, err = cli(["sea", "--config", "baseline", "--hs", "2", "--tp", "10", "--rao",
                          str(bad)], capsys)
    assert_refused(code, err, "--rao")
    assert not bad.parent.exists()
    code, out, err = cli(["sea", "--config", "baseline", "--hs", "0.05", "--tp", "1", "--rao",
                          str(tmp_path / "r.csv")], capsys)
    assert_refused(code, err, "--tp")
    assert list(tmp_path.iterdir()) == []
