"""pythonfmu source of the Wind FMU (FMI 2.0 co-simulation): hub-height free-stream wind.

``floatdamp.harness.fmus.turbine_build.build_wind_fmu`` writes the script from this file with a unique module
name and a private, uniquely named copy of the aero core (``CORE_PACKAGE`` line replaced).
Physics: ``floatdamp.aero.wind`` (turbulence by PyConTurb, which must be installed in the
Python that runs the FMU when ``turbulence_intensity`` > 0).

Error handling as in ``semisub_fmu.py``: pythonfmu turns any Python exception into
``fmi2Fatal``, so no method lets one escape. Bad values are refused in the setter (the old
value is kept) and logged at ``fmi2Error`` naming the variable and its range; initialisation
then fails and ``doStep`` returns ``fmi2Discard`` with a logged error. A communication step
longer than ``wind.MAX_STEP`` is refused at once; numpy's floating-point warnings go to the
FMI logger.
"""
import importlib
from xml.etree.ElementTree import Element, SubElement

from pythonfmu import (DefaultExperiment, Fmi2Causality, Fmi2Initial, Fmi2Slave,
                       Fmi2Variability, Integer, Real)
from pythonfmu.enums import Fmi2Status

CORE_PACKAGE = "floatdamp"  # turbine_build: replaced by the FMU's private core copy

wind = importlib.import_module(CORE_PACKAGE + ".aero.wind")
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


class Wind(Fmi2Slave):
    """Free-stream wind speed at hub height: steady, or IEC Kaimal turbulence (PyConTurb)."""

    author = "floatdamp developers"
    license = "Apache-2.0"
    version = core_version
    # one hour (a design load case) at the system's base step
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=3600.0, step_size=0.025)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.description = ("hub-height wind: steady or IEC 61400-1 Kaimal turbulence "
                            "(PyConTurb); floatdamp " + core_version)
        self.engine = wind.WindStepper()
        self._start = 0.0
        for var in wind.WIND_VARIABLES:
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
                msg = self.engine.initialize(self._start or 0.0)
        except Exception as exc:  # never let an exception reach pythonfmu (it turns fatal)
            msg = f"initialisation failed: {exc!r}"
        if msg is not None:
            self.log(_safe(msg), Fmi2Status.error)

    def do_step(self, current_time, step_size):
        try:
            with self._fp("doStep"):
                msg = self.engine.step(current_time, step_size)
        except Exception as exc:
            msg = f"doStep failed: {exc!r}"
        if msg is not None:
            self.log(_safe(msg), Fmi2Status.error)
            return False
        return True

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
