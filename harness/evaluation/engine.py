"""The time-domain engine in C, in this process: the native Semisub FMU's compiled model.

One engine steps every time-domain decay of the harness: the native FMUs in a build folder
(the ``native`` backend, through fmpy as any FMI host runs them) and the ``core`` backend,
which runs the same binary here, through its run entry
(:data:`~floatdamp.harness.evaluation.fmu_runner.RUN_ENTRY`): one call takes the whole
decay and records the full state ``(q, q', xr)`` after each step. The binary of a network
and hydro dataset is built once (``fmu_src/native``, gcc) and copied from the FMU cache
(:mod:`floatdamp.harness.fmus.fmu_cache`) after that.

Only models the FMU expresses run here: the model options it takes as parameters
(:data:`floatdamp.harness.evaluation.backends.FMU_OPTIONS`) on the OC4 platform, with the
values its variables allow. Anything else is refused with one line naming the option or
value (:func:`check_runnable`, :class:`EngineRefusal`); the closed form of the linear decays
(the ``exact`` backend) takes what the FMU does not. The Python reference the engine is
tested against lives in ``tests/python_reference``.
"""
from __future__ import annotations

import atexit
import shutil
import sys
import tempfile
import threading
from functools import lru_cache
from pathlib import Path

import re

import numpy as np

from floatdamp.errors import FloatdampInputError


def compiler() -> str | None:
    """The C compiler the engine is built with, or None."""
    return shutil.which("gcc")


def check_runnable(options: dict, accepted) -> None:
    """Refuse a model the engine cannot step: no C compiler to build it, or model options
    that are not parameters of its FMU (``accepted``)."""
    if compiler() is None:
        raise FloatdampInputError("backend", "core", "a machine with a C compiler (gcc) to "
                                  "build the engine, or --backend exact (the linear decays' "
                                  "closed form)")
    other = sorted(set(options) - set(accepted))
    if other:
        raise FloatdampInputError(other[0], options[other[0]],
                                  "an option the engine's FMU takes ("
                                  + ", ".join(sorted(accepted)) + ")")


class EngineRefusal(FloatdampInputError):
    """A value the engine's FMU does not allow, with the FMU's own one-line message
    (``NAME = VALUE is not allowed: expected RANGE``)."""

    _MESSAGE = re.compile(r"(\w+) = (\S+) is not allowed: expected (.+)", re.S)

    def __init__(self, message: str):
        text = " ".join(str(message).split())
        m = self._MESSAGE.search(text)
        field, value, allowed = m.groups() if m else ("values", text, "what the FMU allows")
        try:
            value = float(value)
        except ValueError:
            pass
        super().__init__(field, value, f"{allowed} (the range of the engine's FMU, which "
                                       "the core backend steps; the exact backend takes more)")


@lru_cache(maxsize=1)
def _folder() -> Path:
    folder = Path(tempfile.mkdtemp(prefix="floatdamp_engine_"))
    atexit.register(shutil.rmtree, folder, True)
    return folder


_RUNNERS: dict = {}  # (config, build tag, thread) -> the instantiated engine
_BUILD = threading.Lock()


class Engine:
    """The engine for one network and hydro dataset (built on first use; ``tag``: what the
    binary is built from, its key here)."""

    def __init__(self, config: str, hydro, tag: str):
        self.config = config
        self.hydro = hydro
        self.tag = tag  # the native FMU's build tag (backends.expected_tag)

    @property
    def runner(self):
        """This thread's instance (an instance steps one run at a time; threaded Dask
        workers run several decays in one process)."""
        key = (self.config, self.tag, threading.get_ident())
        if key not in _RUNNERS:
            from floatdamp.harness.evaluation.fmu_runner import FMURunner
            from floatdamp.harness.fmus.native import build_native_fmu

            with _BUILD:  # one build of a binary per process
                path = build_native_fmu(self.config, _folder() / self.tag, hydro=self.hydro)
                runner = FMURunner(path, instance_name=f"engine-{path.stem}")
            atexit.register(runner.close)
            _RUNNERS[key] = runner
        return _RUNNERS[key]

    def run(self, parameters: dict, n_steps: int, dt: float, outputs=()):
        """``(outputs (n_steps, len(outputs)), states (n_steps, n_state))`` after each step
        from t = 0 (FMURunError when the FMU refuses the run)."""
        return self.runner.run_with_state(parameters, n_steps, dt, outputs=tuple(outputs))


def full_state(model, states: np.ndarray) -> np.ndarray:
    """The engine's states ``(q, q', xr)`` as the physics core's full state of ``model``:
    the C state always has room for the data's radiation memory, the Python state only when
    the model uses it."""
    if states.shape[1] < model.n_state:
        raise ValueError(f"the engine's state has {states.shape[1]} values, the model "
                         f"{model.n_state}")
    return np.ascontiguousarray(states[:, :model.n_state])
