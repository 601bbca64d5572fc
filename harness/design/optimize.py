"""Optimal damper parameters for one cell (configuration, test, mass ratio, frequency).

The search runs in log10-parameter space inside the bounds of :func:`search_bounds` (wide
for the spring, dashpot and series spring; the inerter bounded by a physical inertance
ratio) by generalised pattern search. Starting points:

* TMD: Den Hartog's tuning to the baseline mode that the test excites, with the effective
  mass ratio ``sum_i m_d u_i^2 / m_mode`` (``u_i`` the column-top vertical motion in the
  mode shape), ``f = 1/(1+mu)``, ``zeta = sqrt(3 mu / (8 (1+mu)^3))``;
* TID: the TMD optimum of the same cell with the smallest inerter and a stiff series spring
  (the TID contains the TMD in the limit b -> 0, kd -> inf), and a second start with a
  unit-ratio inerter, probed with 1,500 evaluations and continued only if it leads; the
  better optimum is kept. Each search is followed by a pattern search in tuning
  coordinates (see :func:`search`).

A second, global optimiser (scipy's differential evolution over the same box) cross-checks
the result: it must not find a better optimum.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from floatdamp.dynamics.model import SemisubModel, TUNABLES, options_need_nonlinear
from floatdamp.errors import FloatdampInputError
from floatdamp.mechanics.networks import NETWORKS, builtin_equivalent, network
from floatdamp.platform import OC4
from floatdamp.harness.design.patternsearch import pattern_search

#: The built-in networks' search box (SI, from their files): several decades around any
#: plausible tuning.
BOUNDS = {p.name: (p.lower, p.upper) for net in NETWORKS.values() for p in net.specs}
#: Largest inertance of one column's inerter relative to that column's damper mass m_d.
#: Built inerters reach a specific inertance (inertance / device mass) of the order of 100
#: (above 90 for the rack-and-pinion prototype of Madhamshetty and Manimala, Machines 6(3)
#: 32, 2018). A device weighing a tenth of the damper mass or less (it rides on the column
#: top and adds to the structure) thus gives about 10 m_d at most: the bound taken here.
#: Far above it the device outweighs the damper mass it serves, and the optimum is a TMD
#: in disguise (the inerter locks its branch: the 1e9 kg optima of the wide box).
INERTANCE_RATIO_MAX = 10.0

MESH_TOL = 1e-4  # in log10 units: 0.02 % in the parameter
INITIAL_MESH = 0.5  # decades
#: An optimum within this many decades of a bound is reported as on the bound: four final
#: mesh steps (0.09 % in the parameter), the search's resolution next to a bound, where
#: polls outside it are rejected (two per phase; the TID's tuning-coordinate phase moves kd
#: with b, so its kd can sit two steps further).
ON_BOUND_DECADES = 4 * MESH_TOL
#: The cross-check agrees when it finds no optimum lower by more than this (relative): 0.01 %
#: of the RMS, a thousandth of a percentage point of reduction. The TID landscape is flat
#: along its ridge (and at mu = 0.01 in pitch the TID barely differs from the TMD), so two
#: optimisers stop at different points of equal RMS to about 1e-5.
AGREEMENT = 1e-4


def search_bounds(mass_ratio: float, platform=OC4, config: str | None = None) -> dict:
    """The search box ``{name: (lo, hi)}`` (SI) of a cell with this mass ratio: the bounds
    of ``config``'s network file (default: the built-ins', :data:`BOUNDS`), every inerter's
    upper bound at most ``INERTANCE_RATIO_MAX * m_d`` (``m_d = mass_ratio * m1 / 3``, one
    column's damper mass) and its lower bound at most a thousandth of that."""
    nets = NETWORKS.values() if config is None else [network(config)]
    box, m_d = {}, platform.damper_mass(mass_ratio)
    for net in nets:
        for p in net.specs:
            lo, hi = p.lower, p.upper
            if net.kind_of(p.name) == "inerter":
                hi = min(hi, INERTANCE_RATIO_MAX * m_d)
                lo = min(lo, hi / 1e3)
            box[p.name] = (lo, hi)
    return box


@dataclass
class Optimum:
    """One optimised cell. ``rms`` and ``baseline_rms`` are SI (m or rad)."""

    config: str
    test: str
    mass_ratio: float
    omega: float
    parameters: dict
    rms: float
    baseline_rms: float
    evaluations: int
    backend: str
    cross_check: dict | None = None

    @property
    def reduction_pct(self) -> float:
        return 100.0 * (self.baseline_rms - self.rms) / self.baseline_rms


def den_hartog_start(test: str, mass_ratio: float, omega: float, hydro=None) -> dict:
    """Den Hartog (k, c) for the baseline mode dominated by ``test``'s DOF."""
    base = SemisubModel("baseline", omega=omega, hydro=hydro)
    lin = base.linear()
    periods, _, shapes = lin.modes()
    dof = 1 if test == "heave" else 2
    j = int(np.argmax([abs(shapes[dof, i]) / np.linalg.norm(shapes[:, i] * [1, 1, 20])
                       for i in range(len(periods))]))
    phi = np.real(shapes[:, j] / shapes[dof, j])
    m_mode = float(phi @ lin.M @ phi)
    tmd = SemisubModel("tmd", mass_ratio=mass_ratio, omega=omega, hydro=hydro)
    m_d = tmd.p[tmd.eom.PARAMETERS.index("m_damper")]
    xs = [c.x_top for c in tmd.platform.columns]
    u = [phi[1] - x * phi[2] for x in xs]  # column-top vertical motion per unit mode
    mu = m_d * sum(v * v for v in u) / m_mode
    w = 2 * math.pi / periods[j]
    f = 1.0 / (1.0 + mu)
    zeta = math.sqrt(3 * mu / (8 * (1 + mu) ** 3))
    return {"k": m_d * (f * w) ** 2, "c": 2 * zeta * m_d * f * w}


def _to_log(params, names):
    return np.log10([params[n] for n in names])


def _from_log(z, names):
    return {n: float(10.0 ** v) for n, v in zip(names, z)}


def _clip_start(params, names, box):
    return {n: min(max(params[n], box[n][0] * 1.0001), box[n][1] / 1.0001) for n in names}


def on_bounds(params: dict, box: dict) -> list[str]:
    """Parameters of an optimum that sit on a bound of the search box ``box``, as
    ``"c:lower"``/``"k:upper"`` (see :data:`ON_BOUND_DECADES`): the true optimum may lie
    beyond it."""
    out = []
    for name, value in params.items():
        lo, hi = box[name]
        z = math.log10(value)
        if z - math.log10(lo) <= ON_BOUND_DECADES:
            out.append(f"{name}:lower")
        elif math.log10(hi) - z <= ON_BOUND_DECADES:
            out.append(f"{name}:upper")
    return out


def _in_bounds(params, box) -> bool:
    return all(box[n][0] <= v <= box[n][1] for n, v in params.items())


def search(objective, names, start: dict, box: dict, mesh_tol: float = MESH_TOL,
           max_evals: int | None = None, polish: bool = True,
           mesh_size: float = INITIAL_MESH, polish_evals: int = 8000):
    """Pattern search of ``objective(params)`` in log10 space from ``start`` inside ``box``
    (:func:`search_bounds`).

    For the TID a second pattern search follows from the first one's optimum in tuning
    coordinates ``(log k, log c, log b, log kd/b)``: the optimum lies on a long curved ridge
    along which the inerter branch stays tuned (kd/b fixed), where coordinate polling in
    (b, kd) crawls; in these coordinates the ridge is an axis. Both phases are plain GPS
    with the same mesh rules and the same physical bounds, from ``mesh_size`` decades
    (the second phase within ``polish_evals`` evaluations).
    """
    lo = np.log10([box[n][0] for n in names])
    hi = np.log10([box[n][1] for n in names])
    z0 = _to_log(_clip_start(start, names, box), names)
    tid = "b" in names and "kd" in names
    if max_evals is None:
        # with the tuning-coordinate polish to follow, the first phase only has to reach the
        # ridge: 2,000 evaluations did so in every study cell (same optimum to 7 digits)
        max_evals = 2000 if (tid and polish) else 8000
    res = pattern_search(lambda v: objective(_from_log(v, names)), z0, lo, hi,
                         mesh_size=mesh_size, mesh_tol=mesh_tol, max_evals=max_evals)
    best, fbest, evals = _from_log(res.x, names), res.fun, res.evaluations
    if polish and tid:
        def tuned(v):
            p = dict(zip(names, 10.0 ** v))
            p["kd"] = p["kd"] * p["b"]  # last tuning coordinate is kd / b
            return p

        def fun(v):
            p = tuned(v)
            return objective(p) if _in_bounds(p, box) else math.inf

        zt = np.log10([best[n] for n in names])
        zt[names.index("kd")] -= zt[names.index("b")]
        res = pattern_search(fun, zt, zt - 8, zt + 8, mesh_size=mesh_size,
                             mesh_tol=mesh_tol, max_evals=polish_evals)
        evals += res.evaluations
        if res.fun < fbest:
            best, fbest = tuned(res.x), res.fun
    return best, fbest, evals


def cross_check(objective, names, box: dict, seed: int = 0, maxiter: int = 60) -> dict:
    """Global optimum by differential evolution over the same log10 box."""
    from scipy.optimize import differential_evolution

    bounds = [tuple(np.log10(box[n])) for n in names]
    res = differential_evolution(lambda z: objective(_from_log(z, names)), bounds,
                                 seed=seed, maxiter=maxiter, popsize=12, tol=1e-8,
                                 polish=True, init="sobol")
    return {"optimizer": "scipy.optimize.differential_evolution",
            "parameters": _from_log(res.x, names), "rms": float(res.fun),
            "evaluations": int(res.nfev)}


#: Evaluation budgets of the TID's probe starts (unit-ratio inerter, locked inerter branch).
PROBE_EVALS = (1500, 500)


def _strategy(config, test, mass_ratio, omega, objective, hydro, tmd_start):
    """The full search (starting points, probes, polish) on one objective.
    Returns (parameters, rms, evaluations).

    A network file equivalent to a built-in (the same elements between the same nodes,
    other names) is searched by the built-in's strategy in its own bounds; any other network
    from its declared defaults and, when it has a spring and a dashpot from the column top
    to the mass, also from Den Hartog's tuning of those two."""
    box = search_bounds(mass_ratio, config=config)
    names = TUNABLES[config]
    if config not in NETWORKS:
        same = builtin_equivalent(network(config))
        if same is not None:
            builtin, rename = same  # built-in parameter -> this network's
            back = {v: k for k, v in rename.items()}
            p, fval, n = _builtin_strategy(
                builtin, test, mass_ratio, omega,
                lambda q: objective({rename[k]: v for k, v in q.items()}), hydro,
                None if tmd_start is None else {back.get(k, k): v for k, v in
                                                tmd_start.items()},
                {k: box[v] for k, v in rename.items()})
            return {rename[k]: v for k, v in p.items()}, fval, n
        return _generic_strategy(config, test, mass_ratio, omega, objective, hydro, box)
    return _builtin_strategy(config, test, mass_ratio, omega, objective, hydro, tmd_start,
                             {n: box[n] for n in names})


def _generic_strategy(config, test, mass_ratio, omega, objective, hydro, box):
    net = network(config)
    names = net.parameters
    starts = [{p.name: p.default for p in net.specs}]
    top_mass = {e.kind: e.parameter for e in net.elements if {e.a, e.b} == {"top", "mass"}
                and e.kind in ("spring", "dashpot")}
    if len(top_mass) == 2:
        dh = den_hartog_start(test, mass_ratio, omega, hydro)
        starts.append(dict(starts[0], **{top_mass["spring"]: dh["k"],
                                         top_mass["dashpot"]: dh["c"]}))
    best_p, best_f, evals = None, math.inf, 0
    for s in starts:
        p, fval, n = search(objective, names, s, box)
        evals += n
        if fval < best_f:
            best_p, best_f = p, fval
    return best_p, best_f, evals


def _builtin_strategy(config, test, mass_ratio, omega, objective, hydro, tmd_start, box):
    names = TUNABLES[config]
    if config == "tmd":
        return search(objective, names, den_hartog_start(test, mass_ratio, omega, hydro), box)
    m_d = OC4.damper_mass(mass_ratio)
    # near the TMD limit (tiny inerter, stiff series spring), a unit-ratio inerter, and the
    # other TMD limit: a locked inerter branch (dashpot at its upper bound, the intermediate
    # node moving with the column top), which leaves an undamped TMD of spring k + kd
    starts = [dict(tmd_start, b=box["b"][0], kd=1e4 * tmd_start["k"]),
              dict(tmd_start, b=m_d, kd=tmd_start["k"]),
              dict(tmd_start, c=box["c"][1], b=m_d, kd=1e-3 * tmd_start["k"])]
    best_p, best_f, evals = None, math.inf, 0
    for i, s in enumerate(starts):
        # the later starts are probes: a short search, continued only if it leads
        p, fval, n = search(objective, names, s, box, max_evals=None if i == 0 else
                            PROBE_EVALS[i - 1], polish=i == 0)
        evals += n
        if i > 0 and fval < best_f:
            p, fval, n = search(objective, names, p, box)
            evals += n
        if fval < best_f:
            best_p, best_f = p, fval
    return best_p, best_f, evals


_SURROGATE_CACHE: dict = {}


def surrogate_options(test: str, options: dict, omega: float, hydro=None,
                      backend=None) -> dict:
    """Model options of the linear surrogate of a nonlinear model for one decay test.

    Drag ``sum k |u| u`` is replaced by its equivalent linear damping (stochastic
    linearisation, Gaussian velocity): ``B_eq,i = sqrt(8/pi) sigma_i Bq_i`` per DOF, with
    ``Bq_i`` the diagonal quadratic coefficient about the CG
    (:meth:`~floatdamp.hydrodynamics.drag.MorisonDrag.quadratic_coefficient`) and
    ``sigma_i`` the RMS velocity of the full nonlinear baseline decay of this test, run by
    ``backend`` when it can give the velocities (the FMU and core backends, one C engine),
    else by the core backend. MoorDyn enters by its quasi-static catenary stiffness
    (``linearized=True``).
    """
    key = (test, tuple(sorted((k, str(v)) for k, v in options.items())), omega,
           None if hydro is None else str(hydro), getattr(backend, "name", None))
    if key in _SURROGATE_CACHE:
        return _SURROGATE_CACHE[key]
    from floatdamp.harness.evaluation.backends import CoreBackend

    out = dict(options, linearized=True)
    if options.get("drag"):
        model = SemisubModel("baseline", omega=omega, hydro=hydro, **options)
        if not hasattr(backend, "velocity_rms"):
            backend = CoreBackend(hydro, options)
        sigma = backend.velocity_rms("baseline", test, None, omega)
        Bq = np.array([model.drag_model.quadratic_coefficient(i) for i in range(3)])
        out["extra_damping"] = np.diag(np.sqrt(8.0 / np.pi) * sigma * Bq)
    _SURROGATE_CACHE[key] = out
    return out


def optimize_cell(config: str, test: str, mass_ratio: float, omega: float, backend,
                  *, hydro=None, with_cross_check: bool = False, tmd_start: dict | None = None,
                  baseline_rms: float | None = None) -> Optimum:
    """Optimise one cell with ``backend`` (see :mod:`floatdamp.harness.evaluation.backends`).

    With the ``exact`` backend the whole strategy runs on the closed-form objective. With a
    co-simulation backend (``fmu``, ``native``) the exact optimum is only the starting
    point: a pattern search from there, with the initial mesh of 0.5 decades, evaluates every
    candidate through the FMU and stops at the same mesh tolerance, so the optimum is the
    FMU's own (the two objectives agree to 1e-6; a search through the FMU from scratch would
    cost a thousand times more for the same point). The cross-check always runs on the
    exact objective.

    Models with nonlinear loads (drag, MoorDyn: the ``oc4`` model) have no closed form. The
    search then runs on the exact objective of their linearisation (:func:`surrogate_options`:
    Cummins radiation kept, MoorDyn by its catenary stiffness, drag by its equivalent linear
    damping for this decay), and the optimum is evaluated once in the full nonlinear model
    by ``backend``: the reported RMS and reduction are the nonlinear ones.
    """
    from floatdamp.harness.evaluation.backends import ExactBackend

    names = TUNABLES[config]
    box = search_bounds(mass_ratio, config=config)
    options = dict(getattr(backend, "options", {}) or {})
    nonlinear = options_need_nonlinear(options)
    if nonlinear:
        exact = ExactBackend(hydro, surrogate_options(test, options, omega, hydro, backend))
    else:
        exact = backend if backend.name == "exact" else ExactBackend(hydro, options)
    exact_obj = exact.objective(config, test, mass_ratio, omega)
    like = config if config in NETWORKS else (builtin_equivalent(network(config)) or [None])[0]
    if like == "tid" and tmd_start is None:
        tmd_start = _strategy("tmd", test, mass_ratio, omega,
                              exact.objective("tmd", test, mass_ratio, omega), hydro, None)[0]
        if config != "tid":  # in this network's names
            rename = builtin_equivalent(network(config))[1]
            tmd_start = {rename[k]: v for k, v in tmd_start.items()}
    best_p, best_f, evals = _strategy(config, test, mass_ratio, omega, exact_obj, hydro,
                                      tmd_start)
    if nonlinear:
        if backend.name == "exact":
            raise FloatdampInputError("backend", "exact", "core, fmu or native for a model "
                                      "with drag or MoorDyn mooring (no closed form)")
        best_f = backend.rms(config, test, mass_ratio, omega, best_p)
    elif backend.name != "exact":
        best_p, best_f, evals = search(backend.objective(config, test, mass_ratio, omega),
                                       names, best_p, box)
    if baseline_rms is None:
        baseline_rms = backend.rms("baseline", test, None, omega)
    result = Optimum(config, test, mass_ratio, omega, best_p, best_f, baseline_rms, evals,
                     backend.name)
    if with_cross_check:
        result.cross_check = cross_check(exact_obj, names, box)
        result.cross_check["agrees"] = bool(
            result.cross_check["rms"] >= best_f * (1 - AGREEMENT))
    return result
