"""floatdamp dlc (issue 18 item 5): NTM class B turbulence and a sea state per wind speed,
the loadcase runner per wind speed, Weibull-weighted lifetime DELs, resumable."""
import csv
import json
import subprocess
import sys

import pytest

from floatdamp.errors import FloatdampInputError


from conftest import need_rosco

need_rosco()

DAMPERS = ["--mass-ratio", "0.03", "--tmd-k", "3e4", "--tmd-c", "2e4", "--tid-k", "3e4",
           "--tid-c", "2e4", "--tid-b", "2e5", "--tid-kd", "1e5"]
ARGS = ["--wind-speeds", "8,14", "--seeds", "1", "--duration", "20", "--transient", "10",
        *DAMPERS]


def _cli(*args, timeout=900):
    return subprocess.run([sys.executable, "-m", "floatdamp.harness.cli", *map(str, args)],
                          capture_output=True, text=True, timeout=timeout)


def test_ntm_class_b_turbulence():
    from floatdamp.harness.system.dlc import ntm_turbulence_intensity

    # IEC 61400-1 NTM: sigma_1 = I_ref (0.75 V + 5.6), class B I_ref = 0.14
    assert ntm_turbulence_intensity(10.0) == pytest.approx(0.14 * 13.1 / 10.0)
    assert ntm_turbulence_intensity(4.0) == pytest.approx(0.301)
    assert ntm_turbulence_intensity(24.0) == pytest.approx(0.14 * 23.6 / 24.0)


def test_the_shipped_table_and_its_interpolation():
    from floatdamp.harness.system.dlc import DEFAULT_TABLE, read_table, sea_for
    from floatdamp.harness.system.ssp import tp_range

    assert "WISDEM/WEIS" in DEFAULT_TABLE.read_text()  # the source is named in its header
    table = read_table(DEFAULT_TABLE)
    assert table[0].tolist() == [1.0, 0.84, 8.3] and table[-1].tolist() == [29.0, 3.94, 7.7]
    sea = sea_for(20.0, table)  # halfway between 19 m/s (2.34 m, 6.7 s) and 21 (2.66, 7.1)
    assert sea["hs_m"] == pytest.approx(2.50) and sea["tp_table_s"] == pytest.approx(6.9)
    lo = tp_range()[0]
    assert sea["tp_s"] >= lo and sea["tp_raised"]  # 6.9 s is below the FMU's JONSWAP range
    assert not sea_for(4.0, table)["tp_raised"]  # 8.3 s


def test_wind_speeds_parse_and_bad_ones_are_refused():
    from floatdamp.harness.system.dlc import parse_speeds

    assert parse_speeds("4:24:2") == tuple(float(v) for v in range(4, 25, 2))
    assert parse_speeds("8,14") == (8.0, 14.0)
    for bad in ("4:24:0", "24:4:2", "8,8", "a:b:c"):
        with pytest.raises(FloatdampInputError) as exc:
            parse_speeds(bad)
        assert exc.value.field == "--wind-speeds"


@pytest.fixture(scope="module")
def dlc(tmp_path_factory):
    out = tmp_path_factory.mktemp("dlc") / "d"
    proc = _cli("dlc", *ARGS, "--out", out, "--workers", "2", "--json")
    assert proc.returncode == 0, proc.stderr[-2000:]
    return out, json.loads(proc.stdout)


def test_each_wind_speed_is_a_load_case_of_its_sea_and_turbulence(dlc):
    from floatdamp.harness.system.dlc import DEFAULT_TABLE, folder_name, ntm_turbulence_intensity, read_table
    from floatdamp.harness.system.dlc import sea_for

    out, summary = dlc
    table = read_table(DEFAULT_TABLE)
    for v, ps in zip((8.0, 14.0), summary["wind_speeds"]):
        sub = out / folder_name(v)
        lc = json.loads((sub / "loadcase.json").read_text())["load_case"]
        assert lc["wind"] == v and lc["ti"] == pytest.approx(ntm_turbulence_intensity(v))
        sea = sea_for(v, table)
        assert (lc["hs"], lc["tp"]) == (sea["hs_m"], sea["tp_s"])
        assert sorted(p.name for p in (sub / "cases").glob("*.json")) == sorted(
            f"{c}_seed1.json" for c in ("baseline", "tmd", "tid"))
    # one FMU folder for the whole set
    assert (out / "fmus").is_dir() and not (out / folder_name(8.0) / "fmus").exists()


def test_the_lifetime_del_is_the_weibull_weighted_del_of_the_wind_speeds(dlc):
    from floatdamp.harness.system.fatigue import lifetime_del, weibull_bin_probabilities

    out, summary = dlc
    p = weibull_bin_probabilities([8.0, 14.0], 2.0, 10.0)
    assert [ps["probability"] for ps in summary["wind_speeds"]] == pytest.approx(p.tolist())
    life = summary["lifetime"]
    assert life["tmd"], "no fatigue signal"
    for config in ("baseline", "tmd", "tid"):
        for name, f in life[config].items():
            dels = [ps["fatigue"][config][name]["del"] for ps in summary["wind_speeds"]]
            assert f["del"] == lifetime_del(dels, p, f["wohler_exponent"])
            assert min(dels) <= f["del"] <= max(dels)
    with open(out / "dlc.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert {r["wind_speed_m_per_s"] for r in rows} == {"8.0", "14.0", "lifetime"}
    for name in ("del_vs_wind.png", "pitch_std_vs_wind.png"):
        assert (out / name).stat().st_size > 5000


def test_a_rerun_resumes_case_by_case(dlc):
    from floatdamp.harness.system.dlc import folder_name

    out, _ = dlc
    cases = out / folder_name(14.0) / "cases"
    before = {p: p.stat().st_mtime_ns for p in out.glob("U*/cases/*.json")}
    (cases / "tid_seed1.json").unlink()
    proc = _cli("dlc", *ARGS, "--out", out)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "5 of 6 cases already in" in proc.stderr and "running 1 cases" in proc.stderr
    after = {p: p.stat().st_mtime_ns for p in out.glob("U*/cases/*.json")}
    assert set(after) == set(before)
    assert all(after[p] == before[p] for p in before if p.name != "tid_seed1.json"
               or p.parent != cases)
    other = [a if a != "20" else "30" for a in ARGS]
    proc = _cli("dlc", *other, "--out", out)
    assert proc.returncode == 2 and "other settings" in proc.stderr


@pytest.mark.parametrize("args, flag", [
    (["--wind-speeds", "4:24:0"], "--wind-speeds"),
    (["--wind-speeds", "8", "--weibull-k", "0"], "--weibull-k"),
    (["--wind-speeds", "8", "--scatter", "missing.csv"], "--scatter"),
    (["--wind-speeds", "8", "--rotor", "spinning"], "--rotor"),
])
def test_bad_input_is_refused_by_name_and_leaves_no_folder(tmp_path, args, flag):
    proc = _cli("dlc", "--seeds", "1", "--duration", "30", *DAMPERS, *args,
                "--out", tmp_path / "d", timeout=120)
    assert proc.returncode == 2, proc.stderr
    assert flag in proc.stderr and len(proc.stderr.strip().splitlines()) <= 2
    assert not (tmp_path / "d").exists()
