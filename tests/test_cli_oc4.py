"""The realistic model from the command line: decay output a user can analyse, and the
study with `--model oc4` (TMD and TID optimised; the report states the model)."""
import csv
import json
import subprocess
import sys

import numpy as np
import pytest


def _run(argv, cwd):
    proc = subprocess.run([sys.executable, "-m", "floatdamp.harness.cli", *argv], cwd=cwd,
                          capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    return proc


def test_decay_json_and_csv(tmp_path):
    """`decay --model oc4 --csv`: the CSV columns, and a period and damping ratio that
    the realistic model gives (drag damps the heave decay by percent, the paper model by
    hundredths of a percent)."""
    path = tmp_path / "decay.csv"
    out = _run(["decay", "--config", "tmd", "--test", "heave", "--model", "oc4", "--csv",
                str(path), "--json", "--quiet"], tmp_path)
    res = json.loads(out.stdout)
    assert res["backend"] == "core" and res["model"] == "oc4"
    with open(path) as fh:
        rows = list(csv.reader(fh))
    assert rows[0] == ["time_s", "surge_m", "heave_m", "pitch_deg", "stroke_2_m",
                       "stroke_3_m", "stroke_4_m"]
    data = np.array(rows[1:], float)
    assert len(data) == 25000 and data[0, 0] == pytest.approx(0.01)
    assert res["rms"] == pytest.approx(np.sqrt(np.mean(data[:, 2] ** 2)), rel=1e-8)
    assert 16.0 < res["period_s"] < 18.5
    assert 0.02 < res["damping_ratio"] < 0.3
    paper = json.loads(_run(["decay", "--config", "baseline", "--test", "heave", "--json"],
                            tmp_path).stdout)
    assert paper["damping_ratio"] < 0.002


@pytest.mark.slow
def test_study_with_the_oc4_model(tmp_path, native_dir):
    out = tmp_path / "oc4"
    # the native FMUs evaluate the nonlinear decays (they equal the core's and the Python
    # FMUs' to 1e-12, tests/test_native_oc4.py), and the optima are not re-run through the
    # Python FMUs (27 s per oc4 decay), so that the study fits in the suite; the session's
    # native FMUs are used as a user's own build folder would be
    _run(["study", "--model", "oc4", "--mass-ratios", "0.05", "--out", str(out),
          "--workers", "2", "--backend", "native", "--build-dir", str(native_dir),
          "--no-verify", "--quiet"], tmp_path)
    with open(out / "study.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert {(r["test"], r["config"]) for r in rows} == {
        (t, c) for t in ("heave", "pitch") for c in ("tmd", "tid")}
    assert {r["model"] for r in rows} == {"oc4"} and {r["backend"] for r in rows} == {"native"}
    for r in rows:
        # dampers help, but the drag-damped platform leaves them far less to remove than
        # the paper model's 50-65 %
        assert 5.0 < float(r["reduction_pct"]) < 45.0, r
        # the design checks come from the optimum's decay in the nonlinear model
        assert 0 < float(r["stroke_rms_m"]) < float(r["stroke_max_m"]), r
        assert float(r["damper_force_max_N"]) > 0, r
    report = (out / "report.md").read_text()
    assert "## Design checks of each optimum" in report
    assert "Platform model: `oc4`" in report and "Morison drag" in report

