"""Users' own damper networks from a TOML file (`--network FILE`, `--param NAME=VALUE`):
a file that declares a built-in's elements gives the built-in's numbers, a new network gets
the derivation, the backends and the optimiser, and a network that is not physical is
refused with one line naming what is wrong."""
import json
from pathlib import Path

import pytest

from floatdamp.mechanics.networks import (NetworkFileError, builtin_equivalent,
                                          load_network, parse_network)
from floatdamp.harness.cli import main

ROOT = Path(__file__).resolve().parent.parent
EXAMPLES = ROOT / "examples" / "networks"

# the TMD in other words: other parameter names, elements in the other order and direction,
# bounds of its own
TMD_AGAIN = """
name = "tmd_again"
[[element]]
type = "dashpot"
from = "mass"
to = "top"
parameter = "damping"
[[element]]
type = "spring"
from = "top"
to = "mass"
parameter = "stiffness"
[parameter.stiffness]
unit = "N/m"
default = 29120.0
lower = 1.0
upper = 1.0e7
[parameter.damping]
unit = "N.s/m"
default = 21000.0
lower = 1.0
upper = 1.0e7
"""

# the TID with its intermediate point renamed and its parameters too
TID_AGAIN = """
name = "tid_again"
[[element]]
type = "spring"
from = "link"
to = "mass"
parameter = "k_series"
[[element]]
type = "inerter"
from = "link"
to = "top"
parameter = "inertance"
[[element]]
type = "spring"
from = "top"
to = "mass"
parameter = "k_main"
[[element]]
type = "dashpot"
from = "top"
to = "link"
parameter = "damping"
[parameter.k_main]
default = 2.8e4
lower = 10.0
upper = 1.0e7
[parameter.k_series]
default = 1.0e5
lower = 10.0
upper = 1.0e9
[parameter.inertance]
default = 2.0e5
lower = 10.0
upper = 1.0e9
[parameter.damping]
default = 2.1e4
lower = 10.0
upper = 1.0e7
"""
TID_NAMES = {"k": "k_main", "c": "damping", "b": "inertance", "kd": "k_series"}
TMD_NAMES = {"k": "stiffness", "c": "damping"}


def cli(argv, capsys):
    try:
        code = main(argv)
    except SystemExit as exc:
        code = exc.code
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    d = tmp_path_factory.mktemp("networks")
    (d / "tmd_again.toml").write_text(TMD_AGAIN)
    (d / "tid_again.toml").write_text(TID_AGAIN)
    return d


def _decay(capsys, selector, params, backend="exact", test="heave", build_dir=None):
    argv = ["decay", *selector, "--test", test, "--backend", backend, "--json", "--quiet"]
    if build_dir is not None:
        argv += ["--build-dir", str(build_dir)]
    for n, v in params.items():
        argv += ["--param", f"{n}={v!r}"]
    code, out, err = cli(argv, capsys)
    assert code == 0, err
    return json.loads(out)["rms"]


@pytest.mark.parametrize("backend,which", [
    ("exact", "tmd"), ("core", "tmd"), ("exact", "tid"), ("core", "tid"),
    # the FMUs on the TID, whose massless node covers the TMD's case too
    ("fmu", "tid"), ("native", "tid")])
def test_a_file_that_declares_a_builtin_gives_its_decay(files, capsys, backend, which):
    """The file's equations are derived anew, its FMUs built: the Python FMU carries them,
    the native FMU's C is generated from them."""
    if backend == "native":
        import shutil

        if shutil.which("gcc") is None:
            pytest.skip("gcc not available")
    names, values = ((TMD_NAMES, {"k": 3.1e4, "c": 1.7e4}) if which == "tmd" else
                     (TID_NAMES, {"k": 3.1e4, "c": 1.7e4, "b": 1.2e5, "kd": 4.0e4}))
    path = str(files / f"{which}_again.toml")
    build = files / "build" if backend in ("fmu", "native") else None
    for test in ("heave", "pitch"):
        ref = _decay(capsys, ["--config", which], values, backend, test, build)
        got = _decay(capsys, ["--network", path], {names[k]: v for k, v in values.items()},
                     backend, test, build)
        assert got == pytest.approx(ref, rel=1e-9, abs=0)


@pytest.mark.parametrize("which", ["tmd", "tid"])
def test_a_file_that_declares_a_builtin_gives_its_optimum(files, capsys, which):
    names = TMD_NAMES if which == "tmd" else TID_NAMES
    assert builtin_equivalent(load_network(files / f"{which}_again.toml"))[1] == names
    runs = {}
    for key, sel in (("builtin", ["--config", which]),
                     ("file", ["--network", str(files / f"{which}_again.toml")])):
        code, out, err = cli(["optimize", *sel, "--test", "pitch", "--mass-ratio", "0.03",
                              "--json", "--quiet"], capsys)
        assert code == 0, err
        runs[key] = json.loads(out)
    ref, got = runs["builtin"], runs["file"]
    assert got["rms"] == pytest.approx(ref["rms"], rel=1e-9)
    units = {"k": "N_per_m", "c": "N_s_per_m", "b": "kg", "kd": "N_per_m"}
    for n, mine in names.items():
        assert got["parameters"][f"{mine}_{units[n]}"] == pytest.approx(
            ref["parameters"][f"{n}_{units[n]}"], rel=1e-9)


def test_a_parallel_inerter_tmd_tends_to_the_tmd_and_never_optimises_worse(capsys):
    """b -> 0 leaves the TMD; the TMD is inside its design space, so its optimum is no
    worse than the TMD's (to the search's tolerance)."""
    path = str(EXAMPLES / "tmd_inerter.toml")
    kc = {"k": 3.1e4, "c": 1.7e4}
    ref = _decay(capsys, ["--config", "tmd"], kc)
    assert _decay(capsys, ["--network", path], dict(kc, b=1e-6)) == pytest.approx(ref, rel=1e-9)
    assert abs(_decay(capsys, ["--network", path], dict(kc, b=1e4)) - ref) > 1e-4 * ref
    opt = {}
    for key, sel in (("tmd", ["--config", "tmd"]), ("tmdi", ["--network", path])):
        code, out, err = cli(["optimize", *sel, "--test", "heave", "--mass-ratio", "0.05",
                              "--json", "--quiet"], capsys)
        assert code == 0, err
        opt[key] = json.loads(out)
    assert opt["tmdi"]["rms"] <= opt["tmd"]["rms"] * (1 + 1e-4)
    from floatdamp.platform import OC4

    # its inerter searched up to ten damper masses, as the TID's
    assert opt["tmdi"]["bounds"]["b_kg"][1] == pytest.approx(10 * OC4.damper_mass(0.05))


def test_a_series_inerter_damper_without_its_dashpot_is_an_undamped_tmd(capsys):
    path = str(EXAMPLES / "tid_series.toml")
    for backend in ("exact", "core"):
        ref = _decay(capsys, ["--config", "tmd"], {"k": 3.1e4, "c": 0.0}, backend)
        got = _decay(capsys, ["--network", path], {"k": 3.1e4, "c": 0.0, "b": 2e5}, backend)
        assert got == pytest.approx(ref, rel=1e-9)
    # the inerter is the intermediate point's only inertia: 0 is refused, not singular
    code, _, err = cli(["decay", "--network", path, "--test", "heave", "--param", "b=0"],
                       capsys)
    assert code == 2 and err.startswith("floatdamp: error: --param b = 0.0") and "(0, inf)" in err


def _toml(elements, params=(), name="x", extra=""):
    """A network file: ``elements`` as (type, from, to, parameter), each parameter in
    ``params`` with bounds [1, 10] and default 2."""
    text = f'name = "{name}"\n'
    for kind, a, b, p in elements:
        text += f'[[element]]\ntype = "{kind}"\nfrom = "{a}"\nto = "{b}"\nparameter = "{p}"\n'
    for p in params:
        text += f"[parameter.{p}]\nlower = 1.0\nupper = 10.0\ndefault = 2.0\n"
    return text + extra


K = ("spring", "top", "mass", "k")
BAD = {
    "unknown type": (_toml([("damper", "top", "mass", "c")], ["c"]),
                     "element 1 has unknown type 'damper'"),
    "self loop": (_toml([K, ("dashpot", "mass", "mass", "c")], ["k", "c"]),
                  "element 2 (dashpot) joins node 'mass' to itself"),
    "no stiffness": (_toml([K, ("inerter", "top", "free", "b"), ("dashpot", "free", "top", "c")],
                           ["k", "b", "c"]),
                     "massless node 'free' has no path to a stiffness"),
    "no bounds": (_toml([K], extra="[parameter.k]\ndefault = 2.0\nupper = 10.0\n"),
                  "[parameter.k] has no 'lower' bound"),
    "undeclared parameter": (_toml([K]),
                             "element 1 uses parameter 'k', which has no [parameter.k] table"),
    "no inertance": (_toml([K, ("spring", "mass", "mid", "k2"), ("dashpot", "mid", "top", "c")],
                           ["k", "k2", "c"]),
                     "massless node 'mid' carries no inerter"),
    "wrong unit": (_toml([K], extra="[parameter.k]\nunit = \"kg\"\nlower = 1.0\nupper = 10.0\n"
                                    "default = 2.0\n"),
                   "[parameter.k].unit = 'kg': a spring takes 'N/m'"),
    "typo": (_toml([K]).replace('to = "mass"', 'too = "mass"'),
             "element 1 has unknown key 'too'"),
    "builtin name": (_toml([K], ["k"], name="tmd"), "name 'tmd' is taken by a built-in network"),
    "builtin parameter of another type": (
        _toml([K, ("inerter", "top", "mass", "c")], ["k", "c"]),
        "[parameter.c]: 'c' names a built-in dashpot parameter, here a inerter"),
    "not physical: floating node": (
        _toml([K, ("inerter", "a1", "a2", "b"), ("spring", "a1", "a2", "k2")], ["k", "b", "k2"]),
        "node 'a1' has no path to the column top"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_a_network_that_is_not_physical_is_refused_with_one_line(tmp_path, capsys, case):
    text, why = BAD[case]
    path = tmp_path / "net.toml"
    path.write_text(text)
    code, out, err = cli(["modes", "--network", str(path)], capsys)
    lines = err.strip().splitlines()
    assert code == 2 and out == "" and len(lines) == 1 and "Traceback" not in err, err
    assert lines[0].startswith(f"floatdamp: error: network file {path}: "), lines[0]
    assert why in lines[0], lines[0]


def test_params_are_checked_by_name_and_range(files, capsys):
    path = str(files / "tmd_again.toml")
    for argv, start in ((["--param", "k=3e4"], "--param k = 30000.0"),
                        (["--param", "stiffness=-1"], "--param stiffness = -1.0"),
                        (["--param", "stiffness"], "--param = 'stiffness'"),
                        (["--param", "stiffness=1", "--param", "stiffness=2"],
                         "--param stiffness"),
                        (["--param", "stiffness=abc"], "--param stiffness = 'abc'")):
        code, _, err = cli(["decay", "--network", path, "--test", "heave", *argv], capsys)
        assert code == 2 and err.startswith(f"floatdamp: error: {start}"), err
        assert len(err.strip().splitlines()) == 1
    # --param works with the built-ins too, and meets --k as one value per parameter
    code, _, err = cli(["decay", "--config", "tmd", "--test", "heave", "--k", "3e4",
                        "--param", "k=3e4"], capsys)
    assert code == 2 and "one value per parameter" in err


def test_the_builtin_files_are_the_builtin_networks():
    from floatdamp.mechanics.networks import BUILTIN_DIR, NETWORKS

    for name, net in NETWORKS.items():
        again = parse_network((BUILTIN_DIR / f"{name}.toml").read_text())
        assert again == net and builtin_equivalent(again) == (name, {p: p for p in
                                                                     net.parameters})
    with pytest.raises(NetworkFileError, match="not valid TOML"):
        parse_network("name = ")


def test_a_study_runs_a_network_file_beside_the_tmd_and_tid(tmp_path, capsys):
    import xarray as xr

    out = tmp_path / "study"
    argv = ["study", "--network", str(EXAMPLES / "tid_series.toml"), "--mass-ratios", "0.05",
            "--out", str(out), "--no-verify", "--json", "--quiet"]
    code, res, err = cli(argv, capsys)
    assert code == 0, err
    assert json.loads(res)["cells"] == 6
    from floatdamp.harness.study.run import CONFIGS, read_rows, study_columns

    rows = read_rows(out / "study.csv", study_columns(CONFIGS + ("tid_series",)))
    mine = {r["test"]: r for r in rows if r["config"] == "tid_series"}
    tmd = {r["test"]: r for r in rows if r["config"] == "tmd"}
    assert set(mine) == {"heave", "pitch"}
    for test, r in mine.items():
        # the series TID holds the TMD (c -> 0 and b -> inf lock the branch): never worse
        assert r["rms"] <= tmd[test]["rms"] * (1 + 1e-4)
    with xr.open_dataset(out / "study.nc") as ds:
        assert list(ds.config.values) == ["tmd", "tid", "tid_series"]
        assert float(ds["b"].sel(test="heave", config="tid_series", mass_ratio=0.05)) == \
            pytest.approx(mine["heave"]["b_kg"])
    assert "| heave | tid_series | 0.05 |" in (out / "report.md").read_text()
    code, res, err = cli(argv, capsys)  # resumed: nothing left to run
    assert code == 0 and json.loads(res)["cells"] == 6, err


def test_an_fmu_built_from_an_earlier_version_of_the_file_is_rebuilt(tmp_path, capsys):
    """Same name, other elements: the FMU in the build folder is stale, not reused."""
    path = tmp_path / "net.toml"
    build = tmp_path / "build"
    path.write_text(TMD_AGAIN)
    values = {"stiffness": 3.1e4, "damping": 1.7e4}
    first = _decay(capsys, ["--network", str(path)], values, "fmu", build_dir=build)
    assert first == pytest.approx(_decay(capsys, ["--config", "tmd"],
                                         {"k": 3.1e4, "c": 1.7e4}), rel=1e-9)
    from floatdamp.mechanics import networks

    networks._REGISTERED.pop("tmd_again")  # a new run of the command line
    path.write_text(TMD_AGAIN.replace('from = "mass"\nto = "top"\nparameter = "damping"',
                                      'from = "mass"\nto = "top"\nparameter = "damping"'
                                      ).replace('type = "dashpot"', 'type = "inerter"', 1)
                    .replace('unit = "N.s/m"', 'unit = "kg"'))
    try:
        second = _decay(capsys, ["--network", str(path)], values, "fmu", build_dir=build)
        exact = _decay(capsys, ["--network", str(path)], values)
    finally:
        networks._REGISTERED.pop("tmd_again")  # the other tests' file is the TMD again
    assert second == pytest.approx(exact, rel=1e-6) and abs(second - first) > 1e-3 * first
