"""Every sea state inside the data's range has its answer (issue 19, items 6-8, 10, 18, 20,
21): the frequency grid resolves the lightly damped resonances (the paper model's pitch has
zeta = 1e-6), the sea searches are bounded and report progress, and bad or meaningless input
is refused in one line naming what the user typed."""
import csv
import json
import math

import numpy as np
import pytest
from scipy.integrate import quad

import floatdamp.harness.design.sea_design as sea_design
from floatdamp.dynamics.model import SemisubModel, model_options
from floatdamp.dynamics.spectral import model_poles, response_power, sea_band, sea_response
from floatdamp.hydrodynamics.hydro import shipped_table
from floatdamp.hydrodynamics.waves import jonswap
from floatdamp.platform import OC4
from floatdamp.harness.design.sea_design import SeaObjective, SeaState, optimize_sea
from test_cli import assert_refused, cli


def _adaptive_std(config, hs, tp, gamma, keys, **kw):
    """Reference: scipy's adaptive (Gauss-Kronrod) quadrature of |y(omega)|^2 S(omega) over
    the band, split at the model's damped frequencies and the data's; a piece that ends at a
    pole of half-width sigma is integrated in u with omega = omega_d +- sigma sinh(u), where
    the peak is smooth (the same change of variable as the grid's, a different rule)."""
    table = shipped_table()
    model = SemisubModel(config, linearized=True, hydro=table, **kw)
    lo, hi = band = sea_band(tp, table)
    poles = {float(p.imag): float(-p.real) for p in model_poles(model)
             if lo < p.imag < hi and p.real < 0}
    edges = sorted({lo, hi, *poles, *(float(w) for w in table.omega if lo < w < hi)})

    def density(w, key):
        names, power = response_power(model, np.array([w]), table.excitation([w], OC4))
        return float(power[0, names.index(key)] * jonswap(w, hs, tp, gamma))

    out = {}
    for key in keys:
        total = 0.0
        for a, b in zip(edges, edges[1:]):
            if a in poles or b in poles:
                end, sign = (a, 1.0) if a in poles else (b, -1.0)
                sig = poles[end]
                total += quad(lambda u: density(end + sign * sig * math.sinh(u), key)
                              * sig * math.cosh(u), 0.0, math.asinh((b - a) / sig),
                              limit=400, epsabs=0.0, epsrel=1e-10)[0]
            else:
                total += quad(density, a, b, args=(key,), limit=400, epsabs=0.0,
                              epsrel=1e-10)[0]
        out[key] = math.sqrt(total)
    return band, out


@pytest.mark.parametrize("tp,gamma", [(10.5, 3.3), (11.5, 3.3), (12.0, 1.0), (12.0, 7.0),
                                      (20.0, 3.3), (25.0, 3.3), (40.0, 3.3)])
def test_common_sea_states_converge_to_the_adaptive_integral(tp, gamma):
    """The paper model's baseline (heave zeta 6.6e-4, pitch 1e-6: half-widths of 2.4e-4 and
    2.4e-7 rad/s) in the sea states refused before: the standard deviations equal an
    adaptive quadrature to the grid tolerance, on a few thousand frequencies."""
    res = sea_response("baseline", hs=2.0, tp=tp, gamma=gamma)
    _, ref = _adaptive_std("baseline", 2.0, tp, gamma, ("heave_m", "pitch_deg", "surge_m"))
    for key, v in ref.items():
        assert res["std"][key] == pytest.approx(v, rel=2e-3), key
    assert res["grid_points"] < 5000


def test_the_commands_answer_the_sea_states_of_the_issue(capsys):
    for argv in (["sea", "--config", "baseline", "--hs", "2", "--tp", "12"],
                 ["sea", "--config", "baseline", "--hs", "2", "--tp", "12", "--gamma", "7"],
                 ["sea", "--config", "tid", "--hs", "2", "--tp", "16", "--model", "oc4",
                  "--no-drag"]):
        code, out, err = cli(argv + ["--json"], capsys)
        assert code == 0, err
        std = json.loads(out)["std"]
        assert all(math.isfinite(v) and v > 0 for v in std.values())


def test_the_sea_objective_grid_follows_each_damper():
    """Each damper set gets a grid around its own poles: the objective's standard
    deviations are those of `sea` for the same damper (Tp 12: refused before)."""
    p = {"k": 7.8e3, "c": 7.1e5, "b": 1.56e6, "kd": 9.75e4}
    obj = SeaObjective("tid", 0.05, [SeaState(2.0, 12.0)], options=model_options("paper"))
    got = obj.evaluate(p)[0]
    ref = sea_response("tid", hs=2.0, tp=12.0, mass_ratio=0.05, **p)["std"]
    for key in ("heave_m", "pitch_deg", "stroke_2_m"):
        assert got[key] == pytest.approx(ref[key], rel=2e-3), key
    # a lightly damped damper (c = 10 N s/m) is resolved as well as a damped one
    light = dict(p, c=10.0)
    got = obj.evaluate(light)[0]
    ref = sea_response("tid", hs=2.0, tp=12.0, mass_ratio=0.05, **light)["std"]
    assert got["stroke_2_m"] == pytest.approx(ref["stroke_2_m"], rel=2e-3)


def test_a_sea_search_is_bounded_and_reports_progress(monkeypatch):
    monkeypatch.setattr(sea_design, "PROGRESS_SECONDS", 0.0)
    lines = []
    res = optimize_sea("tid", 0.05, [SeaState(2.0, 10.0)], model="paper", budget=200,
                       progress=lines.append)
    assert res["budget_exhausted"] and res["evaluations"] == 200
    assert math.isfinite(res["objective"]) and res["objective"] < 1.0
    assert len(lines) >= 100 and "of at most 200" in lines[-1]
    assert sea_design.MAX_EVALUATIONS <= 20000  # the default bound of every sea search


def test_optimize_sea_prints_progress_unless_quiet(monkeypatch, capsys):
    monkeypatch.setattr(sea_design, "PROGRESS_SECONDS", 0.0)
    argv = ["optimize", "--config", "tmd", "--objective", "sea", "--mass-ratio", "0.05",
            "--hs", "2", "--tp", "10", "--json"]
    code, out, err = cli(argv, capsys)
    assert code == 0, err
    assert "floatdamp: sea search:" in err
    res = json.loads(out)
    # units in the names, as decay and sea name them
    assert set(res["parameters"]) == {"k_N_per_m", "c_N_s_per_m"}
    assert set(res["bounds"]) == {"k_N_per_m", "c_N_s_per_m"}
    st = res["sea_states"][0]
    assert (st["hs_m"], st["tp_s"]) == (2.0, 10.0) and "hs" not in st and "tp" not in st
    assert "parameters_si" not in res
    code, out, err = cli(argv + ["--quiet"], capsys)
    assert code == 0 and err == ""


def test_tracebacks_of_the_issue_are_one_line_refusals(capsys):
    code, out, err = cli(["sea", "--config", "tid", "--hs", "3", "--tp", "9", "--kd", "1e300"],
                         capsys)
    assert_refused(code, err, "--kd = 1e+300 is not allowed")
    code, out, err = cli(["sea", "--config", "tid", "--hs", "3", "--tp", "9", "--c", "1e300"],
                         capsys)
    assert_refused(code, err, "--c = 1e+300 is not allowed")
    for model in ("paper", "oc4"):  # oc4: an internal drag_tol message before
        code, out, err = cli(["optimize", "--config", "tmd", "--objective", "sea",
                              "--mass-ratio", "0.05", "--hs", "0", "--tp", "12", "--model",
                              model], capsys)
        assert_refused(code, err, "--hs = 0.0 is not allowed: expected > 0 m")


def test_huge_weights_give_the_same_objective_as_unit_weights():
    states = [SeaState(2.0, 10.0)]
    p = {"k": 3e4, "c": 1.4e4}
    unit = SeaObjective("tmd", 0.05, states, options=model_options("paper"))(p)
    huge = SeaObjective("tmd", 0.05, states, {"heave": 1e308, "pitch": 1e308},
                        options=model_options("paper"))(p)
    assert math.isfinite(huge) and huge == pytest.approx(unit, rel=1e-12)


def test_calm_sea_has_zero_motion_in_sea_but_no_design(tmp_path, capsys):
    code, out, err = cli(["sea", "--config", "tmd", "--hs", "0", "--tp", "12", "--model",
                          "oc4", "--json"], capsys)
    assert code == 0, err
    assert all(v == 0.0 for v in json.loads(out)["std"].values())
    out_dir = tmp_path / "front"
    code, out, err = cli(["design", "--config", "tmd", "--mass-ratio", "0.05", "--pareto",
                          "--hs", "0", "--tp", "10", "--out", str(out_dir)], capsys)
    assert_refused(code, err, "--hs = 0.0 is not allowed")
    assert not out_dir.exists()
    code, out, err = cli(["design", "--config", "tmd", "--mass-ratio", "0", "--pareto",
                          "--hs", "2", "--tp", "10", "--out", str(out_dir)], capsys)
    assert_refused(code, err, "--mass-ratio = 0.0 is not allowed: expected (0, 0.5]")
    assert not out_dir.exists()


def test_limits_are_stated_exactly_and_the_printed_limit_is_accepted(capsys):
    code, out, err = cli(["sea", "--config", "baseline", "--hs", "2", "--tp", "1e6"], capsys)
    assert_refused(code, err, "--tp = 1000000.0 is not allowed")
    lo, hi = err.split("expected [")[1].split("] s")[0].split(", ")
    assert 7.0 < float(lo) < 7.2 and 99 < float(hi) < 100
    for tp in (lo, hi):  # the printed bounds themselves are inside
        code, out, err = cli(["sea", "--config", "baseline", "--hs", "2", "--tp", tp], capsys)
        assert code == 0, err
    code, out, err = cli(["sea", "--config", "baseline", "--hs", "15", "--tp", "12"], capsys)
    assert_refused(code, err, "--hs = 15.0 is not allowed: expected at most 14.98 m")
    limit = 9.80665 * 12 ** 2 / (2 * math.pi * 15)  # steepness 1/15
    assert 14.98 <= limit < 14.99
    code, out, err = cli(["sea", "--config", "baseline", "--hs", "14.98", "--tp", "12"], capsys)
    assert code == 0, err


def test_scatter_rows_are_named_by_file_and_line(tmp_path, capsys):
    for row, column in (("1,nan,1", "tp"), ("0,9,1", "hs"), ("0.5,3,1", "tp")):
        path = tmp_path / "scatter.csv"
        path.write_text(f"hs,tp,probability\n2,10,1\n{row}\n")
        code, out, err = cli(["design", "--config", "tmd", "--mass-ratio", "0.05",
                              "--scatter", str(path)], capsys)
        assert_refused(code, err, f"--scatter {path}:3 {column} = ")


def test_design_scatter_writes_its_result_into_out(tmp_path, capsys):
    path = tmp_path / "scatter.csv"
    path.write_text("hs,tp,probability\n2,10,1\n1,12,1\n")
    out_dir = tmp_path / "result"
    code, out, err = cli(["design", "--config", "tmd", "--mass-ratio", "0.05", "--model",
                          "paper", "--scatter", str(path), "--out", str(out_dir), "--json",
                          "--quiet"], capsys)
    assert code == 0, err
    printed = json.loads(out)
    written = json.loads((out_dir / "design_tmd.json").read_text())
    assert written["parameters"] == printed["parameters"]
    assert [s["tp_s"] for s in written["sea_states"]] == [10.0, 12.0]
    assert sorted(p.name for p in out_dir.iterdir()) == ["design_tmd.json"]


def test_pareto_csv_columns_carry_units(tmp_path, capsys):
    code, out, err = cli(["design", "--config", "tmd", "--mass-ratio", "0.05", "--model",
                          "paper", "--pareto", "--hs", "2", "--tp", "10", "--points", "2",
                          "--out", str(tmp_path), "--quiet"], capsys)
    assert code == 0, err
    with open(tmp_path / "pareto_tmd.csv") as f:
        rows = list(csv.DictReader(f))
    assert list(rows[0]) == ["weight_heave", "k_N_per_m", "c_N_s_per_m", "heave_std_m",
                             "pitch_std_deg", "baseline_heave_std_m", "baseline_pitch_std_deg",
                             "heave_change_pct", "pitch_change_pct"]
    assert all(float(r["k_N_per_m"]) > 0 for r in rows)


def test_sea_output_names_dampers_frequency_and_surge_point(capsys):
    code, out, err = cli(["sea", "--config", "tmd", "--hs", "2", "--tp", "10", "--c", "2e4",
                          "--json"], capsys)
    assert code == 0, err
    res = json.loads(out)
    assert res["parameters"] == {"k_N_per_m": 2.8e4, "c_N_s_per_m": 2e4}
    assert res["omega_rad_s"] == pytest.approx(0.363) and res["mass_ratio"] == 0.05
    assert res["points"]["surge_m"] == "CG" and "still-water" in res["points"]["surge_swl_m"]
    # the still-water point is -zG = 9.89 m above the CG: its surge differs by the pitch
    assert res["std"]["surge_swl_m"] != pytest.approx(res["std"]["surge_m"], rel=0.02)
    code, out, err = cli(["sea", "--config", "baseline", "--hs", "2", "--tp", "10",
                          "--radiation", "cummins", "--json"], capsys)
    assert json.loads(out)["omega_rad_s"] is None  # Cummins: no coefficient frequency
    code, out, err = cli(["sea", "--config", "baseline", "--hs", "2", "--tp", "10"], capsys)
    assert "surge_m" in out and "(CG)" in out and "(still-water reference point" in out


def test_omega_is_refused_where_cummins_ignores_it(capsys):
    code, out, err = cli(["decay", "--config", "baseline", "--test", "heave", "--model",
                          "oc4", "--omega", "0.5"], capsys)
    assert_refused(code, err, "--omega = 0.5 is not allowed: expected no --omega with "
                              "Cummins radiation")
    code, out, err = cli(["sea", "--config", "baseline", "--hs", "2", "--tp", "10", "--model",
                          "oc4", "--omega", "0.5"], capsys)
    assert_refused(code, err, "--omega = 0.5 is not allowed")
    # a linear Cummins decay (exact backend): no omega printed, none in the JSON
    argv = ["decay", "--config", "baseline", "--test", "heave", "--radiation", "cummins"]
    code, out, err = cli(argv, capsys)
    assert code == 0, err
    assert "omega" not in out and "Cummins radiation" in out
    code, out, err = cli(argv + ["--json"], capsys)
    assert json.loads(out)["omega_rad_s"] is None


def test_modes_label_missing_drag_and_name_the_pitch_coupled_mode(capsys):
    code, out, err = cli(["modes", "--config", "tid", "--model", "oc4", "--json"], capsys)
    assert code == 0, err
    res = json.loads(out)
    assert res["drag_included"] is False and "drag" in res["note"]
    j = res["mode_names"].index("pitch-damper")
    assert res["mode_shares"][j]["pitch"] >= 0.05
    assert res["mode_shares"][j]["pitch"] == max(s["pitch"] for s in res["mode_shares"])
    code, out, err = cli(["modes", "--config", "tid", "--model", "oc4"], capsys)
    assert "WITHOUT drag damping" in out.splitlines()[0] and "pitch-damper" in out
    code, out, err = cli(["modes", "--config", "tid", "--json"], capsys)  # paper: no drag
    assert json.loads(out)["drag_included"] is None


def test_a_sea_state_the_grid_cannot_resolve_is_refused_by_the_users_flags(monkeypatch,
                                                                         capsys, tmp_path):
    """With no refinement allowed (the finest level = the first) the convergence check
    cannot pass: the refusal names the sea as typed, never an internal setting."""
    import floatdamp.dynamics.spectral as spectral

    monkeypatch.setattr(spectral, "MAX_GRID_LEVEL", 1)
    code, out, err = cli(["sea", "--config", "baseline", "--hs", "2", "--tp", "12"], capsys)
    assert_refused(code, err, "--hs 2 --tp 12 --gamma 3.3 = ")
    assert "grid_tol" not in err
    path = tmp_path / "scatter.csv"
    path.write_text("hs,tp,probability\n2,10,1\n")
    code, out, err = cli(["design", "--config", "tmd", "--mass-ratio", "0.05", "--scatter",
                          str(path)], capsys)
    assert_refused(code, err, f"--scatter {path}:2 = ")
