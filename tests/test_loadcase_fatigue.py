"""Fatigue in floatdamp loadcase (issue 18 item 4): damage-equivalent loads of the structural
signals, reproducible bit for bit and equal to floatdamp.harness.system.fatigue applied to the case CSVs."""
import json
import shutil
import subprocess
import sys

import numpy as np
import pytest


from conftest import need_rosco

need_rosco()


def _lc(**kw):
    from floatdamp.harness.system.loadcase import LoadCase

    args = dict(wind=9.0, ti=0.08, hs=2.0, tp=8.0, duration=30.0, transient=10.0, seeds=2,
                mass_ratio=0.03, tmd={"k": 3e4, "c": 2e4},
                tid={"k": 3e4, "c": 2e4, "b": 2e5, "kd": 1e5})
    args.update(kw)
    return LoadCase(**args)


@pytest.fixture(scope="module")
def two_runs(tmp_path_factory):
    """The same two-seed load case run twice into two folders (the second one's FMUs are a
    copy of the first's, so only the cases are run again)."""
    from floatdamp.harness.system.loadcase import run

    a = tmp_path_factory.mktemp("a") / "lc"
    b = tmp_path_factory.mktemp("b") / "lc"
    first = run(_lc(), a, workers=2, progress=lambda m: None)
    b.mkdir()
    shutil.copytree(a / "fmus", b / "fmus")
    second = run(_lc(), b, workers=2, progress=lambda m: None)
    return (a, first), (b, second)


def test_dels_of_a_two_seed_run_are_reproducible_bit_for_bit(two_runs):
    (a, first), (b, second) = two_runs
    assert first["fatigue"]["tmd"], "no fatigue signal recorded"
    assert first["fatigue"] == second["fatigue"]
    assert first["max_abs"] == second["max_abs"]
    for name in ("tmd_seed1", "tid_seed2"):
        assert (a / "cases" / f"{name}.csv").read_bytes() == \
            (b / "cases" / f"{name}.csv").read_bytes()


def test_the_del_is_harness_fatigue_applied_to_the_case_csv(two_runs):
    from floatdamp.harness.system.cosim import read_csv
    from floatdamp.harness.system.fatigue import damage_equivalent_load, lifetime_del
    from floatdamp.harness.system.loadcase import fatigue_signals, wohler_exponents

    (out, summary), _ = two_runs
    saved = json.loads((out / "loadcase.json").read_text())
    lc = saved["load_case"]
    m_of = wohler_exponents(None)
    for config in ("baseline", "tmd", "tid"):
        series = [read_csv(out / "cases" / f"{config}_seed{s}.csv") for s in (1, 2)]
        names = fatigue_signals(series[0][1])
        assert set(saved["fatigue"][config]) == set(names)
        for name, group in names.items():
            per_seed = []
            for t, cols in series:
                keep = t >= lc["transient"] - 1e-9
                per_seed.append(damage_equivalent_load(cols[name][keep], m_of[group],
                                                       lc["duration"] - lc["transient"]))
            if not name.startswith("fairlead_tension"):  # 0 with linear mooring
                assert per_seed[0] != per_seed[1]  # two seeds, two records
            want = lifetime_del(per_seed, np.ones(2), m_of[group])
            got = saved["fatigue"][config][name]
            assert got["del"] == want and got["wohler_exponent"] == m_of[group]
            peak = max(float(np.max(np.abs(c[name][t >= lc["transient"] - 1e-9])))
                       for t, c in series)
            assert saved["max_abs"][config][name] == peak
        for name, f in saved["fatigue"][config].items():
            base = saved["fatigue"]["baseline"].get(name)
            if base and base["del"] > 0:
                assert f["del_reduction_pct"] == pytest.approx(
                    100 * (1 - f["del"] / base["del"]), rel=1e-12)
    # strokes and damper forces of the damper configurations are among the extremes, the
    # tower-base moment (thrust x about 100 m) of every configuration
    assert {"stroke_2", "damper_force_2"} <= set(saved["max_abs"]["tmd"])
    if "tower_base_moment" in saved["fatigue"]["baseline"]:
        assert saved["max_abs"]["baseline"]["tower_base_moment"] > 1e7
        assert saved["fatigue"]["tmd"]["tower_base_moment"]["del_reduction_pct"] is not None
    # the damper force's DEL is below its largest range: 1 Hz cycles of a ~10 s load
    f = saved["fatigue"]["tmd"]["damper_force_2"]["del"]
    assert 0 < f < 2 * saved["max_abs"]["tmd"]["damper_force_2"]


def test_the_wohler_exponent_is_overridable(two_runs):
    from floatdamp.harness.system.cosim import read_csv
    from floatdamp.harness.system.fatigue import damage_equivalent_load
    from floatdamp.harness.system.loadcase import case_loads

    (out, _), _ = two_runs
    lc = _lc().checked()
    t, cols = read_csv(out / "cases" / "tmd_seed1.csv")
    keep = t >= 10.0 - 1e-9
    for m in (3.0, 5.0):
        got = case_loads(lc, out / "cases" / "tmd_seed1.csv", {"damper": m})
        assert got["del"]["damper_force_3"]["del"] == damage_equivalent_load(
            cols["damper_force_3"][keep], m, 20.0)
    assert case_loads(lc, out / "cases" / "tmd_seed1.csv", {"damper": 3.0})["del"][
        "damper_force_3"]["del"] != case_loads(lc, out / "cases" / "tmd_seed1.csv")["del"][
        "damper_force_3"]["del"]


@pytest.mark.parametrize("value, shown", [("tower=0", "(0, 20]"), ("mast=4", "tower, lines"),
                                          ("tower", "GROUP=M")])
def test_a_bad_wohler_exponent_is_refused_by_name(tmp_path, value, shown):
    proc = subprocess.run([sys.executable, "-m", "floatdamp.harness.cli", "loadcase", "--wind", "9",
                           "--duration", "40", "--seeds", "1", "--hs", "2", "--tp", "8",
                           "--wohler", value, "--out", str(tmp_path / "lc")],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2, proc.stderr
    assert "--wohler = " in proc.stderr and shown in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "lc").exists()
