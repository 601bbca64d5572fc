"""Equations of motion by Euler-Lagrange, derived once with sympy from a damper network.

Generalised coordinates ``q = (x1, z1, theta1, l_1, ..., l_m)``: the CG surge, heave and pitch
(:mod:`floatdamp.platform` conventions) and, for every network node and column (columns
2, 3, 4, nodes in network order), the node's stroke ``l = L - L0`` along its column (m,
positive down the column). For the TMD that is (L2, L3, L4); for the TID (L2..L4, L5..L7).

With ``T(q, q')``, ``U(q)`` and the Rayleigh function ``R(q')`` built from the network,

    d/dt(dL/dq') - dL/dq + dR/dq' = Q,    L = T - U,

is written as ``M(q) q'' = f(q, q') + Q`` with ``M = d2T/dq'2`` and
``f = dT/dq - (d/dq (dT/dq')) q' - dU/dq - dR/dq'``. ``Q`` (hydrodynamics and external loads
about the CG) acts on the first three coordinates and is added by :mod:`floatdamp.dynamics.model`.

The platform body (mass ``m1``, pitch inertia ``J1`` about its own CG) has its CG at
body-frame ``(0, zP)`` from the system CG the coordinates refer to; ``zP = 0`` in the
study. Assumptions, as in the study: the damper masses' weight is balanced by the spring preload at
rest and left out of ``U`` (the hydrostatics carry the system weight); the dampers act along
the column axis only; the inerter stores ``1/2 b s'^2`` of its terminals' axial relative
velocity.
"""
from __future__ import annotations

import functools
from dataclasses import dataclass

import sympy as sp

from .networks import DamperNetwork, network as network_of

#: Platform and damper parameters, in the order of the generated code's parameter vector.
PARAMETERS = ("m1", "J1", "J_damper", "m_damper", "Lx", "Lz", "L_mass0", "L_inter0",
              "k", "c", "b", "kd", "zP")
COLUMN_NAMES = ("2", "3", "4")


def parameter_names(network: DamperNetwork | None) -> tuple[str, ...]:
    """The generated code's parameter vector: :data:`PARAMETERS`, then the parameters of
    ``network`` that it does not hold (a network file's own names)."""
    extra = () if network is None else tuple(p for p in network.parameters
                                             if p not in PARAMETERS)
    return PARAMETERS + extra


def column_tops(Lx, Lz):
    """Body-frame (X, Z) of the column tops relative to the CG: 2 and 4 share x = +Lx."""
    return ((Lx, Lz), (-2 * Lx, Lz), (Lx, Lz))


@dataclass
class Derivation:
    """Symbolic equations of one configuration.

    Attributes:
        config: ``"baseline"``, ``"tmd"`` or ``"tid"``.
        q, qd, qdd: generalised coordinates, velocities, accelerations (sympy symbols).
        params: parameter symbols, in :data:`PARAMETERS` order.
        coordinate_names: human names of ``q``.
        T, U, R: kinetic energy, potential energy, Rayleigh function.
        M: mass matrix (n, n); f: force vector (n,) (see module docstring).
        M0, C0, K0: linearisation about rest, ``M0 q'' + C0 q' + K0 q = Q``.
        top_force: per column, the axial force the network puts on the column top (N,
            positive pulling the top down the column, i.e. the network in tension).
        stroke: per column, the mass node's stroke (m).
    """

    config: str
    q: list
    qd: list
    qdd: list
    params: list
    coordinate_names: list
    T: sp.Expr
    U: sp.Expr
    R: sp.Expr
    M: sp.Matrix
    f: sp.Matrix
    M0: sp.Matrix
    C0: sp.Matrix
    K0: sp.Matrix
    top_force: list
    stroke: list

    @property
    def n(self) -> int:
        return len(self.q)


def derive(config: str | DamperNetwork) -> Derivation:
    """Derive the equations of motion of ``config``: ``"baseline"``, a name in NETWORKS, or
    any :class:`~floatdamp.mechanics.networks.DamperNetwork` (a new topology needs nothing else).

    Derived once per network in a process (a few seconds of sympy each): the derivation is a
    function of the network's structure alone, and the result is shared (do not modify it)."""
    if isinstance(config, DamperNetwork):
        return _derive(config, config.name)
    return _derive(network_of(config), config)


@functools.lru_cache(maxsize=16)
def _derive(network: DamperNetwork | None, config: str) -> Derivation:
    names_p = parameter_names(network)
    P = {name: sp.Symbol(name, real=True) for name in names_p}
    x1, z1, th = sp.symbols("x1 z1 theta1", real=True)
    q = [x1, z1, th]
    names = ["x1", "z1", "theta1"]
    node_coord = {}
    if network is not None:
        counter = 2
        for node in network.nodes:
            for col in range(3):
                s = sp.Symbol(f"l{counter}", real=True)
                node_coord[(node.name, col)] = s
                q.append(s)
                names.append(f"L{counter}")
                counter += 1
    qd = [sp.Symbol(f"{s.name}_d", real=True) for s in q]
    qdd = [sp.Symbol(f"{s.name}_dd", real=True) for s in q]
    vel = dict(zip(q, qd))

    def dt(expr):  # total time derivative of an expression in q
        return sum(sp.diff(expr, s) * vel[s] for s in q)

    # platform body: mass m1 with its own CG at body-frame (0, zP) from the system CG
    # (zP = 0 unless dampers replace ballast, see floatdamp.dynamics.model), inertia J1 about it
    xb = x1 + P["zP"] * sp.sin(th)
    zb_p = z1 + P["zP"] * sp.cos(th)
    T = sp.Rational(1, 2) * P["m1"] * (dt(xb) ** 2 + dt(zb_p) ** 2)
    J_total = P["J1"] + (3 * P["J_damper"] if network is not None else 0)
    T += sp.Rational(1, 2) * J_total * qd[2] ** 2
    U = sp.Integer(0)
    R = sp.Integer(0)
    top_force, stroke = [], []
    if network is not None:
        rest = {"top": sp.Integer(0)}
        rest.update({n.name: P[n.rest] for n in network.nodes})
        for col, (X, Z) in enumerate(column_tops(P["Lx"], P["Lz"])):
            coord = {"top": sp.Integer(0)}
            coord.update({n.name: node_coord[(n.name, col)] for n in network.nodes})
            for node in network.nodes:
                if node.has_mass:
                    zb = Z - (rest[node.name] + coord[node.name])  # body-frame z of the mass
                    xm = x1 + X * sp.cos(th) + zb * sp.sin(th)
                    zm = z1 - X * sp.sin(th) + zb * sp.cos(th)
                    T += sp.Rational(1, 2) * P["m_damper"] * (dt(xm) ** 2 + dt(zm) ** 2)
                    stroke.append(coord[node.name])
            force = sp.Integer(0)
            for e in network.elements:
                s = coord[e.b] - coord[e.a]  # stretch (deviation from rest)
                p = P[e.parameter]
                if e.kind == "spring":
                    U += sp.Rational(1, 2) * p * s ** 2
                    f_e = p * s
                elif e.kind == "dashpot":
                    R += sp.Rational(1, 2) * p * dt(s) ** 2
                    f_e = p * dt(s)
                else:
                    T += sp.Rational(1, 2) * p * dt(s) ** 2
                    f_e = p * sum(sp.diff(s, v) * a for v, a in zip(q, qdd))
                if "top" in (e.a, e.b):
                    force += f_e if e.a == "top" else -f_e
            top_force.append(force)
    T = sp.expand(T)
    M = sp.Matrix([[sp.diff(T, a, b) for b in qd] for a in qd])
    M = M.applyfunc(sp.simplify)
    dTdqd = [sp.diff(T, v) for v in qd]
    f = []
    for i, qi in enumerate(q):
        # d/dt(dT/dq'_i) minus its q'' part
        conv = sum(sp.diff(dTdqd[i], s) * vel[s] for s in q)
        fi = sp.diff(T, qi) - conv - sp.diff(U, qi) - sp.diff(R, qd[i])
        f.append(sp.simplify(sp.expand(fi)))
    f = sp.Matrix(f)
    rest_subs = {s: 0 for s in q + qd}
    M0 = M.subs(rest_subs)
    K0 = -f.jacobian(q).subs(rest_subs)
    C0 = -f.jacobian(qd).subs(rest_subs)
    M0, C0, K0 = (X.applyfunc(sp.simplify) for X in (M0, C0, K0))
    return Derivation(config, q, qd, qdd, [P[n] for n in names_p], names, T, U, R, M,
                      f, M0, C0, K0, top_force, stroke)
