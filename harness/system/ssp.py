"""The floating turbine as a co-simulation system: an SSP 1.0 archive and an OSP structure.

``write_system`` writes ``FloatingTurbine_<config>.ssp`` (System Structure and
Parameterization 1.0, Modelica Association 2019) holding

* ``SystemStructure.ssd``: the components ``Wind`` (``Wind.fmu``), ``Rotor5MW``
  (``Rotor5MW.fmu``) and ``Platform`` (``SemisubBaseline/TMD/TID.fmu``, Python or native),
  their connectors (every input and output of each FMU and the parameters set), the
  connections of :data:`CONNECTIONS`, the unit definitions, a default experiment whose
  ``com.opensimulationplatform`` annotation names libcosim's fixed-step algorithm, and the
  system's ``org.openmodelica`` annotation naming OMSimulator's fixed-step master (the only
  place its importer takes the system type from) with the same step;
* ``resources/<component>.ssv``: one parameter set (SSP 1.0 SystemStructureParameterValues)
  per component, bound to it alone and naming only its own variables: ``Wind.ssv`` (mean
  wind, turbulence, seed), ``Rotor5MW.ssv`` (controller and rotor state), ``Platform.ssv``
  (damper values, platform model switches, start and sea state);
* ``resources/*.fmu``: the three FMUs;
* ``resources/Rotor5MW_DISCON.IN``: the DISCON.IN that Rotor5MW runs with the parameters in
  the set (``--controller``, ``--peak-shaving``; :func:`rotor_parameters`): the FMU builds the
  same file from the same parameters at initialisation (one function,
  :func:`floatdamp.aero.tuning.controller_discon`), so libcosim and fmpy run it without
  reading it. :func:`discon_table` lists the lines that differ from ROSCO's shipped file.

Beside the archive it writes the folder ``FloatingTurbine_<config>/`` (named after the
archive) holding the FMUs and ``OspSystemStructure.xml`` (OSP system structure 0.1, the format
libcosim and the OSP tools load) with the same components, initial values and connections.
OSP fixes that file name, so each system gets a folder of its own: two systems written into
one folder never overwrite each other's OSP file. Every file is written to a unique temporary
name and renamed into place (:mod:`floatdamp.harness.files`).

Every parameter value is checked, before anything is built or written, against the range the
FMU declares: the variable tables the modelDescriptions are generated from
(:mod:`floatdamp.engine.variables` for the platform, :data:`floatdamp.aero.wind.WIND_VARIABLES`);
the modelDescription of the FMUs actually used is checked again when the system is written.

Conventions of the coupling (SI units, ``x`` downwind, see :mod:`floatdamp.platform` and
:mod:`floatdamp.aero`): the rotor sees ``wind_speed - hub_velocity``, its ``thrust`` (N,
positive downwind) is the platform's ``F_hub`` at the 90 m hub, whose moment about the CG the
platform FMU applies. Every connection is a plain signal (no unit conversion): both ends carry
the same unit (checked by :func:`check_ssp`).

Parameter binding: each component's ``.ssv`` carries bare names of its own variables only and
is bound at the component (libcosim applies component-level bindings only and ignores the
SSP ``prefix`` attribute, so hierarchical names bound at the system level would be lost in
OSP; OMSimulator refuses a name the component lacks). The SSD's ``DefaultExperiment`` gives
the start and stop time (``floatdamp system --stop-time``) and the fixed step of both
engines' annotations.

Start: by default the platform starts at rest and the rotor at ROSCO's steady operating
point, so the thrust comes on as a step and the first several hundred seconds are a
transient (``floatdamp cosim --transient``). ``start="equilibrium"`` sets the platform's
initial surge, heave and pitch to the static response of the linear model to the steady
thrust at the mean wind (hub at rest): ``K q = F_in (T, 0, l T)`` with the lever
``l = hub_height - zG`` (the damper coordinates start at rest; with the catenary or MoorDyn
lines the lines' own quasi-static load at the offset, :func:`static_response`);
in waves it also sets the platform FMU's ``wave_steady_start``, so the platform starts in its
linear steady-state response to the sea (velocities, dampers and radiation memory included)
instead of at rest in a sea switched on as a step, which kicks the lightly damped surge mode.
Note: the Wind FMU reports its default 8 m/s until it is initialised, and an engine's
initialisation passes that value to the rotor, so for other mean winds the rotor starts at the
8 m/s operating point and the thrust settles within the first seconds.
"""
from __future__ import annotations

from dataclasses import dataclass, replace
import math
from pathlib import Path
import tempfile
import zipfile
from xml.etree import ElementTree as ET

from floatdamp.aero.rotor import ROTOR_STATES
from floatdamp.dynamics.model import MOORING_MODELS
from floatdamp.errors import FloatdampInputError, check_choice, check_range
from floatdamp.harness import files as _files

# --------------------------------------------------------------------------- names
NS = {
    "ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
    "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
    "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
    "osp": "http://opensimulationplatform.com/SSP/OSPAnnotations",
    # OMSimulator's vendor annotations (it matches the prefixed names literally: oms:)
    "oms": "https://raw.githubusercontent.com/OpenModelica/OMSimulator/master/schema/oms.xsd",
}
OSP_NS = "http://opensimulationplatform.com/MSMI/OSPSystemStructure"
SSP_VERSION = "1.0"
OSP_FILE = "OspSystemStructure.xml"
SSD_FILE = "SystemStructure.ssd"
SYSTEM_NAME = "FloatingTurbine"

WIND, ROTOR, PLATFORM = "Wind", "Rotor5MW", "Platform"
COMPONENTS = (WIND, ROTOR, PLATFORM)
#: each component's parameter set in the archive
SSV_FILES = {c: f"resources/{c}.ssv" for c in COMPONENTS}
#: the SSD's default stop time (s): one hour, the design-load-case length
DEFAULT_STOP_TIME = 3600.0
#: (from component, output, to component, input)
CONNECTIONS = (
    (WIND, "wind_speed", ROTOR, "wind_speed"),
    (ROTOR, "thrust", PLATFORM, "F_hub"),
    (PLATFORM, "hub_velocity", ROTOR, "hub_velocity"),
)
#: Default base step written into both files (s); ``floatdamp cosim --step`` overrides it.
#: A multiple of the rotor's ROSCO sample time (0.0125 s).
DEFAULT_STEP = 0.025
#: The damper fields of :class:`SystemSpec` (flags --mass-ratio, --k, --c, --b, --kd);
#: a network file's values go in its ``params``.
DAMPER_FIELDS = ("mass_ratio", "k", "c", "b", "kd")
MODELS = ("paper", "oc4")
CONTROLLERS = ("land", "floating")
#: How the platform starts: at rest, or at the linear static response to the mean thrust.
STARTS = ("rest", "equilibrium")
#: The DISCON.IN Rotor5MW runs, as written into the archive and the system folder.
DISCON_FILE = "resources/Rotor5MW_DISCON.IN"
MOORINGS = MOORING_MODELS  # the index is the platform FMU's mooring_model
#: Platform FMU wave parameters (issue 9 item 1); written only when the FMU has them.
WAVE_VARIABLES = ("wave_model", "wave_height", "wave_period", "wave_seed")
JONSWAP = 2
#: The command-line flag that sets each parameter of the system (messages name the flag).
PARAMETER_FLAGS = {"mass_ratio": "--mass-ratio", "k": "--k", "c": "--c", "b": "--b",
                   "kd": "--kd", "mean_wind_speed": "--wind", "turbulence_intensity": "--ti",
                   "wind_seed": "--wind-seed", "wave_height": "--hs", "wave_period": "--tp",
                   "wave_seed": "--wave-seed", "x1_0": "--start", "z1_0": "--start",
                   "theta1_0": "--start"}

# SSP units (ssc:TUnit): SI base exponents and factor to the SI unit, for every unit the FMUs
# use. Connectors with a unit outside this table are written without one.
_PI = math.pi
UNITS = {
    "1": {},
    "m": {"m": 1},
    "m/s": {"m": 1, "s": -1},
    "s": {"s": 1},
    "kg": {"kg": 1},
    "kg.m2": {"kg": 1, "m": 2},
    "N": {"kg": 1, "m": 1, "s": -2},
    "N.m": {"kg": 1, "m": 2, "s": -2},
    "N/m": {"kg": 1, "s": -2},
    "N.s/m": {"kg": 1, "s": -1},
    "W": {"kg": 1, "m": 2, "s": -3},
    "rad": {"rad": 1},
    "rad/s": {"rad": 1, "s": -1},
    "deg": {"rad": 1, "factor": _PI / 180.0},
    "rpm": {"rad": 1, "s": -1, "factor": 2.0 * _PI / 60.0},
}


# --------------------------------------------------------------------------- the spec
@dataclass(frozen=True)
class SystemSpec:
    """What ``floatdamp system`` writes (SI units; wind in m/s, sea state in m and s).

    Attributes:
        config: ``"baseline"``, ``"tmd"``, ``"tid"`` or a network loaded from a file.
        native: use the native C platform FMU instead of the Python one.
        model: ``"paper"`` (constant radiation, no drag) or ``"oc4"`` (Cummins radiation,
            Morison drag, MoorDyn mooring, ballast compensation).
        mooring: ``"none"``, ``"linear"``, ``"moordyn"`` or ``"catenary"``; None: ``"linear"`` with the paper
            model (a turbine under thrust needs a mooring: without one the mean thrust drives
            the platform downwind without bound), ``"moordyn"`` with oc4.
        mass_ratio, k, c, b, kd: damper values (None: the core's defaults).
        params: further damper values by name, ``((name, value), ...)`` (a network file's
            parameters; ``--param NAME=VALUE``).
        wind: mean wind speed at hub height (m/s); ti: turbulence intensity; wind_seed.
        hs, tp, wave_seed: JONSWAP significant height (m, 0 still water), peak period (s),
            seed.
        start: ``"rest"`` or ``"equilibrium"`` (module docstring).
        controller: ``"land"`` (ROSCO's shipped DISCON.IN) or ``"floating"`` (pitch loop
            below the platform pitch mode with floating feedback, :func:`rotor_parameters`);
            None: ``"floating"`` with either model (the land tuning makes the platform
            pitch mode negatively damped above rated: in the paper model's design load
            set at 14 m/s its pitch std reached 9.9 deg).
        peak_shaving: ROSCO's PS_Mode (on as shipped).
        rotor: ``"operating"``, ``"parked"`` or ``"idling"`` (:mod:`floatdamp.aero.rotor`).
    """

    config: str
    native: bool = False
    model: str = "paper"
    mooring: str | None = None
    mass_ratio: float | None = None
    k: float | None = None
    c: float | None = None
    b: float | None = None
    kd: float | None = None
    params: tuple = ()
    wind: float = 8.0
    ti: float = 0.0
    wind_seed: int = 1
    hs: float = 0.0
    tp: float | None = None
    wave_seed: int = 1
    start: str = "rest"
    controller: str | None = None
    peak_shaving: bool = True
    rotor: str = "operating"

    def checked(self) -> "SystemSpec":
        """A validated copy with the defaults filled in; FloatdampInputError naming the flag."""
        from floatdamp.aero.wind import WIND_VARIABLES
        from floatdamp.dynamics.model import DEFAULT_PARAMETERS, TUNABLES
        from floatdamp.engine.variables import variables_for

        from floatdamp.mechanics.networks import defaults, known_configs

        check_choice("--config", self.config, known_configs())
        check_choice("--model", self.model, MODELS)
        check_choice("--start", self.start, STARTS)
        controller = self.controller or "floating"
        check_choice("--controller", controller, CONTROLLERS)
        check_choice("--rotor", self.rotor, ROTOR_STATES)
        if not isinstance(self.peak_shaving, bool):
            raise FloatdampInputError("--peak-shaving", self.peak_shaving, "true or false")
        mooring = self.mooring or ("moordyn" if self.model == "oc4" else "linear")
        check_choice("--mooring", mooring, MOORINGS)
        damper = {}
        names = ("mass_ratio",) + TUNABLES[self.config] if self.config != "baseline" else ()
        given = {n: (f"--{n}".replace("_", "-"), getattr(self, n))
                 for n in DAMPER_FIELDS}
        for name, value in self.params:
            if given.get(name, (None, None))[1] is not None:
                raise FloatdampInputError(f"--param {name}", value, f"one value per parameter "
                                          f"(--{name} is given)")
            given[name] = (f"--param {name}", value)
        for name in names:
            given.setdefault(name, (f"--param {name}", None))
        start = dict(defaults(self.config), mass_ratio=DEFAULT_PARAMETERS["mass_ratio"])
        for name, (flag, value) in given.items():
            if name not in names:
                if value is not None:
                    raise FloatdampInputError(flag, value, f"no value: --config {self.config} "
                                              "has no such damper parameter (it has "
                                              + (", ".join(names) or "none") + ")")
                continue
            value = start[name] if value is None else value
            # the range the platform FMU declares (its modelDescription is made from this
            # table): a value it would refuse at initialisation is refused here
            var = {v.name: v for v in variables_for(self.config)}[name]
            damper[name] = check_range(flag, value, var.min, var.max, lo_open=var.lo_open,
                                       hi_open=math.isinf(var.max))
        wv = {v.name: v for v in WIND_VARIABLES}
        wind = check_range("--wind", self.wind, wv["mean_wind_speed"].min,
                           wv["mean_wind_speed"].max)
        ti = check_range("--ti", self.ti, wv["turbulence_intensity"].min,
                         wv["turbulence_intensity"].max)
        seed = _integer("--wind-seed", self.wind_seed, wv["wind_seed"].min, wv["wind_seed"].max)
        sea = {v.name: v for v in variables_for(self.config)}  # the platform FMU's ranges
        hs = check_range("--hs", self.hs, sea["wave_height"].min, sea["wave_height"].max)
        tp = self.tp
        tp_lo, tp_hi = tp_range()
        if hs > 0.0:
            if tp is None:
                raise FloatdampInputError("--tp", None, f"a peak period in [{tp_lo:.3g}, "
                                          f"{tp_hi:.3g}] s with --hs > 0")
            tp = check_range("--tp", tp)
            if not tp_lo <= tp <= tp_hi:
                from floatdamp.hydrodynamics.waves import MAX_VARIANCE_OUTSIDE

                raise FloatdampInputError("--tp", tp, f"[{tp_lo:.3g}, {tp_hi:.3g}] s for a "
                                          f"JONSWAP sea (at most {MAX_VARIANCE_OUTSIDE:.0%} of "
                                          "its variance outside the hydrodynamic data)")
        elif tp is not None:  # a peak period of still water would be silently ignored
            raise FloatdampInputError("--tp", tp, "no value with --hs 0 (still water)")
        wave_seed = _integer("--wave-seed", self.wave_seed, int(sea["wave_seed"].min),
                             int(sea["wave_seed"].max))
        if hs > 0.0:
            check_sea(hs, tp, seed=wave_seed)
        return replace(self, mooring=mooring, controller=controller, wind=wind, ti=ti,
                       wind_seed=seed, hs=hs, tp=tp, wave_seed=wave_seed,
                       params=tuple((n, v) for n, v in damper.items()
                                    if n not in DAMPER_FIELDS),
                       **{n: damper.get(n) for n in DAMPER_FIELDS})

    @property
    def name(self) -> str:
        return f"{SYSTEM_NAME}_{self.config}"

    def platform_options(self) -> dict:
        """The core's SemisubModel options of this platform (model preset, mooring, dampers)."""
        from floatdamp.dynamics.model import model_options

        kw = {n: getattr(self, n) for n in DAMPER_FIELDS
              if getattr(self, n) is not None}
        if self.params:
            kw["params"] = dict(self.params)
        return {**model_options(self.model, mooring=self.mooring), **kw}

    def platform_model(self):
        """The core's SemisubModel of this platform (linear model for the static start)."""
        from floatdamp.dynamics.model import SemisubModel

        return SemisubModel(self.config, **self.platform_options())


def tp_range(gamma: float | None = None, hydro=None) -> tuple[float, float]:
    """The JONSWAP peak periods (s) the platform FMU takes on the hydrodynamic data (default:
    the shipped data): the one source of the ``--tp`` range in help texts and checks."""
    from floatdamp.hydrodynamics.hydro import as_table
    from floatdamp.hydrodynamics.waves import JONSWAP_GAMMA, Sea

    lo, hi = Sea.jonswap_period_range(JONSWAP_GAMMA if gamma is None else gamma,
                                      as_table(hydro).frequency_range)
    return float(lo), float(hi)


#: The command-line flag of each sea-state field of :class:`floatdamp.hydrodynamics.waves.Sea`.
SEA_FLAGS = {"wave_height": "--hs", "wave_period": "--tp", "wave_gamma": "--gamma",
             "wave_seed": "--wave-seed", "wave_model": "--hs"}


def check_sea(hs: float, tp: float, gamma: float | None = None, seed: int = 1,
              hydro=None) -> None:
    """The platform FMU's own check of a JONSWAP sea on the hydrodynamic data (default: the
    shipped data), raising FloatdampInputError with the command-line flag names."""
    from floatdamp.hydrodynamics.hydro import as_table
    from floatdamp.hydrodynamics.waves import JONSWAP_GAMMA, Sea
    from floatdamp.platform import OC4

    try:
        Sea(2, hs, tp, JONSWAP_GAMMA if gamma is None else gamma, seed,
            omega_range=as_table(hydro).frequency_range, depth=OC4.water_depth, g=OC4.g)
    except FloatdampInputError as exc:
        raise FloatdampInputError(SEA_FLAGS.get(exc.field, exc.field), exc.value,
                                  exc.allowed) from None


def _integer(field_name: str, value, lo: int, hi: int) -> int:
    ok = not isinstance(value, bool)
    try:
        ok = ok and float(value).is_integer() and lo <= int(value) <= hi
    except (TypeError, ValueError, OverflowError):
        ok = False
    if not ok:
        raise FloatdampInputError(field_name, value, f"an integer in [{lo}, {hi}]")
    return int(value)


# --------------------------------------------------------------------------- physics of the start
def steady_rotor(wind: float, peak_shaving: bool = True):
    """ROSCO's steady operating point for ``wind`` (m/s), hub at rest (peak shaving on as
    the Rotor5MW default): ``(rotor, rotor speed rad/s, blade pitch rad)`` from
    :func:`floatdamp.aero.rotor.operating_point` on the ROSCO Cp/Ct/Cq surfaces (the
    pitch-loop tuning does not move the steady point)."""
    from floatdamp.aero import rotor as aero

    files = aero.installed_rosco_files()
    settings = aero.ControllerSettings.from_discon(aero.DisconFile.read(files.discon))
    r = aero.Rotor(aero.PerformanceTables.read(files.performance))
    omega, pitch, _ = aero.operating_point(r, settings, wind, peak_shaving)
    return r, omega, pitch


def steady_thrust(wind: float, peak_shaving: bool = True, rotor: str = "operating") -> float:
    """Rotor thrust (N) at :func:`steady_rotor`'s operating point, from the quasi-steady
    loads. 0 for a parked or idling rotor (feathered: no aerodynamic load,
    :mod:`floatdamp.aero.rotor`)."""
    if rotor != "operating":
        return 0.0
    r, omega, pitch = steady_rotor(wind, peak_shaving)
    return float(r.loads(omega, pitch, wind)[0])


# --------------------------------------------------------------------------- the controller
#: Floating tuning (module docstring of floatdamp.aero.tuning): omega_pc = this fraction of
#: the platform pitch frequency, zeta_pc critically damped, as ROSCO's own semisubmersible
#: case (omega_pc 0.2 rad/s, zeta_pc 1.0 for a platform pitch mode at 0.213 rad/s) and
#: Jonkman 2008 for OC3-Hywind (0.2 rad/s below its 0.2137 rad/s pitch mode).
FLOATING_FREQUENCY_RATIO = 0.2 / 0.213
FLOATING_DAMPING = 1.0


def platform_pitch_frequency(spec: "SystemSpec") -> float:
    """Natural frequency (rad/s) of the pitch-dominated mode of this system's platform
    (:func:`floatdamp.dynamics.modes.natural_modes`, rotor-nacelle mass on the tower, each
    mode's own added mass; the baseline platform: the dampers are tuned elsewhere and the
    controller is the same for every configuration)."""
    import numpy as np

    from floatdamp.dynamics.model import SemisubModel, model_options
    from floatdamp.dynamics.modes import natural_modes

    opts = model_options(spec.model, mooring=spec.mooring)
    res = natural_modes("baseline", **opts)
    best, w_best = -1.0, None
    for w in res["omega_rad_s"]:
        o = dict(opts, radiation="constant") if opts.get("radiation") == "cummins" else opts
        o.pop("drag", None)
        T, _, V = SemisubModel("baseline", omega=w, **o).linear().modes()
        i = int(np.argmin(np.abs(2 * np.pi / T - w)))
        share = abs(V[2, i]) / np.linalg.norm(V[:3, i])  # pitch (rad) against surge, heave (m)
        if share > best:
            best, w_best = share, 2 * np.pi / float(T[i])
    return float(w_best)


def rotor_parameters(spec: "SystemSpec") -> dict:
    """The Rotor5MW parameters of ``spec`` (checked): peak shaving, rotor state and, for the
    floating controller, the pitch loop at FLOATING_FREQUENCY_RATIO x the platform pitch
    frequency with FLOATING_DAMPING, ROSCO's floating feedback at the toolbox's gain
    (:func:`floatdamp.aero.tuning.tune_pitch_loop`) filtered at the platform pitch
    frequency."""
    out = {"peak_shaving": int(spec.peak_shaving),
           "rotor_state": ROTOR_STATES.index(spec.rotor)}
    if spec.controller == "floating":
        from floatdamp.aero import rotor as aero
        from floatdamp.aero.tuning import tune_pitch_loop

        files = aero.installed_rosco_files()
        r = aero.Rotor(aero.PerformanceTables.read(files.performance))
        w_p = platform_pitch_frequency(spec)
        omega_pc = FLOATING_FREQUENCY_RATIO * w_p
        tuning = tune_pitch_loop(r, aero.DisconFile.read(files.discon), omega_pc,
                                 FLOATING_DAMPING)
        out.update(pitch_loop_frequency=omega_pc, pitch_loop_damping=FLOATING_DAMPING,
                   floating_feedback_gain=tuning.fl_kp, floating_filter_frequency=w_p)
    return out


def discon_of(rotor_values: dict):
    """The DISCON.IN (DisconFile) Rotor5MW runs with these parameters (the same function
    the FMU calls, :func:`floatdamp.aero.tuning.controller_discon`)."""
    from floatdamp.aero import rotor as aero
    from floatdamp.aero.tuning import controller_discon

    defaults = {v.name: v.start for v in aero.ROTOR_VARIABLES}
    val = {**defaults, **rotor_values}
    files = aero.installed_rosco_files()
    return controller_discon(
        aero.Rotor(aero.PerformanceTables.read(files.performance)),
        aero.DisconFile.read(files.discon),
        pitch_loop_frequency=float(val["pitch_loop_frequency"]),
        pitch_loop_damping=float(val["pitch_loop_damping"]),
        floating_feedback_gain=float(val["floating_feedback_gain"]),
        floating_filter_frequency=float(val["floating_filter_frequency"]),
        peak_shaving=bool(val["peak_shaving"]))


def discon_table(spec: "SystemSpec") -> list[tuple[str, str, str, str]]:
    """(entry, shipped, used, reason) of every DISCON.IN line of ``spec``'s controller that
    differs from ROSCO's shipped file (README's table)."""
    from floatdamp.aero import rotor as aero
    from floatdamp.aero.tuning import discon_differences

    spec = spec.checked()
    return discon_differences(aero.DisconFile.read(aero.installed_rosco_files().discon),
                              discon_of(rotor_parameters(spec)))


def static_response(model, hub_force: float):
    """Static (surge m, heave m, pitch rad) of the CG under a horizontal hub force (N).

    Linear model about rest: ``K q = F_in u`` with ``u = (F, 0, l F)`` about the CG,
    ``l = hub_height - zG`` (the lever of the platform FMUs' F_hub, :mod:`floatdamp.engine.schedule`, on the
    linearised pose), over all active coordinates (dampers included). With the catenary or
    MoorDyn lines the lines' load is the quasi-static catenary's at the pose, not its
    linearisation at rest (which puts oc4 at 7.89 m instead of 6.80 m under the rated thrust
    and starts a 2 m surge swing), and the thrust's moment follows the pitched pose
    (``Platform.hub_load``): ``K_hyd q = F_in (hub load(theta) + mooring load(q))``,
    solved by Newton from the linear answer."""
    import numpy as np

    from floatdamp.dynamics.model import NONLINEAR_MOORINGS

    lin = model.linear()
    lever = model.platform.hub_height - model.platform.zG
    q = np.linalg.solve(lin.K, lin.F @ np.array([hub_force, 0.0, lever * hub_force]))
    if model.mooring in NONLINEAR_MOORINGS and hub_force != 0.0:
        from floatdamp.hydrodynamics.mooring import QuasiStaticCatenary

        base, lines = model.held_load_system(), QuasiStaticCatenary(model.platform)
        # Newton on K_hyd q = F_in load(q): the lines' tangent stiffness at the pose (central
        # differences, QuasiStaticCatenary.stiffness) and the thrust moment's d/dtheta
        for _ in range(50):
            load = np.asarray(model.platform.hub_load(hub_force, q[2])) + lines.load(q[:3])
            dload = -lines.stiffness(q[:3])
            dload[2, 2] -= lever * math.sin(q[2]) * hub_force
            J = base.K - base.F @ dload @ base.F.T
            step = np.linalg.solve(J, base.F @ load - base.K @ q)
            q = q + step
            if np.max(np.abs(step)) < 1e-10:
                break
        else:
            raise RuntimeError(f"the static equilibrium under {hub_force:g} N thrust did not "
                               "converge in 50 Newton steps")
    return float(q[0]), float(q[1]), float(q[2])


# --------------------------------------------------------------------------- FMUs
@dataclass(frozen=True)
class FmuVariable:
    name: str
    causality: str
    variability: str
    type: str
    unit: str
    min: float | None = None   # the range the modelDescription declares (None: none)
    max: float | None = None

    def allowed(self) -> str:
        lo = "-inf" if self.min is None else f"{self.min:g}"
        hi = "inf" if self.max is None else f"{self.max:g}"
        return f"{'(' if self.min is None else '['}{lo}, {hi}{')' if self.max is None else ']'}"

    def admits(self, value) -> bool:
        if self.type == "Boolean":
            return True
        x = float(value)
        return (math.isfinite(x) and (self.min is None or x >= self.min)
                and (self.max is None or x <= self.max))


def fmu_variables(path) -> dict[str, FmuVariable]:
    """name -> FmuVariable from an FMU's modelDescription.xml (read with fmpy)."""
    from fmpy import read_model_description

    md = read_model_description(str(path), validate=False)
    out = {}
    for v in md.modelVariables:
        unit = getattr(v, "unit", None) or (v.declaredType.unit if getattr(v, "declaredType", None)
                                            is not None else None) or ""
        lo, hi = (getattr(v, a, None) for a in ("min", "max"))
        out[v.name] = FmuVariable(v.name, v.causality, v.variability, v.type, unit,
                                  None if lo is None else float(lo),
                                  None if hi is None else float(hi))
    return out


def direct_dependencies(path) -> dict[str, set[str] | None]:
    """output -> the inputs it depends on directly, as the FMU's ModelStructure declares them
    (None: undeclared, so a host must assume all)."""
    from fmpy import read_model_description

    md = read_model_description(str(path), validate=False)
    return {u.variable.name: (None if u.dependencies is None
                              else {d.name for d in u.dependencies}) for u in md.outputs}


def algebraic_loops(connections, dependencies: dict) -> list[list[str]]:
    """The cycles of ``connections`` ((component, output, component, input), ...) that pass
    through components only where an output depends directly on an input
    (``dependencies``: component -> :func:`direct_dependencies`): a host must solve those
    by iteration. Each loop as the list of its ``component.variable`` steps."""
    into = {}  # component -> [(input, from component, output)]
    for a, out, b, inp in connections:
        into.setdefault(b, []).append((inp, a, out))
    loops, seen = [], set()

    def walk(comp, out, path):
        """Follow comp.out back through what it depends on."""
        step = f"{comp}.{out}"
        if step in path:
            cycle = path[path.index(step):]
            key = frozenset(cycle)
            if key not in seen:
                seen.add(key)
                loops.append(cycle)
            return
        deps = dependencies.get(comp, {}).get(out)
        for inp, src, src_out in into.get(comp, ()):
            if deps is None or inp in deps:
                walk(src, src_out, path + [step])

    for a, out, _, _ in connections:
        walk(a, out, [])
    return loops


def fmu_model_name(path) -> str:
    from fmpy import read_model_description

    return read_model_description(str(path), validate=False).coSimulation.modelIdentifier


def build_fmus(spec: SystemSpec, out_dir) -> dict[str, Path]:
    """Build the three FMUs of ``spec`` into ``out_dir``; component name -> FMU path. With
    ``native`` all three are the native FMUs, no Python in the host (their numbers equal the
    Python FMUs': floatdamp.harness.fmus.native_wind, floatdamp.harness.fmus.native_rotor)."""
    if spec.native:
        from floatdamp.harness.fmus.native import build_native_fmu as build_platform
        from floatdamp.harness.fmus.native_rotor import build_native_rotor_fmu as build_rotor
        from floatdamp.harness.fmus.native_wind import build_native_wind_fmu as build_wind
    else:
        from floatdamp.harness.fmus.build import build_fmu as build_platform
        from floatdamp.harness.fmus.turbine_build import build_rotor_fmu as build_rotor
        from floatdamp.harness.fmus.turbine_build import build_wind_fmu as build_wind
    return {WIND: build_wind(out_dir), ROTOR: build_rotor(out_dir),
            PLATFORM: build_platform(spec.config, out_dir)}


# --------------------------------------------------------------------------- parameter set
def platform_values(spec: SystemSpec, names=None) -> dict:
    """{name: value} of the platform FMU's parameters for ``spec`` (unchecked). ``names``: the
    platform FMU's variable names (default: the engine's table for ``spec.config``); raises
    FloatdampInputError for a sea state an FMU without wave parameters cannot take."""
    if names is None:
        from floatdamp.engine.variables import variables_for

        names = {v.name for v in variables_for(spec.config)}
    p = {}
    for name in DAMPER_FIELDS:
        if getattr(spec, name) is not None:
            p[name] = getattr(spec, name)
    p.update(spec.params)
    p["radiation_model"] = 1 if spec.model == "oc4" else 0
    p["viscous_drag"] = spec.model == "oc4"
    p["mooring_model"] = MOORINGS.index(spec.mooring)
    if spec.config != "baseline":
        p["ballast_compensation"] = spec.model == "oc4"
    if all(n in names for n in WAVE_VARIABLES):
        p["wave_model"] = JONSWAP if spec.hs > 0 else 0
        if spec.hs > 0:
            p.update(wave_height=spec.hs, wave_period=spec.tp, wave_seed=spec.wave_seed)
    elif spec.hs > 0:
        raise FloatdampInputError("--hs", spec.hs, "0: waves are not available yet (the "
                                  "platform FMU has no wave_model/wave_height/wave_period/"
                                  "wave_seed parameters)")
    if spec.start == "equilibrium":
        x, z, th = static_response(spec.platform_model(),
                                   steady_thrust(spec.wind, spec.peak_shaving, spec.rotor))
        p.update(x1_0=x, z1_0=z, theta1_0=th)
        if spec.hs > 0 and "wave_steady_start" in names:
            p["wave_steady_start"] = True
    return p


def parameter_values(spec: SystemSpec, variables: dict[str, dict[str, FmuVariable]]):
    """component -> {name: value} of the parameter set, checked against the FMUs.

    ``variables``: component -> its FMU variables. Raises FloatdampInputError for a sea state
    the platform FMU cannot take (no wave parameters yet) and RuntimeError for an FMU that
    lacks a variable the system needs."""
    values = {WIND: {"mean_wind_speed": spec.wind, "turbulence_intensity": spec.ti,
                     "wind_seed": spec.wind_seed},
              ROTOR: rotor_parameters(spec), PLATFORM: platform_values(spec, variables[PLATFORM])}
    for comp, vals in values.items():
        for name in vals:
            var = variables[comp].get(name)
            if var is None or var.causality not in ("parameter", "input"):
                raise RuntimeError(f"{comp} FMU has no parameter {name!r}")
            if not var.admits(vals[name]):  # the FMU would refuse it at initialisation
                raise FloatdampInputError(PARAMETER_FLAGS.get(name, name), vals[name],
                                          f"{var.allowed()} ({comp} FMU {name})")
    for comp, a, b_ in (("Platform", "F_hub", "input"), ("Platform", "hub_velocity", "output")):
        if variables[PLATFORM].get(a) is None or variables[PLATFORM][a].causality != b_:
            raise RuntimeError(f"the platform FMU has no {b_} {a} (needed by the coupling)")
    return values


def _typed(var: FmuVariable, value):
    """(SSP/OSP type element name, attribute text) of a value for ``var``."""
    if var.type == "Boolean":
        return "Boolean", "true" if bool(value) else "false"
    if var.type == "Integer":
        return "Integer", str(int(value))
    return "Real", repr(float(value))


# --------------------------------------------------------------------------- XML writers
def _q(prefix: str, tag: str) -> str:
    return f"{{{NS[prefix]}}}{tag}"


def _register_namespaces():
    for prefix, uri in NS.items():
        ET.register_namespace(prefix, uri)


def _units_element(parent, tag_prefix: str, used) -> None:
    units = ET.SubElement(parent, _q(tag_prefix, "Units"))
    for name in sorted(used):
        u = ET.SubElement(units, _q("ssc", "Unit"), name=name)
        attrs = {k: str(v) for k, v in UNITS[name].items() if k != "factor"}
        if "factor" in UNITS[name]:
            attrs["factor"] = repr(UNITS[name]["factor"])
        ET.SubElement(u, _q("ssc", "BaseUnit"), attrs)


_SET_DESCRIPTIONS = {WIND: "mean wind, turbulence and seed",
                     ROTOR: "controller tuning and rotor state",
                     PLATFORM: "damper values, platform model, start and sea state"}


def ssv_document(comp: str, values: dict, variables: dict) -> bytes:
    """Component ``comp``'s parameter set (SSP 1.0 SystemStructureParameterValues) as XML
    bytes: ``values`` (name -> value) of its ``variables`` only."""
    _register_namespaces()
    root = ET.Element(_q("ssv", "ParameterSet"), version=SSP_VERSION, name=comp,
                      description=f"{comp}: {_SET_DESCRIPTIONS[comp]}; bare names of its "
                      "own variables, bound to it alone", generationTool=_tool())
    params = ET.SubElement(root, _q("ssv", "Parameters"))
    used = set()
    for name, value in values.items():
        var = variables[name]
        kind, text = _typed(var, value)
        par = ET.SubElement(params, _q("ssv", "Parameter"), name=name)
        attrs = {"value": text}
        if kind == "Real" and var.unit in UNITS:
            attrs["unit"] = var.unit
            used.add(var.unit)
        ET.SubElement(par, _q("ssv", kind), attrs)
    if used:
        _units_element(root, "ssv", used)
    return _xml_bytes(root)


def ssd_document(spec: SystemSpec, values: dict, variables: dict, sources: dict,
                 step: float, stop_time: float = DEFAULT_STOP_TIME) -> bytes:
    """``SystemStructure.ssd`` as XML bytes; ``sources``: component -> path in the archive."""
    _register_namespaces()
    root = ET.Element(_q("ssd", "SystemStructureDescription"), version=SSP_VERSION,
                      name=spec.name, generationTool=_tool(),
                      description=_describe(spec))
    system = ET.SubElement(root, _q("ssd", "System"), name=SYSTEM_NAME,
                           description="Wind -> Rotor5MW (NREL 5 MW + ROSCO) -> floating "
                           "platform; the platform's hub velocity feeds back to the rotor")
    elements = ET.SubElement(system, _q("ssd", "Elements"))
    used = set()
    for comp in COMPONENTS:
        el = ET.SubElement(elements, _q("ssd", "Component"), name=comp,
                           type="application/x-fmu-sharedlibrary", source=sources[comp],
                           implementation="CoSimulation")
        conns = ET.SubElement(el, _q("ssd", "Connectors"))
        for var in variables[comp].values():
            kind = var.causality if var.causality in ("input", "output") else (
                "parameter" if var.name in values[comp] else None)
            if kind is None:
                continue
            c = ET.SubElement(conns, _q("ssd", "Connector"), name=var.name, kind=kind)
            attrs = {}
            if var.type == "Real" and var.unit in UNITS:
                attrs["unit"] = var.unit
                used.add(var.unit)
            ET.SubElement(c, _q("ssc", var.type), attrs)
        if values[comp]:
            binding = ET.SubElement(ET.SubElement(el, _q("ssd", "ParameterBindings")),
                                    _q("ssd", "ParameterBinding"), source=SSV_FILES[comp])
            binding.set("type", "application/x-ssp-parameter-set")
    connections = ET.SubElement(system, _q("ssd", "Connections"))
    for a, out, b, inp in CONNECTIONS:
        ET.SubElement(connections, _q("ssd", "Connection"), startElement=a,
                      startConnector=out, endElement=b, endConnector=inp)
    # OMSimulator takes the system's type (here weakly coupled, its fixed-step master) only
    # from this annotation, the first of the system's annotations
    sim = ET.SubElement(ET.SubElement(ET.SubElement(
        ET.SubElement(system, _q("ssd", "Annotations")), _q("ssc", "Annotation"),
        type="org.openmodelica"), _q("oms", "Annotations")), _q("oms", "SimulationInformation"))
    ET.SubElement(sim, _q("oms", "FixedStepMaster"), description="oms-ma",
                  stepSize=repr(float(step)), relativeTolerance="1e-4")
    _units_element(root, "ssd", used)
    exp = ET.SubElement(root, _q("ssd", "DefaultExperiment"), startTime="0.0",
                        stopTime=repr(float(stop_time)))
    ann = ET.SubElement(ET.SubElement(exp, _q("ssd", "Annotations")), _q("ssc", "Annotation"),
                        type="com.opensimulationplatform")
    ET.SubElement(ET.SubElement(ann, _q("osp", "Algorithm")), _q("osp", "FixedStepAlgorithm"),
                  baseStepSize=repr(float(step)))
    return _xml_bytes(root)


def osp_document(values: dict, variables: dict, sources: dict, step: float) -> bytes:
    """``OspSystemStructure.xml`` (OSP 0.1) as XML bytes; ``sources`` relative to it."""
    ET.register_namespace("", OSP_NS)

    def q(tag):
        return f"{{{OSP_NS}}}{tag}"

    root = ET.Element(q("OspSystemStructure"), version="0.1")
    ET.SubElement(root, q("StartTime")).text = "0.0"
    ET.SubElement(root, q("BaseStepSize")).text = repr(float(step))
    ET.SubElement(root, q("Algorithm")).text = "fixedStep"
    sims = ET.SubElement(root, q("Simulators"))
    for comp in COMPONENTS:
        sim = ET.SubElement(sims, q("Simulator"), name=comp, source=sources[comp])
        if values[comp]:
            init = ET.SubElement(sim, q("InitialValues"))
            for name, value in values[comp].items():
                kind, text = _typed(variables[comp][name], value)
                iv = ET.SubElement(init, q("InitialValue"), variable=name)
                ET.SubElement(iv, q(kind), value=text)
    conns = ET.SubElement(root, q("Connections"))
    for a, out, b, inp in CONNECTIONS:
        vc = ET.SubElement(conns, q("VariableConnection"))
        ET.SubElement(vc, q("Variable"), simulator=a, name=out)
        ET.SubElement(vc, q("Variable"), simulator=b, name=inp)
    return _xml_bytes(root)


def _xml_bytes(root) -> bytes:
    ET.indent(root, space="  ")
    return ET.tostring(root, encoding="UTF-8", xml_declaration=True) + b"\n"


def _tool() -> str:
    import floatdamp

    return f"floatdamp {floatdamp.__version__}"


def _describe(spec: SystemSpec) -> str:
    sea = "still water" if spec.hs == 0 else f"JONSWAP Hs {spec.hs:g} m, Tp {spec.tp:g} s"
    return (f"NREL 5 MW on the OC4 semisubmersible, {spec.config} platform "
            f"({'native' if spec.native else 'Python'} FMU, {spec.model} model, "
            f"{spec.mooring} mooring), wind {spec.wind:g} m/s TI {spec.ti:g}, {sea}, "
            f"{spec.controller or 'default'} controller, peak shaving "
            f"{'on' if spec.peak_shaving else 'off'}, rotor {spec.rotor}")


# --------------------------------------------------------------------------- writing
@dataclass(frozen=True)
class SystemFiles:
    ssp: Path
    osp: Path
    fmu_dir: Path


_ZIP_TIME = (1980, 1, 1, 0, 0, 0)  # fixed member times: the same system, the same bytes


def _zip_write(z: zipfile.ZipFile, name: str, data: bytes) -> None:
    info = zipfile.ZipInfo(name, date_time=_ZIP_TIME)
    info.compress_type = zipfile.ZIP_DEFLATED
    info.external_attr = 0o644 << 16
    z.writestr(info, data)


def write_system(spec: SystemSpec, out=None, fmus: dict | None = None,
                 step: float = DEFAULT_STEP,
                 stop_time: float = DEFAULT_STOP_TIME) -> SystemFiles:
    """Write the SSP archive ``out`` (default ``build/FloatingTurbine_<config>.ssp``) and,
    in the folder :func:`system_folder` beside it, the FMUs and ``OspSystemStructure.xml``.

    ``fmus``: component -> prebuilt FMU path (default: build all three into a temporary
    folder). Returns the paths written. Validates ``spec`` first (FloatdampInputError)."""
    spec = spec.checked()
    step = check_range("step", step, 0.0, 10.0, lo_open=True)
    stop_time = check_range("--stop-time", stop_time, 0.0, 1e7, lo_open=True)
    out = Path(out) if out is not None else Path("build") / f"{spec.name}.ssp"
    if out.suffix != ".ssp":
        raise FloatdampInputError("--out", str(out), "a file name ending in .ssp")
    if fmus is None or ROTOR not in fmus:
        from floatdamp.aero.rotor import installed_rosco_files

        installed_rosco_files()  # FileNotFoundError naming the install command, before any build
    with tempfile.TemporaryDirectory(prefix="floatdamp_ssp_") as tmp:
        if fmus is None:
            fmus = build_fmus(spec, tmp)
        fmus = {c: Path(fmus[c]) for c in COMPONENTS}
        variables = {c: fmu_variables(fmus[c]) for c in COMPONENTS}
        values = parameter_values(spec, variables)
        names = {c: fmus[c].name for c in COMPONENTS}
        ssd = ssd_document(spec, values, variables,
                           {c: f"resources/{names[c]}" for c in COMPONENTS}, step, stop_time)
        sets = {c: ssv_document(c, values[c], variables[c]) for c in COMPONENTS if values[c]}
        discon = discon_of(values[ROTOR]).text().encode()
        out.parent.mkdir(parents=True, exist_ok=True)  # only now: a refused system leaves nothing
        with _files.atomic_path(out) as part, zipfile.ZipFile(part, "w") as z:
            _zip_write(z, SSD_FILE, ssd)
            for c, xml in sets.items():
                _zip_write(z, SSV_FILES[c], xml)
            _zip_write(z, DISCON_FILE, discon)
            for c in COMPONENTS:
                _zip_write(z, f"resources/{names[c]}", fmus[c].read_bytes())
        # the OSP file and its FMUs in the system's own folder (OSP fixes the file name)
        fmu_dir = system_folder(out)
        fmu_dir.mkdir(exist_ok=True)
        for c in COMPONENTS:
            if fmus[c].resolve() != (fmu_dir / names[c]).resolve():
                _files.copy_file(fmus[c], fmu_dir / names[c])
        _files.write_bytes(fmu_dir / Path(DISCON_FILE).name, discon)
        osp = fmu_dir / OSP_FILE
        _files.write_bytes(osp, osp_document(values, variables,
                                             {c: names[c] for c in COMPONENTS}, step))
    return SystemFiles(out, osp, fmu_dir)


def system_folder(ssp) -> Path:
    """The folder of a system's FMUs and its ``OspSystemStructure.xml``: beside the archive,
    named after it (``build/FloatingTurbine_tmd.ssp`` -> ``build/FloatingTurbine_tmd/``)."""
    ssp = Path(ssp)
    return ssp.parent / ssp.stem


# --------------------------------------------------------------------------- checking
def schema_dir() -> Path:
    """The SSP 1.0 XML schemas that fmpy ships (``fmpy/ssp/schema``)."""
    import fmpy

    path = Path(fmpy.__file__).resolve().parent / "ssp" / "schema"
    if not (path / "SystemStructureDescription.xsd").exists():
        raise RuntimeError(f"SSP schemas not found under {path} (fmpy without SSP support?)")
    return path


def schema_errors(xml: bytes, schema_file: str) -> list[str]:
    """Messages of validating ``xml`` against an SSP 1.0 schema (empty: valid). Uses lxml."""
    from lxml import etree

    schema = etree.XMLSchema(etree.parse(str(schema_dir() / schema_file)))
    doc = etree.fromstring(xml)
    if schema.validate(doc):
        return []
    return [f"{schema_file}: line {e.line}: {e.message}" for e in schema.error_log]


def read_ssp(path) -> dict:
    """The parts of an archive written by :func:`write_system` (or a compatible one):
    ``{"ssd": bytes, "ssv": {name: bytes}, "components": {name: (source, parameter set
    sources)}, "connections": [...], "connectors": {comp: {name: (kind, type, unit)}},
    "units": set, "fmus": {source: bytes}}``."""
    with zipfile.ZipFile(path) as z:
        ssd = z.read(SSD_FILE)
        root = ET.fromstring(ssd)
        comps, connectors = {}, {}
        for el in root.iter(_q("ssd", "Component")):
            name = el.get("name")
            bindings = [b.get("source") for b in el.iter(_q("ssd", "ParameterBinding"))
                        if b.get("source")]
            comps[name] = (el.get("source"), bindings)
            connectors[name] = {}
            for c in el.iter(_q("ssd", "Connector")):
                t = next(iter(c), None)
                connectors[name][c.get("name")] = (
                    c.get("kind"), None if t is None else t.tag.split("}")[1],
                    None if t is None else t.get("unit"))
        conns = [(c.get("startElement"), c.get("startConnector"), c.get("endElement"),
                  c.get("endConnector")) for c in root.iter(_q("ssd", "Connection"))]
        units = {u.get("name") for u in root.iter(_q("ssc", "Unit"))}
        ssv = {s: z.read(s) for _, bs in comps.values() for s in bs}
        fmus = {src: z.read(src) for src, _ in comps.values()}
    return {"ssd": ssd, "ssv": ssv, "components": comps, "connections": conns,
            "connectors": connectors, "units": units, "fmus": fmus}


def ssv_parameters(xml: bytes) -> dict:
    """name -> (type, value text, unit) of an .ssv parameter set."""
    root = ET.fromstring(xml)
    out = {}
    for p in root.iter(_q("ssv", "Parameter")):
        t = next(iter(p))
        out[p.get("name")] = (t.tag.split("}")[1], t.get("value"), t.get("unit"))
    return out


def archive_parameters(path) -> dict[str, dict]:
    """component -> {name: (type, value text, unit)} of every parameter set bound to it in
    the archive ``path``."""
    parts = read_ssp(path)
    return {comp: {name: p for src in sets for name, p in ssv_parameters(parts["ssv"][src]).items()}
            for comp, (_, sets) in parts["components"].items()}


def check_ssp(path) -> list[str]:
    """Everything wrong with an SSP archive (empty list: none).

    The SSD and every bound .ssv against the SSP 1.0 schemas, then what the schemas cannot
    say: each component's FMU is in the archive; each connector exists in that FMU's
    modelDescription with the same causality, type and unit; each connection goes from an
    output to an input of the same type and unit; each unit is defined; each parameter of a
    bound set has a type matching its FMU variable in exactly one of the components bound to
    the set; no algebraic loop through outputs that depend directly on inputs."""
    errors = []
    parts = read_ssp(path)
    errors += schema_errors(parts["ssd"], "SystemStructureDescription.xsd")
    for name, xml in parts["ssv"].items():
        errors += schema_errors(xml, "SystemStructureParameterValues.xsd")
        root = ET.fromstring(xml)
        defined = {u.get("name") for u in root.iter(_q("ssc", "Unit"))}
        for pname, (_, _, unit) in ssv_parameters(xml).items():
            if unit and unit not in defined:
                errors.append(f"{name}: parameter {pname} uses undefined unit {unit!r}")
    with tempfile.TemporaryDirectory(prefix="floatdamp_sspcheck_") as tmp:
        md, deps = {}, {}
        for comp, (src, _) in parts["components"].items():
            f = Path(tmp) / f"{comp}.fmu"
            f.write_bytes(parts["fmus"][src])
            md[comp], deps[comp] = fmu_variables(f), direct_dependencies(f)
    for comp, conns in parts["connectors"].items():
        for cname, (kind, typ, unit) in conns.items():
            var = md[comp].get(cname)
            if var is None:
                errors.append(f"{comp}.{cname}: no such variable in the FMU")
                continue
            if kind != var.causality:
                errors.append(f"{comp}.{cname}: connector kind {kind} but FMU causality "
                              f"{var.causality}")
            if typ != var.type:
                errors.append(f"{comp}.{cname}: connector type {typ} but FMU type {var.type}")
            if unit and unit != var.unit:
                errors.append(f"{comp}.{cname}: connector unit {unit} but FMU unit {var.unit}")
            if unit and unit not in parts["units"]:
                errors.append(f"{comp}.{cname}: unit {unit!r} not defined in ssd:Units")
    for a, out, b, inp in parts["connections"]:
        ca, cb = parts["connectors"].get(a, {}).get(out), parts["connectors"].get(b, {}).get(inp)
        if ca is None or cb is None:
            errors.append(f"connection {a}.{out} -> {b}.{inp}: unknown connector")
            continue
        if ca[0] != "output" or cb[0] != "input":
            errors.append(f"connection {a}.{out} -> {b}.{inp}: not output -> input")
        if ca[1:] != cb[1:]:
            errors.append(f"connection {a}.{out} -> {b}.{inp}: type/unit {ca[1:]} vs {cb[1:]}")
    for loop in algebraic_loops(parts["connections"], deps):
        errors.append("algebraic loop: " + " -> ".join(loop) + " (an output in it depends "
                      "directly on an input: declare its dependencies)")
    for sname, xml in parts["ssv"].items():
        bound = [c for c, (_, bs) in parts["components"].items() if sname in bs]
        for pname, (typ, _, _) in ssv_parameters(xml).items():
            owners = [c for c in bound if pname in md[c]
                      and md[c][pname].causality in ("parameter", "input")]
            if len(owners) != 1:
                errors.append(f"{sname}: parameter {pname} matches {len(owners)} of the "
                              f"components bound to it ({', '.join(bound)})")
            elif md[owners[0]][pname].type != typ:
                errors.append(f"{sname}: parameter {pname} is {typ}, the FMU variable "
                              f"{md[owners[0]][pname].type}")
    return errors
