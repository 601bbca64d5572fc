"""HarmonicForce: a small load source FMU, ``force = offset + amplitude sin(omega t + phase)``.

Used to drive the platform FMUs' load inputs (e.g. ``F_heave``) in two-FMU co-simulations.
The output at a communication point is the value at that point's time. Units: the load is
in N (connected to ``M_pitch`` the same numbers are N.m).

Like the Semisub FMUs it never lets an exception reach pythonfmu (which would turn it into
``fmi2Fatal``): a non-finite parameter is refused (old value kept) and logged at
``fmi2Error``, which the FMU's guard library returns as ``fmi2Error``. A communication step
longer than :data:`MAX_STEP` is refused.
"""
import math
from xml.etree.ElementTree import Element, SubElement

from pythonfmu import (DefaultExperiment, Fmi2Causality, Fmi2Initial, Fmi2Slave,
                       Fmi2Variability, Real)
from pythonfmu.enums import Fmi2Status


class _UnitReal(Real):
    def __init__(self, name, unit, **kwargs):
        super().__init__(name, **kwargs)
        self.unit = unit

    def to_xml(self):
        node = super().to_xml()
        node[0].set("unit", self.unit)
        return node


#: Longest communication step, s (refused beyond, at once): the platform FMUs' bound
#: (floatdamp.engine.schedule.MAX_STEP; this FMU bundles no core to import it from).
MAX_STEP = 100.0

_PARAMETERS = (("amplitude", "N", 1.0e6, "load amplitude"),
               ("omega", "rad/s", 0.36, "angular frequency"),
               ("phase", "rad", 0.0, "phase at t = 0"),
               ("offset", "N", 0.0, "constant part of the load"))


class HarmonicForce(Fmi2Slave):
    author = "floatdamp developers"
    license = "Apache-2.0"
    description = "harmonic load source: offset + amplitude sin(omega t + phase) (N, or N.m)"
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=250.0, step_size=0.01)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.force = 0.0
        self._t = 0.0
        for name, unit, start, desc in _PARAMETERS:
            setattr(self, name, start)
            self.register_variable(_UnitReal(
                name, unit, causality=Fmi2Causality.parameter,
                variability=Fmi2Variability.tunable, description=f"{desc} ({unit})",
                setter=lambda value, n=name: self._set(n, value)))
        self.register_variable(_UnitReal("force", "N", causality=Fmi2Causality.output,
                                         initial=Fmi2Initial.calculated,
                                         description="load at the current communication point"))

    def _set(self, name, value):
        try:
            x = float(value)
            if not math.isfinite(x):
                self.log(f"{name} = {value!r} is not allowed: expected a finite value (the "
                         f"value {getattr(self, name)!r} is kept)", Fmi2Status.error)
                return
            setattr(self, name, x)
        except Exception as exc:  # never let an exception reach pythonfmu
            self.log(f"setting {name} failed: {exc!r}".replace("%", "%%"), Fmi2Status.error)

    def to_xml(self, model_options=dict()):
        root = super().to_xml(model_options)
        defs = Element("UnitDefinitions")
        for unit in ("N", "rad", "rad/s"):
            SubElement(defs, "Unit", name=unit)
        root.insert(1, defs)  # right after <CoSimulation>
        initial = SubElement(root.find("ModelStructure"), "InitialUnknowns")
        for i, v in enumerate(self.vars.values()):
            if v.causality == Fmi2Causality.output:
                SubElement(initial, "Unknown", index=str(i + 1))
        return root

    def _update(self):
        force = self.offset + self.amplitude * math.sin(self.omega * self._t + self.phase)
        if not math.isfinite(force):
            self.log(f"force is not finite at t = {self._t:g} s: check amplitude, omega, phase "
                     "and offset", Fmi2Status.error)
            return False
        self.force = force
        return True

    def setup_experiment(self, start_time, stop_time=None, tolerance=None):
        self._t = float(start_time)

    def exit_initialization_mode(self):
        try:
            self._update()
        except Exception as exc:
            self.log(repr(exc).replace("%", "%%"), Fmi2Status.error)

    def do_step(self, current_time, step_size):
        try:
            if not 0.0 < step_size <= MAX_STEP:
                self.log(f"communication step size = {step_size!r} s is not allowed: expected "
                         f"> 0 and at most {MAX_STEP:g} s", Fmi2Status.error)
                return False
            t_old = self._t
            self._t = current_time + step_size
            if self._update():
                return True
            self._t = t_old
            return False
        except Exception as exc:
            self.log(repr(exc).replace("%", "%%"), Fmi2Status.error)
            return False

