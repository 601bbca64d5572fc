"""The sea optimum's baseline is `floatdamp sea --config baseline` (issue 18): the same
computation, never re-linearised at the damped optimum; every reduction is against it. And
the sea searches' coarse grids give the optimum of the converged grid."""
import json
import math

import pytest

from floatdamp.dynamics.model import model_options
from floatdamp.dynamics.spectral import sea_response
from floatdamp.harness.design.sea_design import SeaObjective, SeaState, optimize_sea
from test_cli import cli

#: The sea state of the issue (oc4: drag linearised, Cummins radiation, catenary MoorDyn).
HS, TP = 6.0, 12.0


@pytest.fixture(scope="module")
def oc4_tmd_optimum():
    return optimize_sea("tmd", 0.05, [SeaState(HS, TP)], model="oc4")


def test_the_optimum_reduces_against_the_baseline_of_the_sea_command(oc4_tmd_optimum):
    res = oc4_tmd_optimum
    assert res["drag_relinearisations"] >= 1  # the damped drag differs from the baseline's
    base = sea_response("baseline", hs=HS, tp=TP, **model_options("oc4"))["std"]
    got = res["sea_states"][0]["baseline_std"]
    for key, v in base.items():
        assert got[key] == pytest.approx(v, rel=1e-9), key
    st = res["sea_states"][0]["std"]
    assert res["objective"] == pytest.approx(
        0.5 * (st["heave_m"] / base["heave_m"] + st["pitch_deg"] / base["pitch_deg"]),
        rel=1e-12)
    # the optimum's own motion is that of `sea` for its values (its drag at its response)
    own = sea_response("tmd", hs=HS, tp=TP, mass_ratio=0.05, **res["parameters"],
                       **model_options("oc4"))["std"]
    for key in ("heave_m", "pitch_deg", "stroke_2_m"):
        assert st[key] == pytest.approx(own[key], rel=2e-3), key


def test_the_baseline_does_not_depend_on_where_the_drag_was_linearised():
    obj = SeaObjective("tmd", 0.05, [SeaState(HS, TP)], options=model_options("oc4"))
    first = dict(obj.baseline[0])
    obj.linearise_at({"k": 1.1e5, "c": 8e3})  # the drag of a damped platform
    assert obj.baseline[0] == first
    assert obj.cases[0].B_eq.tolist() != obj.baseline_results[0]["equivalent_damping"]


def test_optimize_json_baseline_equals_sea_baseline_json(capsys):
    code, out, err = cli(["sea", "--config", "baseline", "--model", "oc4", "--hs", str(HS),
                          "--tp", str(TP), "--json"], capsys)
    assert code == 0, err
    sea = json.loads(out)["std"]
    code, out, err = cli(["optimize", "--config", "tmd", "--mass-ratio", "0.05", "--objective",
                          "sea", "--model", "oc4", "--hs", str(HS), "--tp", str(TP), "--json",
                          "--quiet"], capsys)
    assert code == 0, err
    res = json.loads(out)
    st = res["sea_states"][0]
    for key, v in sea.items():
        assert st["baseline_std"][key] == pytest.approx(v, rel=1e-9), key
    assert res["objective"] == pytest.approx(
        0.5 * (st["std"]["heave_m"] / sea["heave_m"] + st["std"]["pitch_deg"]
               / sea["pitch_deg"]), rel=1e-12)


@pytest.mark.parametrize("model", ["paper", "oc4"])
def test_the_coarse_search_finds_the_converged_optimum(model):
    """The search runs on coarser grids than the converged one (sea_design.GRID_LEVELS); its
    optimum, evaluated on the converged grid, is no worse than a search there would find:
    a few polls around it on the converged grid do not improve it by 1e-4."""
    res = optimize_sea("tmd", 0.05, [SeaState(2.0, 10.0)], model=model)
    levels = res["grid_levels"]
    assert all(s < v for s, v in zip(levels["search"], levels["verified"]))
    obj = SeaObjective("tmd", 0.05, [SeaState(2.0, 10.0)], options=model_options(model))
    obj.linearise_at(res["parameters"], level="converged")
    f0 = obj(res["parameters"])
    assert f0 == pytest.approx(res["objective"], rel=1e-12)
    for name in ("k", "c"):
        for factor in (0.98, 1.02):
            p = dict(res["parameters"], **{name: res["parameters"][name] * factor})
            assert obj(p) >= f0 * (1 - 1e-4), (name, factor)
    assert math.isfinite(f0) and f0 < 1
