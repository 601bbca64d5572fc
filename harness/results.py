"""The result format every user-facing output shares (the study and its report, the CLI's
JSON, the sea design, the load cases): tests, user-facing RMS units, parameter keys with
their units, model labels."""
from __future__ import annotations

import math
from collections.abc import Mapping

from floatdamp.dynamics.model import MODELS, TUNABLES
from floatdamp.mechanics.networks import NETWORKS, unit_of

TESTS = ("heave", "pitch")
#: Unit of the user-facing RMS per test.
RMS_UNIT = {"heave": "m", "pitch": "deg"}


def rms_units(test: str, value: float) -> float:
    """User-facing RMS from SI: m for heave, degrees for pitch."""
    return math.degrees(value) if test == "pitch" else value


class _ParameterKeys(Mapping):
    """``PARAMETER_KEYS[name]``: a damper parameter's key in results, its name and SI unit
    (``k_N_per_m``, ``c_N_s_per_m``, ``b_kg``; a network file's parameters alike). Iterates
    over the built-in parameters."""

    def __getitem__(self, name):
        return f"{name}_" + unit_of(name).replace(" ", "_").replace("/", "_per_")

    def __iter__(self):
        return iter(dict.fromkeys(p for net in NETWORKS.values() for p in net.parameters))

    def __len__(self):
        return sum(1 for _ in self)


PARAMETER_KEYS = _ParameterKeys()


def parameters_of(row: dict) -> dict:
    """The damper parameters (FMU names, SI) of a study row."""
    return {n: row[PARAMETER_KEYS[n]] for n in TUNABLES[row["config"]]}


def model_label(options: dict | None) -> str:
    """A short text of the model options for study.csv (``paper``, ``oc4`` or the
    options themselves)."""
    options = dict(options or {})
    for name, preset in MODELS.items():
        if options == preset or (not options and name == "paper"):
            return name
    return ";".join(f"{k}={v}" for k, v in sorted(options.items()))
