"""Bad input: one clear error naming the field and the allowed range."""
import math
import subprocess
import sys

import pytest

from floatdamp.errors import FloatdampInputError
from floatdamp.hydrodynamics.hydro import shipped_table
from floatdamp.dynamics.model import SemisubModel


@pytest.mark.parametrize("kwargs, field, allowed", [
    (dict(config="tmd", mass_ratio=-0.01), "mass_ratio", "[0, 0.5]"),
    (dict(config="tmd", mass_ratio=0.7), "mass_ratio", "[0, 0.5]"),
    (dict(config="tmd", k=math.nan), "k (tmd)", "not NaN"),
    (dict(config="tid", c=-1.0), "c (tid)", "[0, inf)"),
    (dict(config="tid", b=0.0), "b (tid)", "(0, inf)"),
    (dict(config="tmd", k=math.inf), "k (tmd)", "[0, inf)"),
    (dict(config="spar"), "config", "baseline, tmd, tid"),
    (dict(config="baseline", omega=9.0), "omega", ""),
    (dict(config="baseline", omega=-0.1), "omega", ""),
])
def test_model_rejects_with_field_and_range(kwargs, field, allowed):
    with pytest.raises(FloatdampInputError) as err:
        SemisubModel(**kwargs)
    msg = str(err.value)
    assert msg.startswith(field + " = ")
    assert allowed in msg


def test_frequency_error_states_the_data_range():
    lo, hi = shipped_table().frequency_range
    with pytest.raises(FloatdampInputError) as err:
        SemisubModel("baseline", omega=hi * 2)
    assert f"[{lo:g}, {hi:g}]" in str(err.value)


@pytest.mark.parametrize("argv", [
    ["modes", "--config", "tmd", "--mass-ratio", "-1"],
    ["modes", "--config", "unknown"],
    ["modes", "--config", "baseline", "--omega", "50"],
    ["modes", "--config", "tmd", "--k", "nan"],
])
def test_cli_exits_2_with_one_line(argv):
    proc = subprocess.run([sys.executable, "-m", "floatdamp.harness.cli", *argv], capture_output=True,
                          text=True)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("floatdamp: error:"), proc.stderr
    assert "Traceback" not in proc.stderr
