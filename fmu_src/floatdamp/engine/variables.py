"""The FMU variable table: one data structure for every FMU, the README and the input checks.

Names, units, causality, variability, defaults and allowed ranges of the co-simulation
interface of ``SemisubBaseline``, ``SemisubTMD`` and ``SemisubTID``. Units follow FMI
notation (``N.m``, ``kg.m2``). Loads are about the system CG in the conventions of
:mod:`floatdamp.platform`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace

from ..dynamics.model import DEFAULT_OMEGA, DEFAULT_PARAMETERS, MASS_RATIO_RANGE, TUNABLES
from ..mechanics.networks import BUILTIN_FMU_NAMES, CONFIGS, NETWORKS, network
from ..platform import OC4

ALL = CONFIGS
DAMPED = tuple(NETWORKS)
INF = math.inf

#: Smallest mass_ratio the damped FMUs accept (see the mass_ratio row of TABLE).
MASS_RATIO_FMU_MIN = 1e-4
#: Largest dashpot and smallest sole inertance the FMUs accept (see the c row of TABLE).
DASHPOT_FMU_MAX = 1e12
INERTER_FMU_MIN = 1e-4
#: FMU model names of the built-in configurations.
MODEL_NAMES = BUILTIN_FMU_NAMES


@dataclass(frozen=True)
class Variable:
    """One FMU variable.

    Attributes:
        name: FMI name.
        causality: ``"parameter"``, ``"input"`` or ``"output"``.
        variability: ``"fixed"``, ``"tunable"`` or ``"continuous"``.
        type: ``"Real"``, ``"Integer"`` or ``"Boolean"``.
        unit: FMI unit string (``""`` for Booleans and Integers).
        start: default value.
        min, max: allowed closed range (``lo_open`` makes the lower bound exclusive).
        description: one line with the meaning.
        configs: configurations that have it.
        field: the platform field it sets, for platform properties.
        feedthrough: an output that depends directly on the inputs (through the
            accelerations, or the hub force itself), not only on the state: a host must set
            the inputs before reading it (the modelDescription's output dependencies). The
            others follow the state and break any algebraic loop through the platform.
            None: as the derived equations say (the damper forces feed through when the
            network's force on the column top carries an inertance, e.g. the TID's).
    """

    name: str
    causality: str
    variability: str
    type: str
    unit: str
    start: float | int | bool
    description: str
    configs: tuple = ALL
    min: float = -INF
    max: float = INF
    lo_open: bool = False
    field: str | None = None
    feedthrough: bool | None = False

    def allowed(self) -> str:
        left = "(" if self.lo_open or math.isinf(self.min) else "["
        right = ")" if math.isinf(self.max) else "]"
        return f"{left}{self.min:g}, {self.max:g}{right}"


def _platform(name, unit, description, configs=ALL, positive=True, field=None):
    value = getattr(OC4, field or name)
    return Variable(name, "parameter", "fixed", "Real", unit, value, description, configs,
                    min=0.0 if positive else -INF, lo_open=positive, field=field or name)


TABLE: tuple[Variable, ...] = (
    # -- damper parameters
    # Below MASS_RATIO_FMU_MIN the dampers (1e-4 m1 = 1.4 t in all) change the response by
    # a few 1e-4 of it (a heave decay: 2.6e-4), while their modes, with springs set in N/m,
    # stiffen without bound (1e-300 overflowed the Python FMU's step, not the native one's):
    # both kinds refuse it; the baseline is the answer there.
    Variable("mass_ratio", "parameter", "fixed", "Real", "1", DEFAULT_PARAMETERS["mass_ratio"],
             "total damper mass / platform mass m1", DAMPED, MASS_RATIO_FMU_MIN,
             MASS_RATIO_RANGE[1]),
    Variable("k", "parameter", "tunable", "Real", "N/m", DEFAULT_PARAMETERS["k"],
             "damper spring from column top to mass (each column)", DAMPED, 0.0),
    # The FMUs' matrix-exponential step keeps 1e-7 accuracy up to c = 1e12 N s/m and down
    # to b = 1e-4 kg (measured against the exact backend, which splits off stiff modes);
    # beyond, a locking dashpot or a massless inerter node, the FMUs refuse the value
    # rather than return a wrong response. The exact backend accepts the whole range.
    Variable("c", "parameter", "tunable", "Real", "N.s/m", DEFAULT_PARAMETERS["c"],
             "damper dashpot (TMD: top to mass; TID: top to intermediate point)", DAMPED, 0.0,
             DASHPOT_FMU_MAX),
    Variable("b", "parameter", "tunable", "Real", "kg", DEFAULT_PARAMETERS["b"],
             "inerter, top to intermediate point", ("tid",), INERTER_FMU_MIN),
    Variable("kd", "parameter", "tunable", "Real", "N/m", DEFAULT_PARAMETERS["kd"],
             "series spring, intermediate point to mass", ("tid",), 0.0),
    # -- hydrodynamics and initial conditions
    Variable("hydro_omega", "parameter", "fixed", "Real", "rad/s", DEFAULT_OMEGA,
             "frequency of the constant added mass and radiation damping", ALL, 0.0,
             lo_open=True),
    Variable("x1_0", "parameter", "fixed", "Real", "m", 0.0, "initial surge of the CG"),
    Variable("z1_0", "parameter", "fixed", "Real", "m", 0.0, "initial heave of the CG"),
    Variable("theta1_0", "parameter", "fixed", "Real", "rad", 0.0,
             "initial pitch (positive tilts the tower top downwind)"),
    Variable("nonlinear", "parameter", "fixed", "Boolean", "", False,
             "exact rigid-body kinematics (true) or the linearisation about rest (false)"),
    Variable("radiation_model", "parameter", "fixed", "Integer", "", 0,
             "radiation: 0 constant A, B at hydro_omega; 1 Cummins (A_inf + fitted memory)",
             ALL, 0, 1),
    Variable("viscous_drag", "parameter", "fixed", "Boolean", "", False,
             "Morison quadratic drag on the OC4 members (takes the nonlinear path)"),
    Variable("mooring_model", "parameter", "fixed", "Integer", "", 0,
             "mooring: 0 none; 1 OC4 linearised stiffness; 2 three MoorDyn lines; 3 three "
             "quasi-static catenaries (2, 3: nonlinear path)",
             ALL, 0, 3),
    Variable("ballast_compensation", "parameter", "fixed", "Boolean", "", False,
             "dampers replace ballast of equal mass at their rest position (platform keeps "
             "its draft; true in the oc4 model)", DAMPED),
    # -- sea state (floatdamp.hydrodynamics.waves: heading 0, waves travel downwind)
    Variable("wave_model", "parameter", "fixed", "Integer", "", 0,
             "waves: 0 still water; 1 regular (H, T); 2 JONSWAP (Hs, Tp, gamma, seed)",
             ALL, 0, 2),
    Variable("wave_height", "parameter", "fixed", "Real", "m", 0.0,
             "regular: wave height H; JONSWAP: significant wave height Hs", ALL, 0.0, 30.0),
    Variable("wave_period", "parameter", "fixed", "Real", "s", 10.0,
             "regular: period T; JONSWAP: peak period Tp (checked against the "
             "hydrodynamic data at initialisation)", ALL, 1.0, 200.0),
    Variable("wave_gamma", "parameter", "fixed", "Real", "1", 3.3,
             "JONSWAP peak enhancement factor", ALL, 1.0, 7.0),
    Variable("wave_seed", "parameter", "fixed", "Integer", "", 1,
             "JONSWAP random seed (frequencies inside their bins and phases)", ALL, 0,
             2147483647),
    Variable("wave_steady_start", "parameter", "fixed", "Boolean", "", False,
             "start in the linear steady-state response to the sea at the start time "
             "(positions, velocities, dampers, radiation memory; added to x1_0, z1_0, "
             "theta1_0; drag and nonlinear mooring stiffness left out), so the waves do not "
             "switch on as a step"),
    # -- platform properties (the study's Table 1)
    _platform("m1", "kg", "system mass, platform plus turbine"),
    _platform("J1", "kg.m2", "system pitch inertia about the CG"),
    _platform("J_damper", "kg.m2", "pitch inertia of each damper mass", DAMPED),
    _platform("Lx", "m", "x distance CG to the tops of columns 2 and 4", DAMPED),
    _platform("Lz", "m", "z distance CG up to the column tops", DAMPED),
    _platform("L_mass0", "m", "rest distance column top to damper mass", DAMPED),
    _platform("L_inter0", "m", "rest distance column top to intermediate point", ("tid",)),
    _platform("zG", "m", "CG height relative to the still-water line", ALL, positive=False),
    # -- inputs
    Variable("F_surge", "input", "continuous", "Real", "N", 0.0, "external surge force at the CG"),
    Variable("F_heave", "input", "continuous", "Real", "N", 0.0, "external heave force at the CG"),
    Variable("M_pitch", "input", "continuous", "Real", "N.m", 0.0,
             "external pitch moment about the CG"),
    Variable("F_hub", "input", "continuous", "Real", "N", 0.0,
             "fore-aft rotor thrust (+x, horizontal) at the hub, 90 m above still water; its "
             "moment about the CG follows the exact pose"),
    # -- outputs
    Variable("surge", "output", "continuous", "Real", "m", 0.0, "surge x1 of the CG"),
    Variable("heave", "output", "continuous", "Real", "m", 0.0, "heave z1 of the CG"),
    Variable("pitch", "output", "continuous", "Real", "rad", 0.0, "pitch theta1"),
    Variable("surge_velocity", "output", "continuous", "Real", "m/s", 0.0, "x1'"),
    Variable("heave_velocity", "output", "continuous", "Real", "m/s", 0.0, "z1'"),
    Variable("pitch_velocity", "output", "continuous", "Real", "rad/s", 0.0, "theta1'"),
) + tuple(
    Variable(f"stroke_{i}", "output", "continuous", "Real", "m", 0.0,
             f"column {i} damper-mass stroke L{i} - L{i}0 (positive down the column)", DAMPED)
    for i in (2, 3, 4)
) + tuple(
    Variable(f"damper_force_{i}", "output", "continuous", "Real", "N", 0.0,
             f"axial force of the column {i} damper on the centre of its column top (body "
             f"frame x = {'-2 Lx' if i == 3 else 'Lx'}, Lz above the CG), along the column "
             "axis, positive pulling the top down the column", DAMPED, feedthrough=None)
    for i in (2, 3, 4)
) + (
    Variable("hub_surge", "output", "continuous", "Real", "m", 0.0,
             "fore-aft displacement of the hub from rest"),
    Variable("hub_velocity", "output", "continuous", "Real", "m/s", 0.0,
             "fore-aft velocity of the hub"),
    Variable("wave_elevation", "output", "continuous", "Real", "m", 0.0,
             "wave elevation at the platform origin (centreline, still-water line)"),
    # structural loads: floatdamp.platform.tower_base_moment states the formula and the data
    Variable("tower_base_moment", "output", "continuous", "Real", "N.m", 0.0,
             "tower-base fore-aft bending moment about the tower base (10 m above still "
             "water; rigid tower: hub thrust, tower and rotor-nacelle weight and inertia on "
             "the pose; linear model: linearised), positive tilting the tower downwind",
             feedthrough=True),
) + tuple(
    Variable(f"fairlead_tension_{i}", "output", "continuous", "Real", "N", 0.0,
             f"line {i} ({where}) tension at its fairlead: MoorDyn (2) the line's force on "
             "the fairlead, catenary (3) sqrt(H^2 + V^2) at the current pose; 0 with "
             "mooring_model 0 and 1")
    for i, where in ((1, "upwind, heading 180 deg"), (2, "downwind, heading +60 deg, y > 0"),
                     (3, "downwind, heading -60 deg, y < 0"))
)


def variables_for(config: str) -> tuple[Variable, ...]:
    """The variables of one configuration, in value-reference order. A network loaded from
    a file has the TMD's variables with its own parameters in place of k and c, each
    ranged by its element (:func:`network_variable`)."""
    if config in ALL:
        return tuple(v for v in TABLE if config in v.configs)
    net = network(config)
    own = tuple(network_variable(net, p) for p in net.specs)
    rows = [v for v in TABLE if "tmd" in v.configs and v.name not in TUNABLES["tmd"]]
    at = [v.name for v in rows].index("mass_ratio") + 1
    return tuple(replace(v, configs=(config,)) for v in rows[:at]) + own + tuple(
        replace(v, configs=(config,)) for v in rows[at:])


def network_variable(net, spec) -> Variable:
    """The FMU parameter of one network parameter: >= 0; a dashpot at most DASHPOT_FMU_MAX,
    an inerter that is a node's only inertia at least INERTER_FMU_MIN (the built-ins' c and
    b rows, whose reasons TABLE states)."""
    kind = net.kind_of(spec.name)
    lo = INERTER_FMU_MIN if net.sole_inertance(spec.name) else 0.0
    hi = DASHPOT_FMU_MAX if kind == "dashpot" else INF
    unit = spec.unit.replace(" ", ".")
    return Variable(spec.name, "parameter", "tunable", "Real", unit, spec.default,
                    spec.description or f"{kind} {spec.name} of network {net.name}",
                    (net.name,), lo, hi)


def value_range(v: Variable, omega_range=None) -> dict:
    """FMI ``min``/``max`` attributes of one variable (as strings), as every platform FMU
    declares them, Python and native: finite bounds only, an open lower bound as the next
    double above it (FMI's min is inclusive), and ``hydro_omega`` bounded by the frequency
    range of the FMU's hydrodynamic data (``omega_range``)."""
    if v.type == "Boolean" or v.causality != "parameter":
        return {}
    lo, hi = (omega_range if v.name == "hydro_omega" and omega_range else (v.min, v.max))
    if v.lo_open and v.name != "hydro_omega":
        lo = math.nextafter(lo, math.inf)
    fmt = (lambda x: str(int(x))) if v.type == "Integer" else repr
    out = {}
    if math.isfinite(lo):
        out["min"] = fmt(float(lo))
    if math.isfinite(hi):
        out["max"] = fmt(float(hi))
    return out


def model_name(config: str) -> str:
    """The FMU model name of a configuration (``Semisub<Name in CamelCase>`` for a network
    file)."""
    return MODEL_NAMES["baseline"] if config == "baseline" else network(config).fmu_model_name()


OUTPUTS = tuple(v.name for v in TABLE if v.causality == "output")
INPUTS = ("F_surge", "F_heave", "M_pitch", "F_hub")


def markdown_table() -> str:
    """The README's FMU variable table, generated from :data:`TABLE`."""
    short = {"baseline": "B", "tmd": "T", "tid": "I"}
    lines = ["| variable | causality | variability | unit | default | allowed | FMUs | meaning |",
             "|---|---|---|---|---|---|---|---|"]
    for v in TABLE:
        start = str(v.start).lower() if v.type == "Boolean" else f"{v.start:g}"
        allowed = "true/false" if v.type == "Boolean" else (
            f"{v.min:g} to {v.max:g}" if v.type == "Integer" else
            "finite" if v.causality != "parameter" else v.allowed())
        if v.name == "hydro_omega":
            allowed = "inside the data (0.05 to 2 rad/s shipped)"
        fmus = "".join(short[c] for c in v.configs)
        lines.append(f"| `{v.name}` | {v.causality} | {v.variability} | {v.unit or '-'} | "
                     f"{start} | {allowed} | {fmus} | {v.description} |")
    return "\n".join(lines)


if __name__ == "__main__":
    print(markdown_table())
