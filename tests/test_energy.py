"""Energy: the undamped nonlinear TMD and TID conserve energy; with damping it never rises."""
import numpy as np
import pytest

from floatdamp.dynamics.model import SemisubModel
from floatdamp.dynamics.protocol import decay_initial_offsets
from python_reference.simulate import simulate

DT = 0.05  # sampling of the energy; the integrator sub-steps to its own tolerance


def _energies(model, test, duration=250.0):
    y0 = model.initial_state(**decay_initial_offsets(test))
    traj = simulate(model, y0, int(round(duration / DT)), DT, nonlinear=True)
    return model.energy(y0), np.array([model.energy(y) for y in traj.y]), traj


@pytest.mark.parametrize("config, params", [
    ("tmd", dict(k=2.8e4)),
    ("tid", dict(k=2.8e4, b=2e5, kd=1e5)),
    # dampers replacing ballast: the platform body's own CG sits off the system CG
    ("tmd", dict(k=2.8e4, ballast_compensation=True)),
])
def test_undamped_models_conserve_energy(config, params):
    model = SemisubModel(config, mass_ratio=0.05, c=0.0, radiation_damping=False, **params)
    # a combined start so that the pitch nonlinearity and all couplings are exercised
    y0 = model.initial_state(z1_0=1.0, theta1_0=np.radians(5.0))
    traj = simulate(model, y0, int(250 / DT), DT, nonlinear=True)
    E0 = model.energy(y0)
    E = np.array([model.energy(y) for y in traj.y])
    assert np.max(np.abs(E / E0 - 1)) < 1e-6
    # the dampers did exchange energy with the platform
    assert np.max(np.abs(traj.y[:, 3])) > 1e-2


@pytest.mark.parametrize("config", ["tmd", "tid"])
@pytest.mark.parametrize("test", ["heave", "pitch"])
def test_damped_energy_never_increases(config, test):
    model = SemisubModel(config, mass_ratio=0.05)
    E0, E, _ = _energies(model, test, duration=100.0)
    E = np.concatenate([[E0], E])
    assert np.all(np.diff(E) <= 1e-9 * E0)
    assert E[-1] < 0.95 * E0  # and it does dissipate
