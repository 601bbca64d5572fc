"""Damper networks as data: elements (spring, dashpot, inerter) between named nodes.

Each offset column carries one copy of the network. Nodes other than ``"top"`` move along
the column axis; node ``n`` has the coordinate ``L_n``, its distance down from the column top
(``L_top = 0``), and a rest value given by a platform field. Elements between nodes a and b
contribute, with the stretch ``s = (L_b - L_a) - (L_b0 - L_a0)`` along the axis:

* spring ``p``:  potential ``1/2 p s^2``;
* dashpot ``p``: Rayleigh dissipation ``1/2 p s'^2``;
* inerter ``p``: kinetic energy ``1/2 p s'^2`` (the relative axial motion of its terminals).

The node ``"mass"`` is the damper mass, ``m_i = mu m1 / 3`` with pitch inertia
``J_damper``; it moves with exact rigid-body kinematics of the platform. Other nodes are
massless. The equations follow from these energies alone (:mod:`floatdamp.mechanics.derive`),
so a new network needs no new equation by hand.

A network is declared in a TOML file (:func:`load_network`; the format is in README,
"Damper networks"); the built-in TMD and TID are such files, in ``floatdamp/data/networks``.
A loaded network is registered under its name (:func:`register`), so that every function
that takes a configuration name takes it.
"""
from __future__ import annotations

import math
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from ..errors import FloatdampInputError

ELEMENT_KINDS = ("spring", "dashpot", "inerter")
#: SI unit of each element kind's parameter.
KIND_UNITS = {"spring": "N/m", "dashpot": "N s/m", "inerter": "kg"}
#: Names a network's parameters cannot take: the platform's symbols and the mass ratio.
RESERVED_PARAMETERS = ("m1", "J1", "J_damper", "m_damper", "Lx", "Lz", "L_mass0",
                       "L_inter0", "zP", "mass_ratio")
BUILTIN_DIR = Path(__file__).resolve().parent.parent / "data" / "networks"
_NAME = re.compile(r"^[a-z][a-z0-9_]{0,39}$")
_IDENTIFIER = re.compile(r"^[A-Za-z][A-Za-z0-9_]{0,39}$")


@dataclass(frozen=True)
class Node:
    """A point on the column axis.

    Attributes:
        name: node label; ``"top"`` is reserved for the column top (fixed to the platform).
        rest: name of the :class:`~floatdamp.platform.Platform` field that gives the rest
            distance below the column top (m); it enters the kinematics of the mass only.
        has_mass: True for the damper mass node.
    """

    name: str
    rest: str
    has_mass: bool = False


@dataclass(frozen=True)
class Element:
    """A two-terminal mechanical element along the column axis.

    Attributes:
        kind: ``"spring"`` (N/m), ``"dashpot"`` (N s/m) or ``"inerter"`` (kg).
        a, b: terminal node names (``"top"`` or a :class:`Node` name).
        parameter: name of the tunable value (shared by all three columns).
    """

    kind: str
    a: str
    b: str
    parameter: str

    def __post_init__(self):
        if self.kind not in ELEMENT_KINDS:
            raise ValueError(f"element kind {self.kind!r} is not one of "
                             + " | ".join(ELEMENT_KINDS))


@dataclass(frozen=True)
class Parameter:
    """A tunable value of a network: unit, default, and the optimiser's search bounds."""

    name: str
    unit: str
    default: float
    lower: float
    upper: float
    description: str = ""


@dataclass(frozen=True)
class DamperNetwork:
    """One column's damper: nodes and elements. ``parameters`` lists the tunables in the
    order the optimiser searches them (their first appearance in ``elements``)."""

    name: str
    nodes: tuple[Node, ...]
    elements: tuple[Element, ...]
    specs: tuple[Parameter, ...] = ()
    source: str = field(default="", compare=False)

    def __post_init__(self):
        names = {n.name for n in self.nodes}
        if "top" in names:
            raise ValueError("node name 'top' is reserved for the column top")
        for e in self.elements:
            for t in (e.a, e.b):
                if t != "top" and t not in names:
                    raise ValueError(f"element {e} refers to unknown node {t!r}")
        if sum(n.has_mass for n in self.nodes) != 1:
            raise ValueError("a damper network needs exactly one mass node")

    @property
    def parameters(self) -> tuple[str, ...]:
        seen = []
        for e in self.elements:
            if e.parameter not in seen:
                seen.append(e.parameter)
        return tuple(seen)

    @property
    def spec(self) -> dict[str, Parameter]:
        return {p.name: p for p in self.specs}

    def elements_at(self, node: str) -> tuple[Element, ...]:
        return tuple(e for e in self.elements if node in (e.a, e.b))

    def kind_of(self, parameter: str) -> str:
        """The element kind that ``parameter`` sets."""
        return next(e.kind for e in self.elements if e.parameter == parameter)

    @property
    def massless_nodes(self) -> tuple[str, ...]:
        return tuple(n.name for n in self.nodes if not n.has_mass)

    def sole_inertance(self, parameter: str) -> bool:
        """True if ``parameter`` is an inerter that gives a massless node its only inertia:
        at 0 the mass matrix is singular, so the value must be > 0."""
        for node in self.massless_nodes:
            inerters = {e.parameter for e in self.elements_at(node) if e.kind == "inerter"}
            if inerters == {parameter}:
                return True
        return False

    def fmu_model_name(self) -> str:
        """``Semisub<Name in CamelCase>`` (the built-ins keep their acronyms)."""
        if self.name in BUILTIN_FMU_NAMES:
            return BUILTIN_FMU_NAMES[self.name]
        return "Semisub" + "".join(w[:1].upper() + w[1:] for w in self.name.split("_") if w)

    def structure(self) -> tuple:
        """The topology with the parameter names: equal for networks whose equations are
        the same up to the names of their massless nodes."""
        order = {"top": "top", "mass": "mass"}
        for i, n in enumerate(self.massless_nodes):
            order[n] = f"node{i}"
        return tuple((e.kind, order[e.a], order[e.b], e.parameter) for e in self.elements)


# ---------------------------------------------------------------------- files
class NetworkFileError(FloatdampInputError):
    """A network file that cannot be a physical network: one line naming what is wrong."""

    def __init__(self, path, what: str):
        self.field, self.value, self.allowed = "--network", str(path), what
        ValueError.__init__(self, f"network file {path}: {what}")


def _number(path, where: str, table: dict, key: str) -> float:
    if key not in table:
        raise NetworkFileError(path, f"{where} has no {key!r}"
                               + (" bound" if key in ("lower", "upper") else ""))
    v = table[key]
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise NetworkFileError(path, f"{where}.{key} = {v!r} is not a finite number")
    return float(v)


def _only_keys(path, where: str, table, allowed: tuple[str, ...]) -> None:
    if not isinstance(table, dict):
        raise NetworkFileError(path, f"{where} is not a table")
    for key in table:
        if key not in allowed:
            raise NetworkFileError(path, f"{where} has unknown key {key!r} (allowed: "
                                   + ", ".join(allowed) + ")")


def parse_network(text: str, path="<string>") -> DamperNetwork:
    """The network declared by the TOML ``text`` (``path`` names it in errors); refuses a
    network that is not physical with one line naming the problem."""
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise NetworkFileError(path, f"not valid TOML ({exc})") from None
    _only_keys(path, "the file", doc, ("name", "description", "element", "parameter"))
    name = doc.get("name")
    if not isinstance(name, str) or not _NAME.match(name) or name == "baseline":
        raise NetworkFileError(path, f"name = {name!r} must be a lower-case identifier "
                               "(a-z, 0-9, _; at most 40 characters; not 'baseline')")
    raw_elements = doc.get("element")
    if not isinstance(raw_elements, list) or not raw_elements:
        raise NetworkFileError(path, "no [[element]] tables: a network needs at least one")
    raw_params = doc.get("parameter", {})
    _only_keys(path, "[parameter]", raw_params, tuple(raw_params))
    elements, nodes = [], []
    for i, el in enumerate(raw_elements, 1):
        where = f"element {i}"
        _only_keys(path, where, el, ("type", "from", "to", "parameter"))
        for key in ("type", "from", "to", "parameter"):
            if not isinstance(el.get(key), str):
                raise NetworkFileError(path, f"{where} has no {key!r} (a string)")
        kind, a, b, p = el["type"], el["from"], el["to"], el["parameter"]
        if kind not in ELEMENT_KINDS:
            raise NetworkFileError(path, f"{where} has unknown type {kind!r} (allowed: "
                                   + " | ".join(ELEMENT_KINDS) + ")")
        for node in (a, b):
            if not _IDENTIFIER.match(node):
                raise NetworkFileError(path, f"{where} names node {node!r}: a node is an "
                                       "identifier (letters, digits, _)")
            if node not in ("top", *nodes):
                nodes.append(node)
        if a == b:
            raise NetworkFileError(path, f"{where} ({kind}) joins node {a!r} to itself")
        if p not in raw_params:
            raise NetworkFileError(path, f"{where} uses parameter {p!r}, which has no "
                                   f"[parameter.{p}] table")
        elements.append(Element(kind, a, b, p))
    if "mass" not in nodes:
        raise NetworkFileError(path, "no element reaches node 'mass' (the damper mass)")
    specs = []
    for p, table in raw_params.items():
        where = f"[parameter.{p}]"
        _only_keys(path, where, table, ("unit", "default", "lower", "upper", "description"))
        kinds = {e.kind for e in elements if e.parameter == p}
        if not kinds:
            raise NetworkFileError(path, f"{where} is used by no element")
        if len(kinds) > 1:
            raise NetworkFileError(path, f"{where} is used by elements of different types "
                                   f"({', '.join(sorted(kinds))})")
        if not _IDENTIFIER.match(p) or p in RESERVED_PARAMETERS:
            raise NetworkFileError(path, f"{where}: the name {p!r} is reserved or not an "
                                   "identifier (reserved: " + ", ".join(RESERVED_PARAMETERS)
                                   + ")")
        kind = kinds.pop()
        # results name a parameter by its name and unit: a file's k is a spring too
        builtin_kind = next((n.kind_of(p) for n in globals().get("NETWORKS", {}).values()
                             if p in n.parameters), None)
        if builtin_kind is not None and builtin_kind != kind:
            raise NetworkFileError(path, f"{where}: {p!r} names a built-in {builtin_kind} "
                                   f"parameter, here a {kind}; rename it")
        unit = table.get("unit", KIND_UNITS[kind])
        if " ".join(str(unit).replace(".", " ").split()) != KIND_UNITS[kind]:
            raise NetworkFileError(path, f"{where}.unit = {unit!r}: a {kind} takes "
                                   f"{KIND_UNITS[kind]!r}")
        lo, hi = _number(path, where, table, "lower"), _number(path, where, table, "upper")
        if not 0 < lo < hi:
            raise NetworkFileError(path, f"{where} bounds [{lo:g}, {hi:g}]: need "
                                   "0 < lower < upper (the search runs in log space)")
        default = _number(path, where, table, "default")
        if not lo <= default <= hi:
            raise NetworkFileError(path, f"{where}.default = {default:g} outside its bounds "
                                   f"[{lo:g}, {hi:g}]")
        specs.append(Parameter(p, KIND_UNITS[kind], default, lo, hi,
                               str(table.get("description", ""))))
    order = ["mass"] + [n for n in nodes if n != "mass"]
    net = DamperNetwork(
        name=name,
        nodes=tuple(Node(n, "L_mass0" if n == "mass" else "L_inter0", n == "mass")
                    for n in order),
        elements=tuple(elements),
        specs=tuple(sorted(specs, key=lambda s: [e.parameter for e in elements].index(
            s.name))),
        source=str(path))
    _check_physical(net, path)
    return net


def _check_physical(net: DamperNetwork, path) -> None:
    """Every node reaches the column top; every massless node has inertance and a path to
    a stiffness (else its coordinate drifts or its mass matrix row is zero)."""
    def reach(start, through_top: bool):
        seen, todo, kinds = {start}, [start], set()
        while todo:
            n = todo.pop()
            if n == "top" and not through_top and n != start:
                continue
            for e in net.elements_at(n):
                kinds.add(e.kind)
                other = e.b if e.a == n else e.a
                if other not in seen:
                    seen.add(other)
                    todo.append(other)
        return seen, kinds

    for node in net.nodes:
        seen, _ = reach(node.name, True)
        if "top" not in seen:
            raise NetworkFileError(path, f"node {node.name!r} has no path to the column top "
                                   "('top'): it would float free")
    for node in net.massless_nodes:
        _, kinds = reach(node, False)
        if "spring" not in kinds:
            raise NetworkFileError(path, f"massless node {node!r} has no path to a stiffness "
                                   "(a spring): its position drifts freely")
        if not any(e.kind == "inerter" for e in net.elements_at(node)):
            raise NetworkFileError(path, f"massless node {node!r} carries no inerter: a node "
                                   "without inertance is a first-order state, which the "
                                   "second-order engine does not take (add an inerter, or "
                                   "join the node's elements)")


def load_network(path) -> DamperNetwork:
    """Read, check and register the network file at ``path``."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise NetworkFileError(path, f"cannot be read ({getattr(exc, 'strerror', None) or exc})"
                               ) from None
    net = parse_network(text, path)
    return register(net)


# ---------------------------------------------------------------------- registry
#: The built-in configurations' FMU model names (their acronyms kept).
BUILTIN_FMU_NAMES = {"baseline": "SemisubBaseline", "tmd": "SemisubTMD", "tid": "SemisubTID"}
TMD = parse_network((BUILTIN_DIR / "tmd.toml").read_text(encoding="utf-8"),
                    BUILTIN_DIR / "tmd.toml")
"""Tuned mass damper: the mass hangs from the column top by a spring k and a dashpot c."""
TID = parse_network((BUILTIN_DIR / "tid.toml").read_text(encoding="utf-8"),
                    BUILTIN_DIR / "tid.toml")
"""Tuned inerter damper: spring k to the top; in parallel, a spring kd to an intermediate
point that connects to the top through a dashpot c and an inerter b in parallel."""

NETWORKS = {"tmd": TMD, "tid": TID}
#: the built-in configurations: the bare platform and the built-in networks (every other
#: module takes them from here)
CONFIGS = ("baseline", *NETWORKS)
_REGISTERED: dict[str, DamperNetwork] = {}


def register(net: DamperNetwork) -> DamperNetwork:
    """Make ``net`` known by its name. A built-in name or an earlier registration with the
    same name must declare the same network."""
    known = NETWORKS.get(net.name) or _REGISTERED.get(net.name)
    if known is not None and (known.structure() != net.structure()
                              or known.specs != net.specs):
        raise NetworkFileError(net.source or net.name, f"name {net.name!r} is taken by "
                               f"{'a built-in' if net.name in NETWORKS else 'another'} "
                               "network with other elements or parameters; rename it")
    if net.name not in NETWORKS:
        _REGISTERED[net.name] = net
    return known or net


def network(config: str) -> DamperNetwork | None:
    """The network of a configuration name (None for the baseline)."""
    if config == "baseline":
        return None
    if config in NETWORKS:
        return NETWORKS[config]
    if config in _REGISTERED:
        return _REGISTERED[config]
    raise FloatdampInputError("config", config, "one of " + ", ".join(known_configs())
                              + " (or a network loaded from a file)")


def known_configs() -> tuple[str, ...]:
    return CONFIGS + tuple(_REGISTERED)


def tunables(config: str) -> tuple[str, ...]:
    """The tunable parameter names of ``config``, in optimiser order."""
    net = network(config)
    return () if net is None else net.parameters


def defaults(config: str) -> dict[str, float]:
    net = network(config)
    return {} if net is None else {p.name: p.default for p in net.specs}


def unit_of(parameter: str) -> str:
    """The unit of a parameter name in the built-in or registered networks."""
    for net in (*NETWORKS.values(), *_REGISTERED.values()):
        if parameter in net.spec:
            return net.spec[parameter].unit
    raise KeyError(parameter)


def builtin_equivalent(net: DamperNetwork) -> tuple[str, dict[str, str]] | None:
    """``(name, {built-in parameter: net's parameter})`` when ``net`` has a built-in's
    elements between the same nodes (up to the names of its massless nodes and parameters,
    the direction and order of its elements), else None."""
    from itertools import permutations

    def keyed(n: DamperNetwork, rename: dict) -> dict | None:
        out = {}
        for e in n.elements:
            key = (e.kind, frozenset((rename.get(e.a, e.a), rename.get(e.b, e.b))))
            if key in out:
                return None  # parallel elements of one kind: no one-to-one parameters
            out[key] = e.parameter
        return out

    for name, ref in NETWORKS.items():
        ref_keys = keyed(ref, {})
        if len(ref.massless_nodes) != len(net.massless_nodes) or ref_keys is None:
            continue
        for perm in permutations(ref.massless_nodes):
            mine = keyed(net, dict(zip(net.massless_nodes, perm)))
            if mine is not None and mine.keys() == ref_keys.keys():
                rename = {ref_keys[k]: mine[k] for k in ref_keys}
                if len(set(rename.values())) == len(rename) and len(rename) == len(
                        net.parameters):
                    return name, rename
    return None


def main_spring(config: str) -> str | None:
    """The spring that tunes the damper: from the column top to the mass (the TMD's and
    TID's k), else the network's first spring."""
    net = network(config)
    springs = [] if net is None else [e for e in net.elements if e.kind == "spring"]
    for e in springs:
        if {e.a, e.b} == {"top", "mass"}:
            return e.parameter
    return springs[0].parameter if springs else None


def fingerprint(config: str) -> str:
    """What a built FMU takes from its network: elements and parameters ("" for the
    baseline), for build caches."""
    net = network(config)
    return "" if net is None else repr((net.structure(), net.specs))


def tag_suffix(config: str) -> str:
    """Appended to the build tag of a network file's FMU (letters and digits): an FMU built
    from an earlier version of the file is not current."""
    import hashlib

    if config in CONFIGS:
        return ""
    return "n" + hashlib.sha256(fingerprint(config).encode()).hexdigest()[:8]
