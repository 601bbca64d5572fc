"""--controller, --peak-shaving/--no-peak-shaving and --rotor reach SystemSpec from system,
loadcase and dlc (issue 18 wave 2 interface)."""
import subprocess
import sys

import pytest


def _parser():
    from floatdamp.harness.cli import build_parser

    return build_parser()


FLAGS = ["--controller", "land", "--no-peak-shaving", "--rotor", "idling"]


def test_system_flags_reach_the_spec():
    from floatdamp.harness.cli.system import spec_from_args

    args = _parser().parse_args(["system", "--config", "tmd", *FLAGS])
    spec = spec_from_args(args)
    assert (spec.controller, spec.peak_shaving, spec.rotor) == ("land", False, "idling")
    default = spec_from_args(_parser().parse_args(["system", "--config", "tmd"]))
    assert default.peak_shaving is True and default.rotor == "operating"


@pytest.mark.parametrize("command, extra", [
    ("loadcase", ["--wind", "9"]),
    ("dlc", ["--wind-speeds", "4:8:2"]),
])
def test_loadcase_and_dlc_flags_reach_every_case(command, extra):
    from floatdamp.harness.cli.cases import case_options
    from floatdamp.harness.system.loadcase import LoadCase

    args = _parser().parse_args([command, *extra, "--duration", "60", "--seeds", "1",
                                 "--out", "x", *FLAGS, "--mooring", "catenary"])
    opts = case_options(args)
    lc = LoadCase(wind=9.0, ti=0.0, hs=0.0, tp=None, duration=60.0, seeds=1, **opts)
    for config in ("baseline", "tmd", "tid"):
        spec = lc.spec(config, 1).checked()
        assert (spec.controller, spec.peak_shaving, spec.rotor, spec.mooring) == (
            "land", False, "idling", "catenary")
    assert lc.start == "equilibrium"  # the load cases' default start


def test_a_bad_rotor_state_is_one_line_and_status_2(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "floatdamp.harness.cli", "loadcase", "--wind", "9",
                           "--duration", "60", "--seeds", "1", "--rotor", "spinning",
                           "--out", str(tmp_path / "lc")], capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 2
    assert "--rotor" in proc.stderr and "operating" in proc.stderr
    assert not (tmp_path / "lc").exists()
