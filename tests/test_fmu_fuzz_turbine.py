"""The random-session fuzz of tests/test_fmu_fuzz.py on the turbine FMUs, Rotor5MW and
Wind (a module of its own, so that a parallel run can place it beside the others)."""
import pytest

from test_fmu_fuzz import _assert_clean, _run_batches

TURBINE_SESSIONS = 1000  # per turbine FMU


@pytest.fixture(scope="module")
def turbine_fmus(tmp_path_factory):
    from floatdamp.harness.fmus.turbine_build import build_rotor_fmu, build_wind_fmu

    out = tmp_path_factory.mktemp("turbine_fmus")
    return [build_rotor_fmu(out), build_wind_fmu(out)]


def test_turbine_fmus_survive_random_sessions(turbine_fmus):
    # Rotor5MW (ROSCO in a private library copy per instance) and Wind, alternately
    _assert_clean(_run_batches(turbine_fmus, 2 * TURBINE_SESSIONS, timeout=400),
                  2 * TURBINE_SESSIONS)
