"""Morison viscous drag on the OC4 DeepCwind members (strip theory, quadratic drag only).

Potential flow (:mod:`.hydro`) gives added mass, radiation damping and restoring; this module
adds the one load it cannot give: the quadratic viscous drag of the relative flow past each
member, ``1/2 rho Cd A |u| u``. No Morison added mass or fluid inertia is modelled here
(the potential-flow model has them, as in OpenFAST with ``PropPot = TRUE``).

Sources (one table below, every coefficient with its source):

* [HD] OpenFAST regression-test HydroDyn model of OC4 DeepCwind, ``OpenFAST/r-test``
  ``glue-codes/openfast/5MW_OC4Semi_WSt_WavesWN/NRELOffshrBsline5MW_OC4DeepCwindSemi_HydroDyn.dat``
  at commit 1703d4634d530198168e4b3938c264e4e1bf46f0 (the coefficients are the same at
  37bd368ebd494eca137ae337e16f4f0c0c2d379f and in ``OpenFAST/r-test-5`` 41cffd43): MEMBER
  JOINTS, MEMBER CROSS-SECTION PROPERTIES (PropD), MEMBER-BASED HYDRODYNAMIC COEFFICIENTS
  (MemberCd) and AXIAL COEFFICIENTS (AxCd per JointAxID).
* [MOR] HydroDyn's implementation, ``OpenFAST/openfast`` ``modules/hydrodyn/src/Morison.f90``
  at commit 2895884d2be01862173c88d70f86b358d2f1a50a: transverse drag per unit length
  ``Cd rho R |u_n| u_n`` (line 4062, i.e. ``1/2 rho Cd D``); joint (end-plate) drag
  ``An DragConst |u.An| (u.An)`` with ``An`` the sum of the signed end areas of the members
  meeting at the joint (line 3048) and ``DragConst = AxCd rho / (4 |An|^2)`` (line 3085), used
  for both flow directions with AxFDMod = 0 (line 4742). HydroDyn's end drag therefore has the
  leading factor **1/4**: its ``AxCd = 9.6`` is the ordinary (1/2-convention) coefficient 4.8.
  The same 1/4 was already in HydroDyn before the 2020 Morison rewrite (commit 8558f1b65^).
* [OC4] Robertson et al. 2014, "Definition of the Semisubmersible Floating System for
  Phase II of OC4", NREL/TP-5000-60601: the geometry and the member drag coefficients that
  the HydroDyn model carries (main column 0.56, upper columns 0.61, base columns 0.68,
  pontoons and braces 0.63).

Which faces carry axial drag (as HydroDyn does it). A joint's exposed end area is the signed
sum of the ends meeting there: the bottom of each base column (z = -20 m) is a full disk
pi 12^2 = 452.4 m^2 with AxCd 9.6 (joints 9, 10, 11, AxCoefID 2); the top of each base column
(z = -14 m) is the annulus pi (12^2 - 6^2) = 339.3 m^2, but its joints (3, 5, 7) have
AxCoefID 1, AxCd = 0; the main-column keel (joint 1) and all pontoon and brace ends also have
AxCd = 0. The faces with zero Cd are listed in the table for the record and skipped at
evaluation. (HydroDyn's 6 cm "base column cap" members, joints 9-42, are merged here into the
base columns: same D and Cd.)

Conventions (those of :mod:`floatdamp.platform`):

* Body frame = the platform at rest, origin on the centreline at the still-water line (SWL),
  x downwind, y to port, z up; the table's coordinates are HydroDyn's joint coordinates.
  Positions relative to the system CG are ``r = (X, Y, Z - zG)``.
* Pose ``q = (x1, z1, theta1)`` of the CG (m, m, rad) measured from rest; pitch about +y.
  A body point ``r`` (relative to the CG) is at ``CG + R r`` with
  ``R r = (X cos th + Z sin th,  Y,  -X sin th + Z cos th)`` and the CG at ``(x1, 0, zG + z1)``.
* Velocity of a body point: ``v = (x1' + th' r_z, 0, z1' - th' r_x)`` (``omega = (0, th', 0)``,
  ``r`` rotated); relative flow ``u = u_water - v``.
* Generalised load about the CG: ``(F_x, F_z, M_y)`` with ``M_y = sum(r_z f_x - r_x f_z)``
  (virtual work of the point forces ``f`` for the DOFs ``q``); positive ``M_y`` pitches the
  tower top downwind.

Discretisation and free surface. Every member is cut into ``n = ceil(L / strip_length)`` equal
strips. A strip's drag acts at the centre of its submerged part, with its submerged length:
the instantaneous still-water surface is the plane z = 0 of the inertial frame (no waves yet),
and the part of a strip below it is found exactly from its end heights (so a strip crossing
the surface carries the drag of its wet fraction). The flow velocity is the one at that centre
(midpoint rule). A face carries drag while its centre is below z = 0 (the heave plates never
emerge), with the relative velocity at its centre: lumped, as HydroDyn lumps joint drag. (In
pitch the vertical velocity varies across a 24 m plate; integrating |u|u over the disk instead
would raise the plates' pitch drag by about 20 %; we keep HydroDyn's choice, which the OC4
quadratic damping of Table 4-5 was fitted to.) The symmetric OC4 layout gives no sway force or roll/yaw moment in planar motion;
they are not returned.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import FloatdampInputError, check_positive, check_range
from ..platform import OC4, Platform, platform_data

HD_FILE = platform_data()["sources"]["HD"]
MORISON_F90 = platform_data()["sources"]["MOR"]

#: HydroDyn's end-plate drag has the leading factor 1/4 ([MOR] line 3085); multiply its AxCd
#: by this to get the ordinary 1/2-convention axial drag coefficient.
HYDRODYN_AXCD_TO_HALF_CONVENTION = 0.5


@dataclass(frozen=True)
class Member:
    """A straight circular member for transverse (cross-flow) drag.

    Attributes:
        name: label.
        end_a, end_b: (x, y, z) of the member ends in the body frame about the SWL origin (m).
        diameter: outer diameter D (m).
        cd: transverse drag coefficient (-), force per length ``1/2 rho cd D |u_n| u_n``.
        source: where the geometry and ``cd`` come from.
    """

    name: str
    end_a: tuple[float, float, float]
    end_b: tuple[float, float, float]
    diameter: float
    cd: float
    source: str

    @property
    def length(self) -> float:
        """Member length (m)."""
        return math.dist(self.end_a, self.end_b)


@dataclass(frozen=True)
class Face:
    """A flat end face (end plate) for axial drag ``1/2 rho cd_axial A |u_a| u_a n``.

    Attributes:
        name: label.
        centre: (x, y, z) of the face centre in the body frame about the SWL origin (m).
        normal: unit normal (-); its sign does not matter (the force is even in ``n``).
        area: exposed area A (m^2), a joint's signed sum of member end areas as in HydroDyn.
        cd_axial: axial drag coefficient in the 1/2 convention (-); HydroDyn AxCd times 1/2.
        source: where area and coefficient come from.
    """

    name: str
    centre: tuple[float, float, float]
    normal: tuple[float, float, float]
    area: float
    cd_axial: float
    source: str


# ------------------------------------------------------------------------------------------
# The OC4 DeepCwind table: the [[member]] and [[face]] tables of the platform file, whose
# sources name the [HD] member and joint numbers.
# ------------------------------------------------------------------------------------------
def _oc4_members() -> tuple[Member, ...]:
    return tuple(Member(m["name"], tuple(m["end_a"]), tuple(m["end_b"]), m["diameter"], m["cd"],
                        f"[HD] {HD_FILE} {m['source']}") for m in platform_data()["member"])


def _oc4_faces() -> tuple[Face, ...]:
    faces = []
    for f in platform_data()["face"]:
        area = math.pi * ((f["outer_diameter"] / 2) ** 2 - (f["inner_diameter"] / 2) ** 2)
        note = (f" (x 1/2 for HydroDyn's 1/4 factor, [MOR] {MORISON_F90} l. 3085)"
                if f["hd_axcd"] else "")
        faces.append(Face(f["name"], tuple(f["centre"]), tuple(f["normal"]), area,
                          HYDRODYN_AXCD_TO_HALF_CONVENTION * f["hd_axcd"],
                          f"[HD] {HD_FILE} {f['source']}{note}"))
    return tuple(faces)


#: The OC4 DeepCwind members with transverse drag (geometry and Cd from [HD] / [OC4]).
OC4_MEMBERS: tuple[Member, ...] = _oc4_members()
#: The OC4 DeepCwind end faces with axial drag (coefficients from [HD], convention [MOR]).
OC4_FACES: tuple[Face, ...] = _oc4_faces()


def oc4_member(name: str) -> Member:
    """The OC4 member called ``name`` (see :data:`OC4_MEMBERS`)."""
    for m in OC4_MEMBERS:
        if m.name == name:
            return m
    raise FloatdampInputError("member", name, "one of " + ", ".join(m.name for m in OC4_MEMBERS))


def _triple(field: str, value) -> tuple[float, float, float]:
    try:
        a, b, c = (float(v) for v in value)
    except (TypeError, ValueError):
        raise FloatdampInputError(field, value, "three finite real numbers") from None
    if not (math.isfinite(a) and math.isfinite(b) and math.isfinite(c)):
        raise FloatdampInputError(field, value, "three finite real numbers")
    return a, b, c


class MorisonDrag:
    """Quadratic viscous drag of the OC4 members on the exact pose, as generalised loads.

    The members are cut into strips once, at construction; one evaluation is a few vectorised
    numpy operations over all drag points (strips, then faces with a non-zero axial Cd).

    Args:
        platform: gives the CG height ``zG`` (m) and, by default, the water density.
        strip_length: the longest strip (m), in (0, 5]; default 1 m (HydroDyn's MDivSize).
        rho: water density (kg/m^3); default ``platform.rho`` (1025, the hydro dataset's and
            HydroDyn's WtrDens).
        members, faces: the drag elements; default the OC4 tables :data:`OC4_MEMBERS`,
            :data:`OC4_FACES` (pass a subset to isolate members).

    Attributes:
        n_points: number of drag points (strips + faces with cd_axial > 0).
        n_strips: number of member strips.
        point_member: (n_points,) index into ``members`` (strips) or ``len(members) + j`` (face j).
    """

    def __init__(self, platform: Platform = OC4, strip_length: float = 1.0,
                 rho: float | None = None, members=OC4_MEMBERS, faces=OC4_FACES):
        self.strip_length = check_range("strip_length", strip_length, 0.0, 5.0, lo_open=True)
        self.rho = check_positive("rho", platform.rho if rho is None else rho)
        self.platform = platform
        self.members = tuple(members)
        self.faces = tuple(faces)
        zG = platform.zG
        pa, pb, axis, kt, ka, owner = [], [], [], [], [], []
        for i, m in enumerate(self.members):
            check_positive(f"{m.name}.diameter", m.diameter)
            check_positive(f"{m.name}.cd", m.cd, allow_zero=True)
            a = np.array(m.end_a, float) - (0.0, 0.0, zG)
            b = np.array(m.end_b, float) - (0.0, 0.0, zG)
            length = float(np.linalg.norm(b - a))
            check_positive(f"{m.name}.length", length)
            n = max(1, math.ceil(length / self.strip_length - 1e-9))
            s = np.linspace(0.0, 1.0, n + 1)[:, None]
            ends = a + s * (b - a)
            pa.append(ends[:-1])
            pb.append(ends[1:])
            axis.append(np.repeat(((b - a) / length)[None, :], n, axis=0))
            kt.append(np.full(n, 0.5 * self.rho * m.cd * m.diameter * length / n))
            ka.append(np.zeros(n))
            owner.append(np.full(n, i))
        self.n_strips = int(sum(len(k) for k in kt))
        for j, f in enumerate(self.faces):
            check_positive(f"{f.name}.area", f.area)
            check_positive(f"{f.name}.cd_axial", f.cd_axial, allow_zero=True)
            if f.cd_axial == 0.0:
                continue  # recorded in the table, contributes nothing
            nrm = np.array(f.normal, float)
            nrm /= np.linalg.norm(nrm)
            c = np.array(f.centre, float) - (0.0, 0.0, zG)
            pa.append(c[None, :])
            pb.append(c[None, :])  # zero length: the wet test reduces to "centre below z = 0"
            axis.append(nrm[None, :])
            kt.append(np.zeros(1))
            ka.append(np.array([0.5 * self.rho * f.cd_axial * f.area]))
            owner.append(np.array([len(self.members) + j]))
        if not kt:
            raise FloatdampInputError("members, faces", (members, faces), "at least one element")
        pa, pb, axis = (np.vstack(v) for v in (pa, pb, axis))
        n = len(pa)
        # Body-frame arrays relative to the CG. The planar (x, z) parts are stored as 2-row
        # arrays so that a pitch rotation is one 2x2 matrix product: R = [[c, s], [-s, c]].
        self._A = np.ascontiguousarray(pa[:, [0, 2]].T)  # strip start (x, z), m
        self._D = np.ascontiguousarray((pb - pa)[:, [0, 2]].T)  # start -> end (x, z), m
        self._T = np.ascontiguousarray(axis[:, [0, 2]].T)  # unit axis / normal (x, z)
        self._AD = np.hstack([self._A, self._D])  # for the end heights in one product
        self._ay, self._dy, self._ty = pa[:, 1].copy(), (pb - pa)[:, 1].copy(), axis[:, 1].copy()
        self._kt = np.concatenate(kt)
        self._ka = np.concatenate(ka)
        self._n = n
        self._faces = slice(self.n_strips, n)  # axial drag only on these rows
        self.point_member = np.concatenate(owner)
        self.n_points = int(n)
        self._zG = zG

    # ------------------------------------------------------------------ geometry
    def strip_table(self) -> dict[str, np.ndarray]:
        """The precomputed drag points, one row each: the single source for other back ends
        (e.g. a C array generated for the native FMU).

        Returns a dict of arrays (n_points,) or (n_points, 3):
        ``end_a`` (m, body frame relative to the CG), ``delta`` (end_b - end_a, m; zero for
        faces), ``axis`` (unit member axis or face normal), ``k_transverse``
        (``1/2 rho Cd D ds``, N s^2/m^2), ``k_axial`` (``1/2 rho Cd_ax A``, N s^2/m^2).
        """
        return {
            "end_a": np.column_stack([self._A[0], self._ay, self._A[1]]),
            "delta": np.column_stack([self._D[0], self._dy, self._D[1]]),
            "axis": np.column_stack([self._T[0], self._ty, self._T[1]]),
            "k_transverse": self._kt.copy(),
            "k_axial": self._ka.copy(),
        }

    def _geometry(self, z1: float, R: np.ndarray):
        """Wet fraction (n,), the parameter ``sc`` (n,) of each wet centre along its strip,
        and the rotated (x, z) offsets (2, n) of the wet centres from the CG."""
        n = self._n
        h = R[1] @ self._AD  # inertial heights (relative to the CG) of the starts, then deltas
        za = (self._zG + z1) + h[:n]  # start heights above still water
        dzi = h[n:]
        zlo = np.minimum(za, za + dzi)
        # submerged fraction of the strip (exact for a straight strip and a flat surface);
        # a zero-length face: 1 if its centre is below water, else 0
        frac = np.minimum(np.maximum(-zlo / np.maximum(np.abs(dzi), 1e-12), 0.0), 1.0)
        # the wet part starts at the lower end: its centre along a -> b
        sc = np.where(dzi >= 0.0, 0.5 * frac, 1.0 - 0.5 * frac)
        XZ = R @ (self._A + sc * self._D)
        return frac, sc, XZ

    def rest_elements(self) -> dict[str, np.ndarray]:
        """The drag elements at rest split into flow directions, for linearisations.

        A strip drags across its axis ``t``: in the transverse basis ``p1 = t x e_y / |.|``
        (in the x-z plane), ``p2 = t x p1`` (``p1 = e_x``, ``p2 = e_z`` for an axis along y),
        the planar flow ``u = (u_x, 0, u_z)`` has the components ``d_k . u`` with ``d_k`` the
        (x, z) part of ``p_k`` (not unit when ``t`` leans out of the plane; dropped when zero),
        and the in-plane force of direction k is ``B_k (d_k . u) d_k``. A face drags along its
        normal. One row per (point, direction).

        Returns a dict: ``xz`` (m, 2) offsets of the wet centres from the CG (m),
        ``direction`` (m, 2) the (x, z) vectors ``d_k``, ``k`` (m,) quadratic coefficient
        times the wet fraction (N s^2/m^2), ``point`` (m,) row of :meth:`strip_points`.
        """
        frac, _, XZ = self._geometry(0.0, self._rotation(0.0))
        rows, dirs, ks = [], [], []
        for i in range(self._n):
            t = np.array([self._T[0, i], self._ty[i], self._T[1, i]])
            if i >= self.n_strips:  # a face: axial drag along its normal
                cand = [t]
                k = self._ka[i]
            else:
                p1 = np.cross(t, (0.0, 1.0, 0.0))
                if np.linalg.norm(p1) < 1e-12:
                    cand = [np.array([1.0, 0.0, 0.0]), np.array([0.0, 0.0, 1.0])]
                else:
                    p1 /= np.linalg.norm(p1)
                    cand = [p1, np.cross(t, p1)]
                k = self._kt[i]
            for p in cand:
                d = (p[0], p[2])
                if math.hypot(*d) > 1e-9 and k * frac[i] > 0.0:
                    rows.append(i), dirs.append(d), ks.append(k * frac[i])
        rows = np.array(rows, int)
        return {"xz": XZ[:, rows].T.copy(), "direction": np.array(dirs, float),
                "k": np.array(ks, float), "point": rows}

    @staticmethod
    def _rotation(th: float) -> np.ndarray:
        c, s = math.cos(th), math.sin(th)
        return np.array([[c, s], [-s, c]])

    def strip_points(self, q) -> np.ndarray:
        """Inertial positions (n_points, 3) in m of the drag points on pose ``q``.

        Rows: strips (member by member), then faces with a non-zero axial Cd. A strip's point
        is the centre of its submerged part (its geometric centre when fully wet); this is
        where ``force`` evaluates the water velocity. Frame: x downwind, y, z up, origin on
        the centreline at still water (the CG is at ``(x1, 0, zG + z1)``).
        """
        x1, z1, th = _triple("q", q)
        _, sc, XZ = self._geometry(z1, self._rotation(th))
        return np.column_stack([x1 + XZ[0], self._ay + sc * self._dy, self._zG + z1 + XZ[1]])

    # ------------------------------------------------------------------ loads
    def _point_loads(self, q, qd, water_velocity):
        """Rotated offsets XZ (2, n), forces F (2, n) in x and z, and sway forces (n,)."""
        _, z1, th = _triple("q", q)
        u1, w1, om = _triple("qd", qd)
        R = self._rotation(th)
        frac, _, XZ = self._geometry(z1, R)
        # relative flow u = u_water - v_point, v_point = (x1' + th' r_z, 0, z1' - th' r_x):
        # (x, z) part -(v_cg + om J XZ) with J = [[0, 1], [-1, 0]]
        U = np.array([[-u1], [-w1]]) - np.array([[0.0, om], [-om, 0.0]]) @ XZ
        T = R @ self._T  # inertial member axes / face normals (x, z)
        ty = self._ty
        ua = (U * T).sum(axis=0)
        if water_velocity is None:  # still water: no sway flow
            uny = -ua * ty
        else:
            wv = np.asarray(water_velocity, dtype=float)
            if wv.shape != (self.n_points, 3) or not np.all(np.isfinite(wv)):
                raise FloatdampInputError("water_velocity", f"array of shape {wv.shape}",
                                          f"finite values of shape ({self.n_points}, 3) "
                                          "at strip_points(q), or None for still water")
            U = U + wv[:, [0, 2]].T
            uy = wv[:, 1]
            ua = (U * T).sum(axis=0) + uy * ty
            uny = uy - ua * ty
        Un = U - ua * T
        # transverse: kt |u_n| u_n; axial (faces only): ka |u_a| u_a t; times the wet fraction
        gt = (self._kt * frac) * np.sqrt((Un * Un).sum(axis=0) + uny * uny)
        F = gt * Un
        fy = gt * uny
        f = self._faces
        ga = self._ka[f] * frac[f] * np.abs(ua[f]) * ua[f]
        F[:, f] += ga * T[:, f]
        fy[f] += ga * ty[f]
        return XZ, F, fy

    def force(self, q, qd, water_velocity=None) -> np.ndarray:
        """Generalised drag load about the CG, ``(F_x N, F_z N, M_y N m)``, shape (3,).

        Args:
            q: pose ``(x1 m, z1 m, theta1 rad)`` of the CG from rest (exact, not linearised).
            qd: its rate ``(x1' m/s, z1' m/s, theta1' rad/s)``.
            water_velocity: None (still water) or (n_points, 3) water velocity in m/s at
                :meth:`strip_points` ``(q)``.
        """
        XZ, F, _ = self._point_loads(q, qd, water_velocity)
        Fx, Fz = F.sum(axis=1)
        return np.array([Fx, Fz, XZ[1] @ F[0] - XZ[0] @ F[1]])

    def point_forces(self, q, qd, water_velocity=None) -> np.ndarray:
        """Inertial drag force on every drag point, (n_points, 3) in N (same rows as
        :meth:`strip_points`)."""
        _, F, fy = self._point_loads(q, qd, water_velocity)
        return np.column_stack([F[0], fy, F[1]])

    def quadratic_coefficient(self, dof: int, q=(0.0, 0.0, 0.0)) -> float:
        """Diagonal quadratic drag coefficient ``-Q_i / (v |v|)`` of DOF ``dof`` (0 surge,
        1 heave, 2 pitch) about the CG at pose ``q``, still water: N s^2/m^2 or
        N m s^2/rad^2. Exact for rigid-body motion in one DOF (the load is homogeneous of
        degree 2 in the velocity)."""
        if dof not in (0, 1, 2):
            raise FloatdampInputError("dof", dof, "0 (surge), 1 (heave) or 2 (pitch)")
        qd = np.zeros(3)
        qd[dof] = 1.0
        return float(-self.force(q, qd)[dof])
