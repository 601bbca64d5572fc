"""The harness: everything around the physics core and its FMUs, in the order data flows.

* :mod:`.fmus`: building the Python and native FMUs (and ROSCO's controller for them);
* :mod:`.evaluation`: the free-decay objective behind one backend protocol (closed form,
  physics core, Python or native FMUs through fmpy);
* :mod:`.design`: pattern search, the optimiser, calibration, the sea-state design;
* :mod:`.study`: the mass-ratio study (run, results folder, report and figures);
* :mod:`.system`: the floating turbine as an SSP system, its co-simulation, load cases,
  design load sets and fatigue;
* :mod:`.cli`: the ``floatdamp`` command, one module per command.

Each part imports only the parts above it in this list (and the shared :mod:`.files`,
:mod:`.procs` and :mod:`.results`); the physics core (``floatdamp`` outside this package) never imports the
harness (tests/test_layers.py checks both). Installed as
``floatdamp.harness`` from the top-level ``harness/`` folder (pyproject.toml).
"""
from pathlib import Path

#: The harness's shipped data (published tables, the wind-wave table, C shims).
DATA = Path(__file__).resolve().parent / "data"
