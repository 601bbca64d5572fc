"""Calibration of the coefficient frequency against published (or synthetic) tables."""
import csv

import numpy as np
import pytest

from floatdamp.harness.evaluation.backends import ExactBackend
from floatdamp.harness.design.calibrate import calibrate, consistency, read_table
from floatdamp.harness.design.optimize import optimize_cell


def test_synthetic_targets_recover_their_frequency(tmp_path):
    """Targets made by our own model at a known frequency are reproduced there."""
    omega_true = 0.8
    backend = ExactBackend()
    path = tmp_path / "target.csv"
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["test", "config", "mass_ratio", "rms", "unit", "reduction_pct"])
        for mu in (0.03, 0.07):
            opt = optimize_cell("tmd", "heave", mu, omega_true, backend)
            w.writerow(["heave", "tmd", mu, opt.rms, "m", opt.reduction_pct])
    res = calibrate("heave", path, grid=np.linspace(0.5, 1.2, 15), tol=1e-3)
    assert res["omega_rad_s"] == pytest.approx(omega_true, abs=2e-3)
    assert res["rms_residual_pp"] < 0.05
    lo, hi = res["sharpness"]["within_1pp_rad_s"]
    assert lo < omega_true < hi


def test_published_tables_checked_for_consistency():
    heave = consistency(read_table("heave"))
    # the heave TID % column does not follow from its RMS column and the baseline
    assert any("TID mu = 0.07" in s and "-1.35 pp" in s for s in heave)
    # a 1 m release cannot have an RMS of 1.008 m
    assert any("exceeds 1 m" in s for s in heave)
    pitch = consistency(read_table("pitch"))
    assert pitch == ["pitch: the RMS and % columns agree within 0.1 pp"]
