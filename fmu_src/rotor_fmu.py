"""pythonfmu source of the Rotor5MW FMU (FMI 2.0 co-simulation): NREL 5 MW rotor + ROSCO.

``floatdamp.harness.fmus.turbine_build.build_rotor_fmu`` writes the script from this file with a unique module
name and a private, uniquely named copy of the aero core (``CORE_PACKAGE`` line replaced), and
bundles ROSCO's ``libdiscon.so`` (with the runtime libraries it links against), ``DISCON.IN``
and ``Cp_Ct_Cq.NREL5MW.txt`` under ``resources/rosco/``. Physics: ``floatdamp.aero.rotor``.
The bundled DISCON.IN is ROSCO's shipped file; the parameters ``pitch_loop_frequency``,
``pitch_loop_damping``, ``floating_feedback_gain``, ``floating_filter_frequency`` and
``peak_shaving`` turn it into the one run (``floatdamp.aero.tuning.controller_discon``), so
one FMU serves every controller; ``rotor_state`` parks or idles the rotor.

ROSCO's standard output is captured by the core and logged through the FMI logger, so the
host's standard output stays clean: its banner (and its notes on the shipped DISCON.IN's empty
notch-filter arrays) as an informational message, its other warnings at status warning.
numpy's floating-point warnings go to the FMI logger too. A communication step longer than
``rotor.MAX_STEP`` is refused at once.

Error handling as in ``semisub_fmu.py``: pythonfmu turns any Python exception into
``fmi2Fatal``, so no method lets one escape. Bad values are refused in the setter (the old
value is kept) and logged at ``fmi2Error`` naming the variable and its range; initialisation
then fails and ``doStep`` returns ``fmi2Discard`` with a logged error.
"""
import importlib
from pathlib import Path
from xml.etree.ElementTree import Element, SubElement

from pythonfmu import (DefaultExperiment, Fmi2Causality, Fmi2Initial, Fmi2Slave,
                       Fmi2Variability, Integer, Real)
from pythonfmu.enums import Fmi2Status

CORE_PACKAGE = "floatdamp"  # turbine_build: replaced by the FMU's private core copy

rotor = importlib.import_module(CORE_PACKAGE + ".aero.rotor")
fp_warnings_logged = importlib.import_module(CORE_PACKAGE + ".aero").fp_warnings_logged
core_version = importlib.import_module(CORE_PACKAGE).__version__

_CAUSALITY = {"parameter": Fmi2Causality.parameter, "input": Fmi2Causality.input,
              "output": Fmi2Causality.output}
_VARIABILITY = {"fixed": Fmi2Variability.fixed, "continuous": Fmi2Variability.continuous,
                "discrete": Fmi2Variability.discrete}


class _UnitReal(Real):
    """A Real with a unit attribute (pythonfmu writes none)."""

    def __init__(self, name, unit="", **kwargs):
        super().__init__(name, **kwargs)
        self.unit = unit

    def to_xml(self):
        node = super().to_xml()
        if self.unit:
            node.find("Real").set("unit", self.unit)
        return node


def _safe(msg):
    # the message is used as a printf format string by the FMI logger callback
    return str(msg).replace("%", "%%")


def _rosco_files(resources):
    """The bundled ROSCO files, or the installed wheel's when run from a source checkout."""
    if resources:
        folder = Path(str(resources).replace("file://", "", 1)) / "rosco"
        if folder.is_dir():
            return rotor.bundled_rosco_files(folder)
    return None


class Rotor5MW(Fmi2Slave):
    """NREL 5 MW quasi-steady rotor, rigid drivetrain and ROSCO (Bladed DISCON interface)."""

    author = "floatdamp developers"
    license = "Apache-2.0"
    version = core_version
    # one hour (a design load case) at ROSCO's sample time
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=3600.0, step_size=0.0125)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.description = ("NREL 5 MW quasi-steady rotor (ROSCO Cp/Ct/Cq), rigid drivetrain, "
                            "ROSCO 2.10.6 controller; floatdamp " + core_version)
        self._files_error = None
        try:
            files = _rosco_files(self.resources)
        except Exception as exc:  # reported at initialisation, never raised here
            files, self._files_error = None, f"bundled ROSCO files unusable: {exc!r}"
        self.engine = rotor.RotorStepper(files)
        self._start = 0.0
        for var in rotor.ROTOR_VARIABLES:
            self._register(var)

    def _register(self, var):
        name = var.name
        kwargs = dict(causality=_CAUSALITY[var.causality],
                      variability=_VARIABILITY[var.variability],
                      description=var.description,
                      getter=lambda n=name: self.engine.get(n),
                      setter=lambda value, n=name: self._set(n, value))
        if var.causality == "output":
            kwargs["initial"] = Fmi2Initial.calculated
        if var.type == "Integer":
            self.register_variable(Integer(name, **kwargs))
        else:
            self.register_variable(_UnitReal(name, unit=var.unit, **kwargs))

    def _set(self, name, value):
        try:
            msg = self.engine.set(name, value)
        except Exception as exc:
            msg = f"setting {name} failed: {exc!r}"
        if msg is not None:
            self.log(_safe(msg), Fmi2Status.error)

    # ---------------------------------------------------------------- FMI calls
    def setup_experiment(self, start_time, stop_time=None, tolerance=None):
        self._start = start_time

    def _fp(self, what):
        return fp_warnings_logged(lambda text: self.log(_safe(text), Fmi2Status.warning), what)

    def exit_initialization_mode(self):
        try:
            with self._fp("exitInitializationMode"):
                msg = self._files_error or self.engine.initialize(self._start or 0.0)
        except Exception as exc:  # never let an exception reach pythonfmu (it turns fatal)
            msg = f"initialisation failed: {exc!r}"
        self._log_rosco()
        if msg is not None:
            self.log(_safe(msg), Fmi2Status.error)

    def _log_rosco(self):
        """Pass on what ROSCO printed: its banner as information, its warnings as warnings."""
        try:
            for warn, text in self.engine.messages():
                self.log(_safe("ROSCO: " + text), Fmi2Status.warning if warn else Fmi2Status.ok)
        except Exception:
            pass

    def do_step(self, current_time, step_size):
        try:
            with self._fp("doStep"):
                msg = self.engine.step(current_time, step_size)
        except Exception as exc:
            msg = f"doStep failed: {exc!r}"
        if self.engine.controller is not None and self.engine.controller.messages:
            self._log_rosco()
        if msg is not None:
            self.log(_safe(msg), Fmi2Status.error)
            return False
        return True

    def terminate(self):
        try:
            self.engine.close()
        except Exception as exc:
            self.log(_safe(f"terminate: {exc!r}"), Fmi2Status.warning)

    def __del__(self):
        try:
            self.engine.close()
        except Exception:
            pass

    # ---------------------------------------------------------------- model description
    def to_xml(self, model_options=dict()):
        root = super().to_xml(model_options)
        units = sorted({v.unit for v in self.vars.values() if getattr(v, "unit", "")})
        defs = Element("UnitDefinitions")
        for u in units:
            SubElement(defs, "Unit", name=u)
        root.insert(1, defs)  # right after <CoSimulation>
        # the outputs follow the state (set in doStep), never the inputs directly: no
        # algebraic loop through this FMU
        for unknown in root.find("ModelStructure").find("Outputs"):
            unknown.set("dependencies", "")
        initial = SubElement(root.find("ModelStructure"), "InitialUnknowns")
        for i, v in enumerate(self.vars.values()):
            if v.causality == Fmi2Causality.output:
                SubElement(initial, "Unknown", index=str(i + 1))
        return root
