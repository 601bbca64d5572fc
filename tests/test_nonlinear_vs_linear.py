"""Exact kinematics vs the linearisation: free-decay RMS agree to 0.1 %."""
import pytest

from floatdamp.dynamics.model import SemisubModel
from floatdamp.dynamics.protocol import decay_rms
from python_reference.simulate import free_decay


@pytest.mark.parametrize("config", ["baseline", "tmd", "tid"])
@pytest.mark.parametrize("test", ["heave", "pitch"])
def test_rms_differ_below_0p1_percent(config, test):
    model = SemisubModel(config, mass_ratio=0.05)
    lin = decay_rms(free_decay(model, test), test)
    non = decay_rms(free_decay(model, test, nonlinear=True), test)
    assert abs(non / lin - 1) < 1e-3
