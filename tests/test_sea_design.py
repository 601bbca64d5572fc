"""Dampers tuned for the sea: the objective's meaning, the stroke constraint, scatter
diagrams and the Pareto front."""
import json
import subprocess
import sys

import pytest

from floatdamp.harness.design.sea_design import SeaObjective, SeaState, optimize_sea, read_scatter
from floatdamp.dynamics.model import model_options
from floatdamp.errors import FloatdampInputError

SEA = SeaState(3.0, 9.0)


@pytest.fixture(scope="module")
def free_optimum():
    return optimize_sea("tmd", 0.05, [SEA], model="oc4")


def test_the_objective_is_one_for_no_effect_and_the_optimum_beats_the_baseline(free_optimum):
    obj = SeaObjective("tmd", 0.05, [SEA], options=model_options("oc4"))
    # a damper that does not move (stiff, locked) leaves the platform as it is, up to its mass
    locked = obj({"k": 1e7, "c": 1e7})
    assert locked == pytest.approx(1.0, abs=0.02)
    res = free_optimum
    assert res["objective"] < locked
    st, base = res["sea_states"][0]["std"], res["sea_states"][0]["baseline_std"]
    assert st["pitch_deg"] < base["pitch_deg"]
    assert res["objective"] == pytest.approx(
        0.5 * (st["heave_m"] / base["heave_m"] + st["pitch_deg"] / base["pitch_deg"]), rel=1e-9)


def test_an_optimum_with_max_stroke_never_exceeds_it(free_optimum):
    free_max = max(v for k, v in free_optimum["sea_states"][0]["std"].items()
                   if k.endswith("_max_m"))
    limit = 0.5 * free_max  # the free optimum breaks it
    res = optimize_sea("tmd", 0.05, [SEA], model="oc4", max_stroke=limit)
    strokes = [v for k, v in res["sea_states"][0]["std"].items() if k.endswith("_max_m")]
    assert max(strokes) <= limit
    assert res["objective"] >= free_optimum["objective"]  # the constraint costs something


def test_a_scatter_diagram_weights_its_sea_states(tmp_path):
    path = tmp_path / "scatter.csv"
    path.write_text("hs,tp,probability\n2.0,8.0,3\n4.0,11.0,1\n")
    states = read_scatter(path)
    assert [s.probability for s in states] == [0.75, 0.25]
    obj = SeaObjective("tmd", 0.05, states, options=model_options("oc4"))
    p = {"k": 4e4, "c": 2e4}
    stds = obj.evaluate(p)
    one = [SeaObjective("tmd", 0.05, [SeaState(s.hs, s.tp)], options=model_options("oc4"))(p)
           for s in states]
    assert obj.value(stds) == pytest.approx(0.75 * one[0] + 0.25 * one[1], rel=1e-9)
    bad = tmp_path / "bad.csv"
    bad.write_text("hs,period\n1,2\n")
    with pytest.raises(FloatdampInputError, match="hs, tp, probability"):
        read_scatter(bad)


def test_pareto_front_trades_heave_for_pitch(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "floatdamp.harness.cli", "design", "--config", "tmd",
                           "--mass-ratio", "0.05", "--model", "oc4", "--pareto", "--hs", "3",
                           "--tp", "9", "--points", "3", "--out", str(tmp_path), "--json"],
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-2000:]
    front = json.loads(proc.stdout)["front"]
    heave = [r["heave_std_m"] for r in front]
    pitch = [r["pitch_std_deg"] for r in front]
    # more weight on heave: heave std does not rise, pitch std does not fall
    assert all(b <= a * (1 + 1e-6) for a, b in zip(heave, heave[1:]))
    assert all(b >= a * (1 - 1e-6) for a, b in zip(pitch, pitch[1:]))
    assert heave[-1] < heave[0] and pitch[0] < pitch[-1]
    assert (tmp_path / "pareto_tmd.csv").exists() and (tmp_path / "pareto_tmd.png").exists()
    # every row's reductions against the one baseline: `sea --config baseline`
    from floatdamp.dynamics.spectral import sea_response

    base = sea_response("baseline", hs=3.0, tp=9.0, **model_options("oc4"))["std"]
    for r in front:
        assert r["baseline_heave_std_m"] == pytest.approx(base["heave_m"], rel=1e-9)
        assert r["baseline_pitch_std_deg"] == pytest.approx(base["pitch_deg"], rel=1e-9)
        assert r["pitch_change_pct"] == pytest.approx(
            100 * (r["pitch_std_deg"] / base["pitch_deg"] - 1), rel=1e-9)


def test_pareto_figure_shows_the_baseline_and_does_not_exaggerate_a_tiny_span():
    """A front 0.004 deg long in pitch (the issue's): drawn against the baseline, the baseline
    point inside the axes, each axis at least PARETO_MIN_SPAN of the baseline wide."""
    from floatdamp.harness.design.sea_design import PARETO_MIN_SPAN, pareto_figure

    hb, pb = 0.4089, 0.4562
    rows = []
    for i, w in enumerate((0.0, 0.5, 1.0)):
        h, p = hb * (0.92 - 0.001 * i), pb * 0.983 + 0.002 * i  # pitch span 0.004 deg
        rows.append({"weight_heave": w, "heave_std_m": h, "pitch_std_deg": p,
                     "baseline_heave_std_m": hb, "baseline_pitch_std_deg": pb,
                     "heave_change_pct": 100 * (h / hb - 1), "pitch_change_pct": 100 * (p / pb - 1)})
    fig = pareto_figure(rows, "TID, μ = 0.05")
    ax = fig.axes[0]
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    assert x0 < 0 < x1 and y0 < 0 < y1  # the baseline (0 % change) inside both axes
    assert y1 - y0 >= 100 * PARETO_MIN_SPAN and x1 - x0 >= 100 * PARETO_MIN_SPAN  # % of it
    assert PARETO_MIN_SPAN >= 0.02
    # the baseline drawn as a point at the origin, labelled with its values
    base = [ln for ln in ax.get_lines() if "baseline" in ln.get_label()]
    assert len(base) == 1 and list(base[0].get_xdata()) == [0.0] == list(base[0].get_ydata())
    assert "0.4089 m" in base[0].get_label() and "0.4562 deg" in base[0].get_label()
    # the weight explained, units on the axes, Greek letters
    text = " ".join(t.get_text() for t in fig.texts)
    assert "(1 − w)" in text and "w = 1 heave only" in text
    assert "(%)" in ax.get_xlabel() and "(%)" in ax.get_ylabel() and "σ" in ax.get_ylabel()
    every = fig.axes + ax.child_axes  # the absolute scales are secondary axes of ax
    labels = [a.get_ylabel() for a in every] + [a.get_xlabel() for a in every]
    assert any("(deg)" in s for s in labels) and any("(m)" in s for s in labels)
    assert any("heave weight w" in s for s in labels)
    assert "μ" in ax.get_title() and "mu" not in ax.get_title()


def test_the_tid_sea_optimum_is_never_worse_than_the_tmds():
    # the TID holds the TMD (kd rigid, b at its floor): its optimum in the same sea is at
    # least as good (it was 0.2 % worse when the search started from the decay-tuned point)
    state = [SeaState(3.0, 9.0)]
    tmd = optimize_sea("tmd", 0.05, state, model="oc4")
    tid = optimize_sea("tid", 0.05, state, model="oc4")
    assert tid["objective"] <= tmd["objective"] * (1 + 1e-9)
    assert tid["evaluations"] > tmd["evaluations"]
