"""The floating platform: OC4 DeepCwind semisubmersible carrying the NREL 5 MW turbine.

Conventions (defined here, used everywhere in floatdamp):

* Inertial frame: x downwind, z up, origin on the platform centreline at the still-water
  line (SWL). Pitch ``theta1`` is a rotation about +y (right-handed), so a positive pitch
  tilts the tower top downwind (+x).
* Rigid-body DOFs ``q = (x1, z1, theta1)`` are surge, heave and pitch of the system centre of
  gravity (CG), measured from static equilibrium; SI units, angles in radians.
* A body-fixed point at ``(X, Z)`` relative to the CG moves to
  ``(x1 + X cos(theta1) + Z sin(theta1),  z1 - X sin(theta1) + Z cos(theta1))``.

The platform is data: ``floatdamp/data/platforms/oc4_nrel5mw.toml`` (:func:`platform_data`)
holds the mass properties (the study's Table 1, Lambert & Zuo, IFAC 2023), the OC4 Phase II
geometry (Robertson et al. 2014, NREL/TP-5000-60601), the tower and rotor-nacelle masses, the
drag members and the mooring lines, each number with its source.
"""
from __future__ import annotations

import functools
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from .errors import check_positive
from .mechanics._generated.outputs import platform_outputs, platform_outputs_linear

#: The platform file of the OC4 DeepCwind semisubmersible with the NREL 5 MW turbine.
PLATFORM_FILE = Path(__file__).resolve().parent / "data" / "platforms" / "oc4_nrel5mw.toml"


@functools.cache
def platform_data(path=PLATFORM_FILE) -> dict:
    """The parsed platform file (tables ``platform``, ``tower``, ``rna``, ``member``,
    ``face``, ``mooring``, ``sources``)."""
    with open(path, "rb") as fh:
        return tomllib.load(fh)


_OC4 = platform_data()["platform"]
#: Sea water density used by the OC4 WAMIT data and HydroDyn (kg/m^3).
RHO_WATER = _OC4["rho"]
#: Standard gravity (m/s^2), as in WAMIT's non-dimensionalisation.
GRAVITY = _OC4["g"]


@dataclass(frozen=True)
class Column:
    """One offset column, as a damper housing.

    Attributes:
        name: label (``"2"``, ``"3"``, ``"4"`` in the study's numbering).
        x_top: body-frame x of the column-top centre relative to the CG (m).
        z_top: body-frame z of the column-top centre relative to the CG (m).
    """

    name: str
    x_top: float
    z_top: float


@dataclass(frozen=True)
class Platform:
    """Mass, geometry and damper-housing layout of the floating system.

    All fields are SI. Defaults are the OC4 DeepCwind + NREL 5 MW values of the study, from
    the ``[platform]`` table of :data:`PLATFORM_FILE`.
    """

    m1: float = _OC4["m1"]
    """Total system mass, platform plus turbine (kg)."""
    J1: float = _OC4["J1"]
    """Pitch inertia of the system about its CG (kg m^2)."""
    J_damper: float = _OC4["J_damper"]
    """Pitch inertia of each damper mass about its own centre (kg m^2); J2 = J3 = J4."""
    Lx: float = _OC4["Lx"]
    """x distance from the CG to the tops of the two columns that share an x (m)."""
    Lz: float = _OC4["Lz"]
    """z distance from the CG up to the column tops (m)."""
    L_mass0: float = _OC4["L_mass0"]
    """Rest distance from a column top down to its damper mass, L2,0 = L3,0 = L4,0 (m)."""
    L_inter0: float = _OC4["L_inter0"]
    """Rest distance from a column top down to a TID intermediate point, L5,0..L7,0 (m)."""
    zG: float = _OC4["zG"]
    """CG height relative to the still-water line (m; negative is below)."""
    column_top_z: float = _OC4["column_top_z"]
    """Column-top height above still water (m)."""
    hub_height: float = _OC4["hub_height"]
    """Rotor hub height above still water (m), NREL 5 MW on OC4 (Jonkman et al. 2009)."""
    water_depth: float = _OC4["water_depth"]
    """Water depth at the site (m)."""
    displaced_volume: float = _OC4["displaced_volume"]
    """Displaced volume at rest (m^3), HydroDyn PtfmVol0."""
    rho: float = RHO_WATER
    """Water density (kg/m^3)."""
    g: float = GRAVITY
    """Gravitational acceleration (m/s^2)."""
    columns: tuple[Column, ...] = field(default=None)  # type: ignore[assignment]
    """Offset columns holding the dampers, body frame relative to the CG."""

    def __post_init__(self):
        for name in ("m1", "J1", "Lz", "Lx", "L_mass0", "L_inter0", "rho", "g", "water_depth",
                     "hub_height"):
            check_positive(name, getattr(self, name))
        check_positive("J_damper", self.J_damper, allow_zero=True)
        if self.columns is None:
            # Columns 2 and 4 share x = +Lx (the two downwind OC4 columns, y = +-25 m);
            # column 3 is the upwind column at x = -2 Lx.
            cols = (Column("2", self.Lx, self.Lz),
                    Column("3", -2.0 * self.Lx, self.Lz),
                    Column("4", self.Lx, self.Lz))
            object.__setattr__(self, "columns", cols)
        if not math.isclose(self.Lz, self.column_top_z - self.zG, rel_tol=1e-3):
            raise ValueError(
                f"Lz = {self.Lz} m must equal column_top_z - zG = {self.column_top_z - self.zG} m")

    @property
    def hub_lever(self) -> float:
        """Body-frame height of the hub above the CG, ``hub_height - zG`` (m)."""
        return self.hub_height - self.zG

    def hub_load(self, F_hub: float, theta1: float):
        """Generalised load about the CG (F_x N, F_z N, M_y N m) of a horizontal fore-aft
        force ``F_hub`` (N, +x downwind) at the hub on the exact pose: the hub sits at
        body-frame (0, hub_lever), i.e. at ``hub_lever (sin theta1, cos theta1)`` from the
        CG, so ``M_y = hub_lever cos(theta1) F_hub``."""
        return (F_hub, 0.0, self.hub_lever * math.cos(theta1) * F_hub)

    def hub_motion(self, x1, theta1, x1_d, theta1_d):
        """Fore-aft position (m) and velocity (m/s) of the hub on the exact pose
        (:mod:`floatdamp.mechanics.outputs`)."""
        out = platform_outputs(x1, 0.0, theta1, x1_d, 0.0, theta1_d, 0.0, 0.0, 0.0, 0.0,
                               self.hub_lever, 0.0, self.g, 0.0, 0.0, 0.0)
        return out[0], out[1]

    def damper_mass(self, mass_ratio: float) -> float:
        """One column's damper mass ``mu m1 / 3`` (kg): the three dampers share the total
        damper mass ``mu m1``."""
        return float(mass_ratio) * self.m1 / 3.0

    @property
    def weight(self) -> float:
        """System weight m1 g (N)."""
        return self.m1 * self.g

    def pitch_gravity_stiffness(self) -> float:
        """Gravity contribution to pitch restoring, -m1 g zG (N m/rad).

        Positive for a CG below the still-water line. WAMIT ``.hst`` (and Capytaine with a
        body whose CG is put at the reference point) give the buoyancy and water-plane terms
        only; the body's weight enters here, once.
        """
        return -self.m1 * self.g * self.zG


OC4 = Platform()
"""The study's platform: OC4 DeepCwind with the NREL 5 MW turbine (Table 1)."""


# ---------------------------------------------------------------- tower and rotor-nacelle
# The structure above the tower base, for the tower-base bending moment (an internal load:
# m1, J1 and zG above already include it; nothing here enters the dynamics). The numbers
# and their sources are the [tower] and [[rna]] tables of PLATFORM_FILE: the OC4 tower
# (Robertson et al. 2014) with the OC3-Hywind taper (Jonkman 2010), distributed by the taper
# and scaled to the OC4 tower mass, and the NREL 5 MW rotor-nacelle assembly (Jonkman et al.
# 2009).
_TOWER = platform_data()["tower"]
#: Tower base (platform top) and tower top (yaw bearing) heights above the SWL (m).
TOWER_BASE_HEIGHT = _TOWER["base_height"]
TOWER_TOP_HEIGHT = _TOWER["top_height"]
#: Tower mass (kg).
TOWER_MASS = _TOWER["mass"]
#: Tower outer diameter and wall thickness at its base and top (m).
TOWER_DIAMETER = tuple(_TOWER["diameter"])
TOWER_WALL = tuple(_TOWER["wall"])
#: Rotor-nacelle assembly as (name, mass kg, x m downwind of the tower axis, height m above
#: the SWL, pitch inertia about its own CM kg m^2).
RNA_MASSES = tuple((r["name"], r["mass"], r["x"], r["z"], r["pitch_inertia"])
                   for r in platform_data()["rna"])


@dataclass(frozen=True)
class TowerTop:
    """Mass properties of the rigid structure above the tower base (tower plus rotor-nacelle
    assembly), in the body frame about the tower base B on the platform centreline.

    Attributes:
        mass: total mass m_u (kg).
        Sx: first moment sum m X about B, X downwind (kg m).
        Sz: first moment sum m (Z - Z_B) about B, up the tower (kg m).
        J_B: pitch inertia about B, own inertias included (kg m^2).
    """

    mass: float
    Sx: float
    Sz: float
    J_B: float


def tower_top() -> TowerTop:
    """The OC4 tower and NREL 5 MW rotor-nacelle assembly above the tower base (module data).

    The tower's mass per length is rho pi (D - t) t with D, t linear in the height (a
    quadratic), integrated exactly by 3-point Gauss-Legendre and scaled to TOWER_MASS; the tower is a
    line mass on its axis (its sections' own pitch inertia, 0.03 % of J_B, left out)."""
    length = TOWER_TOP_HEIGHT - TOWER_BASE_HEIGHT
    nodes = (-math.sqrt(0.6), 0.0, math.sqrt(0.6))
    weights = (5.0 / 9.0, 8.0 / 9.0, 5.0 / 9.0)
    m = s1 = s2 = 0.0
    for xi, wi in zip(nodes, weights):
        f = 0.5 * (xi + 1.0)
        h = f * length
        d = TOWER_DIAMETER[0] + f * (TOWER_DIAMETER[1] - TOWER_DIAMETER[0])
        t = TOWER_WALL[0] + f * (TOWER_WALL[1] - TOWER_WALL[0])
        mu = (d - t) * t * wi * 0.5 * length  # the density cancels in the scaling
        m, s1, s2 = m + mu, s1 + mu * h, s2 + mu * h * h
    scale = TOWER_MASS / m
    mass, Sx, Sz, J = TOWER_MASS, 0.0, s1 * scale, s2 * scale
    for _, mi, x, z, Ji in RNA_MASSES:
        zr = z - TOWER_BASE_HEIGHT
        mass, Sx, Sz, J = mass + mi, Sx + mi * x, Sz + mi * zr, J + mi * (x * x + zr * zr) + Ji
    return TowerTop(mass, Sx, Sz, J)


TOWER_TOP = tower_top()
"""Tower plus rotor-nacelle assembly above the tower base (:func:`tower_top`)."""


def output_arguments(platform: Platform, q, qd, qdd, F_hub: float) -> tuple:
    """The arguments of :mod:`floatdamp.mechanics.outputs`' closed forms."""
    tt = TOWER_TOP
    return (*q[:3], *qd[:3], *qdd[:3], F_hub, platform.hub_lever,
            TOWER_BASE_HEIGHT - platform.zG, platform.g, tt.Sx, tt.Sz, tt.J_B)


def tower_base_moment(platform: Platform, q, qd, qdd, F_hub: float) -> float:
    """Tower-base fore-aft bending moment (N m) on the exact pose, positive tilting the tower
    downwind: the closed form of :mod:`floatdamp.mechanics.outputs` with the data of
    :data:`TOWER_TOP`; ``q, qd, qdd`` the CG's surge, heave, pitch and their rates and
    accelerations (first three entries used). At rest M = g Sx (-1.42e6 N m)."""
    return platform_outputs(*output_arguments(platform, q, qd, qdd, F_hub))[2]


def tower_base_moment_linear(platform: Platform, q, qdd, F_hub: float) -> float:
    """:func:`tower_base_moment` linearised about rest (the linear model's output)."""
    return platform_outputs_linear(*output_arguments(platform, q, (0.0, 0.0, 0.0), qdd,
                                                      F_hub))[2]
