"""Dampers tuned for the sea: the ``sea`` objective, stroke constraints, scatter diagrams and
the heave-pitch Pareto front.

Objective of one damper set over sea states ``s`` (Hs, Tp, gamma, probability ``p_s``)::

    J = sum_s p_s (w_heave sigma_heave,s / sigma_heave,s^0 + w_pitch sigma_pitch,s / sigma_pitch,s^0)
        / sum_s p_s (w_heave + w_pitch)

with ``sigma`` the standard deviations of :mod:`floatdamp.dynamics.spectral` and ``sigma^0``
the baseline's (so J = 1 for no effect and each term is a fraction of the baseline). The
optimiser is the pattern search of :mod:`floatdamp.harness.design.optimize` in the same log bounds.

Stroke constraint (``max_stroke``, m): the most probable largest stroke of every column in
every sea state over three hours, ``sigma_s sqrt(2 ln(10800 s / T_z))`` with the stroke's
zero-crossing period ``T_z = 2 pi sqrt(m0 / m2)`` (narrow-band Gaussian peaks), must not exceed
it. Pattern search handles it by the extreme barrier (an infeasible point costs +inf), so
every point the search accepts is feasible.

Each evaluation integrates on a frequency grid built around its own model's poles
(:func:`floatdamp.dynamics.spectral.frequency_grid`); a search runs on a coarse level of it
(:data:`GRID_LEVELS`), is refined from its optimum on the next level and the result is
evaluated on the level the sea's response converged at (the reported objective and standard
deviations). A search stops after :data:`MAX_EVALUATIONS` evaluations (all phases and
relinearisations together) at its best point, and reports progress every
:data:`PROGRESS_SECONDS` when asked.

Baseline: ``sigma^0`` is :func:`sea_response` of the baseline, the computation of
``floatdamp sea --config baseline`` (with drag: linearised at the baseline's own response),
computed once per sea state and never re-linearised at a damper.

Drag (``oc4``): its equivalent linearisation is computed for the baseline and held fixed
during the coarse search; the refining search is then repeated with the drag linearised at
the optimum's own response, until the objective changes by less than
:data:`DRAG_OUTER_TOL` (relative).
"""
from __future__ import annotations

import csv
import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from floatdamp.dynamics.model import SemisubModel, TUNABLES, model_options
from floatdamp.dynamics.spectral import (DragElements, frequency_grid, model_poles,
                                         pole_nodes, response_power, sea_response,
                                         trapezoid_weights)
from floatdamp.errors import FloatdampInputError, check_range
from floatdamp.hydrodynamics.hydro import as_table
from floatdamp.hydrodynamics.waves import JONSWAP_GAMMA, jonswap
from floatdamp.platform import OC4

THREE_HOURS = 10800.0
DRAG_OUTER_TOL = 1e-3
#: Evaluations of one sea optimisation, all searches together (the TID's two phases take
#: up to 10,000; each drag relinearisation repeats them): beyond it the search stops at its
#: best point and the result says so (``budget_exhausted``).
MAX_EVALUATIONS = 20000
#: Grid levels of a search relative to the level its sea's baseline converged at
#: (:func:`sea_response`, at least 2): the search on a quarter of it (but see
#: :data:`SEARCH_MIN_POINTS`; J within about 1e-4 of
#: the converged one, nearly the same bias at every damper: the optimum barely moves), then
#: refined from its optimum on half of it (J within 2e-5; with drag, linearised at the
#: optimum), and the result evaluated on the converged grid.
GRID_LEVELS = {"search": 0.25, "refine": 0.5, "converged": 1.0}
#: Fewest frequencies of a search's coarse grid (the baseline's): on fewer, J's grid error
#: varies with the damper enough to send the search crawling along the TID's flat ridge
#: (paper model, 294 frequencies: 6,300 evaluations against 2,500 on 558); such a search
#: runs on the refine level.
SEARCH_MIN_POINTS = 500
#: Initial mesh (decades) of the refining searches: the optimum moves by a few percent at
#: most between grids or drag linearisations, and the mesh still expands if it moves further.
REFINE_MESH = 0.05
#: Evaluations of each phase of a refining search: the TID's ridge is flat (J changes by
#: 1e-5 along it), where a search would crawl for thousands of evaluations.
REFINE_EVALS = 500
#: Evaluations of the TID's first search phase (log coordinates) before its tuning-coordinate
#: phase (floatdamp.harness.design.optimize.search): it only has to reach the ridge. Measured (Hs 2 m, Tp
#: 10 s, mu 0.05): 1,000 instead of 2,000 gives the objective within 2.4e-5 (paper) and
#: 3e-6 (oc4, lower) with a fifth fewer evaluations; the ridge is flat (k from 1.1 to 1.8
#: kN/m in the paper model at equal J to 2e-5).
TID_RIDGE_EVALS = 1000
#: Seconds between progress lines of a search.
PROGRESS_SECONDS = 10.0


@dataclass(frozen=True)
class SeaState:
    hs: float
    tp: float
    gamma: float = JONSWAP_GAMMA
    probability: float = 1.0
    #: where the user gave it, for messages: "--hs 2 --tp 12" or "scatter.csv:3"
    source: str = field(default="", compare=False)

    @property
    def label(self) -> str:
        return self.source or f"--hs {self.hs:g} --tp {self.tp:g} --gamma {self.gamma:g}"


def read_scatter(path) -> list[SeaState]:
    """Sea states of a CSV with the columns ``hs``, ``tp``, ``probability`` (and optionally
    ``gamma``); probabilities are normalised to sum to 1."""
    path = Path(path)
    if not path.is_file():
        raise FloatdampInputError("--scatter", str(path), "a CSV file with columns hs, tp, "
                                  "probability")
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows or not {"hs", "tp", "probability"} <= set(rows[0]):
        raise FloatdampInputError("--scatter", str(path), "a CSV with the columns hs, tp, "
                                  "probability (gamma optional)")
    states = []
    for i, r in enumerate(rows, 2):
        try:
            st = SeaState(float(r["hs"]), float(r["tp"]),
                          float(r.get("gamma") or JONSWAP_GAMMA), float(r["probability"]),
                          source=f"--scatter {path}:{i}")
        except ValueError:
            raise FloatdampInputError("--scatter", f"{path}:{i}", "numbers in hs, tp, "
                                      "probability") from None
        check_range(f"--scatter {path}:{i} probability", st.probability, 0.0, math.inf)
        states.append(st)
    total = sum(s.probability for s in states)
    if not total > 0:
        raise FloatdampInputError("--scatter", str(path), "probabilities with a positive sum")
    return [SeaState(s.hs, s.tp, s.gamma, s.probability / total, s.source) for s in states]


#: Points of the fixed grid on which a sea state's drag excitation is tabulated (and
#: interpolated linearly to each model's grid: smooth in omega, 2e-6 relative error).
DRAG_LOAD_POINTS = 4001


class _SeaCase:
    """One sea state's fixed data: band, grid level, drag linearisation, from the converged
    :func:`sea_response` ``res`` of the model the drag is linearised at. Every model gets
    its own grid (:func:`frequency_grid` around its poles, at ``level``, see
    :data:`GRID_LEVELS`): a damper's poles move with its values, and a grid fixed for one
    model misses another's resonances."""

    def __init__(self, state: SeaState, table, options, platform, res, level: float):
        self.state = state
        self.table, self.platform = table, platform
        self.band = tuple(res["band_rad_s"])
        self.level = level
        self.B_eq = np.array(res["equivalent_damping"])
        self.drag_load = None
        if res["drag_iterations"]:  # the converged linearisation's drag excitation
            c = np.asarray(res["element_coefficients"], float)
            wd = np.union1d(np.linspace(*self.band, DRAG_LOAD_POINTS), table.omega[
                (table.omega > self.band[0]) & (table.omega < self.band[1])])
            self.drag_load = (wd, DragElements(wd, platform).linear(c)[1])
        self.drag = bool(options.get("drag"))
        self._fixed = None  # (poles, frequencies, load) of the baseline: see fix_grid()

    def _load(self, w):
        load = self.table.excitation(w, self.platform)
        if self.drag_load is not None:
            wd, F = self.drag_load
            load = load + np.column_stack([np.interp(w, wd, F[:, i].real)
                                           + 1j * np.interp(w, wd, F[:, i].imag)
                                           for i in range(3)])
        return load

    def fix_grid(self, baseline) -> None:
        """The grid every model shares: around the poles of ``baseline`` (the platform
        without dampers, with this case's drag damping), computed once per case."""
        lam = model_poles(baseline)
        w = frequency_grid(self.band, lam, self.table.omega, self.level)[0]
        self._fixed = (lam, w, self._load(w))

    def power(self, model):
        """(frequencies, spectrum times quadrature weights, output names, |y|^2) of
        ``model`` on the grid of :meth:`fix_grid` plus the points of its own poles that
        differ from the baseline's (the damper's and the platform modes it moves): the
        fixed part is the same array every time, so its load and the radiation memory's
        kernel on it are computed once."""
        lam = model_poles(model)
        lam0, w0, load0 = self._fixed
        # a pole within a tenth of its half-width of a baseline pole is resolved already
        near = np.abs(lam[:, None] - lam0[None, :]) <= 0.1 * np.abs(lam0.real)[None, :]
        extra = np.setdiff1d(pole_nodes(self.band, lam[~near.any(axis=1)], self.level), w0)
        names, p0 = response_power(model, w0, load0)
        w, pw = w0, p0
        if extra.size:
            _, p1 = response_power(model, extra, self._load(extra))
            w = np.concatenate([w0, extra])
            order = np.argsort(w, kind="stable")
            w, pw = w[order], np.concatenate([p0, p1])[order]
        st = self.state
        return w, jonswap(w, st.hs, st.tp, st.gamma) * trapezoid_weights(w), names, pw


def _stds(model: SemisubModel, case: _SeaCase) -> dict:
    """Standard deviations and 3-hour most probable maximum strokes of one model in one sea."""
    w, weight, names, power = case.power(model)
    m0 = power.T @ weight
    out = {nm: float(math.sqrt(v)) for nm, v in zip(names, m0)}
    for i, nm in enumerate(names):
        if nm.startswith("stroke_"):
            m2 = float((power[:, i] * w ** 2) @ weight)
            tz = 2 * math.pi * math.sqrt(m0[i] / m2) if m2 > 0 else THREE_HOURS
            n = max(THREE_HOURS / tz, math.e)
            out[nm.replace("_m", "_max_m")] = math.sqrt(m0[i]) * math.sqrt(2 * math.log(n))
    return out


class SeaObjective:
    """``J(params)`` of one configuration and mass ratio over sea states (module docstring).

    Args:
        config: ``"tmd"`` or ``"tid"``.
        states: the :class:`SeaState` list (probabilities summing to 1).
        weights: ``{"heave": w, "pitch": w}`` (>= 0, not both 0).
        options: SemisubModel options (the ``--model`` preset), drag linearised as stated.
        max_stroke: stroke limit (m) or None.
        budget: evaluations after which every new point costs +inf (the searches then stop
            at their best point within a few polls); ``exhausted`` says it happened.
        progress: None or a callable given a progress line every :data:`PROGRESS_SECONDS`.
    """

    def __init__(self, config: str, mass_ratio: float, states, weights=None, options=None,
                 hydro=None, max_stroke: float | None = None, platform=OC4,
                 budget: int | None = None, progress=None):
        self.config = config
        self.mass_ratio = mass_ratio
        self.states = list(states)
        self.weights = dict(weights or {"heave": 1.0, "pitch": 1.0})
        w = list(self.weights.values())
        if not all(math.isfinite(v) and v >= 0 for v in w) or max(w) <= 0:
            raise FloatdampInputError("--weights", self.weights, "heave=W,pitch=W with finite "
                                      "W >= 0, not both 0")
        # J uses the weights relative to the largest: the same J, no overflow at 1e308
        self._w = {k: v / max(w) for k, v in self.weights.items()}
        for s in self.states:
            if not s.hs > 0:
                raise FloatdampInputError(
                    s.label if s.source else "--hs", s.hs, "> 0 m: a calm sea has no motion "
                    "for a damper to reduce (the objective is a fraction of the baseline's)")
        self.options = dict(options or {})
        self.table = as_table(hydro)
        self.platform = platform
        self.max_stroke = max_stroke
        self.evaluations = 0
        self.budget = budget
        self.exhausted = False
        self.progress = progress
        self.best = math.inf
        self._t0 = self._last = time.monotonic()
        # The baseline of every reduction: `floatdamp sea --config baseline`'s computation
        # (its drag linearised at its own response), once; never re-linearised at a damper.
        self.baseline_results = [self.converged("baseline", {}, s) for s in self.states]
        self.baseline = [r["std"] for r in self.baseline_results]
        self.linearise_at(None)

    def converged(self, config, params, state: SeaState) -> dict:
        """:func:`sea_response` of ``config`` with ``params`` in ``state`` (the grid doubled
        until converged, drag linearised at this model's own response), refusals named by
        the sea state as the user gave it."""
        kw = dict(params, mass_ratio=self.mass_ratio) if config != "baseline" else {}
        try:
            return sea_response(config, hs=state.hs, tp=state.tp, gamma=state.gamma,
                                hydro=self.table, platform=self.platform, **kw,
                                **self.options)
        except FloatdampInputError as exc:
            if exc.field != "sea state":
                raise
            raise FloatdampInputError(state.label, exc.value, exc.allowed) from None

    def linearise_at(self, params, level: str = "search") -> None:
        """(Re)build the sea cases with the drag linearised for the baseline (None) or for
        the damper ``params`` (their converged :func:`sea_response`), on the grid ``level``
        of :data:`GRID_LEVELS` (relative to the level that result converged at). The baseline standard deviations stay
        those of :attr:`baseline_results`."""
        results = (self.baseline_results if params is None else
                   [self.converged(self.config, params, s) for s in self.states])
        self.cases = [_SeaCase(s, self.table, self.options, self.platform, r,
                               GRID_LEVELS[level] * r["grid_level"])
                      for s, r in zip(self.states, results)]
        base = self._model("baseline", {})
        for c in self.cases:  # the baseline's poles, once per case
            c.fix_grid(self._with_case_drag(base, c))
            if level == "search" and len(c._fixed[1]) < SEARCH_MIN_POINTS:
                c.level *= 2  # too few frequencies to locate the optimum: the refine level
                c.fix_grid(self._with_case_drag(base, c))

    def _model(self, config, params, B_eq=None):
        opts = {k: v for k, v in self.options.items() if k != "drag"}
        kw = dict(params)
        if config != "baseline":
            kw["mass_ratio"] = self.mass_ratio
        return SemisubModel(config, linearized=True, hydro=self.table, platform=self.platform,
                            extra_damping=B_eq, **kw, **opts)

    def _with_case_drag(self, model, case):
        if not case.drag:
            return model
        return self._model(model.config, model.damper, case.B_eq)

    def evaluate(self, params) -> list[dict]:
        """Per sea state the standard deviations (and stroke maxima) of ``params``."""
        out = []
        for case in self.cases:
            model = self._model(self.config, params, case.B_eq if case.drag else None)
            out.append(_stds(model, case))
        return out

    def feasible(self, stds: list[dict]) -> bool:
        if self.max_stroke is None:
            return True
        return all(v <= self.max_stroke for st in stds for k, v in st.items()
                   if k.endswith("_max_m"))

    def value(self, stds: list[dict]) -> float:
        wsum = sum(self._w.values())
        J = 0.0
        for st, base, case in zip(stds, self.baseline, self.cases):
            term = sum(w * st[f"{dof}_{'m' if dof == 'heave' else 'deg'}"]
                       / base[f"{dof}_{'m' if dof == 'heave' else 'deg'}"]
                       for dof, w in self._w.items() if w > 0)
            J += case.state.probability * term / wsum
        return J

    def __call__(self, params) -> float:
        if self.budget is not None and self.evaluations >= self.budget:
            self.exhausted = True
            return math.inf
        self.evaluations += 1
        try:
            stds = self.evaluate(params)
        except (FloatdampInputError, np.linalg.LinAlgError):
            return math.inf
        J = self.value(stds) if self.feasible(stds) else math.inf  # extreme barrier
        self.best = min(self.best, J)
        now = time.monotonic()
        if self.progress is not None and now - self._last >= PROGRESS_SECONDS:
            self._last = now
            self.progress(f"floatdamp: sea search: {self.evaluations} evaluations"
                          + (f" of at most {self.budget}" if self.budget else "")
                          + f", best objective {self.best:.6g}, {now - self._t0:.0f} s")
        return J


def optimize_sea(config: str, mass_ratio: float, states, *, weights=None, model="oc4",
                 options=None, hydro=None, max_stroke=None, start=None,
                 budget: int | None = MAX_EVALUATIONS, progress=None) -> dict:
    """Pattern-search optimum of :class:`SeaObjective` within ``budget`` evaluations
    (``progress``: see SeaObjective); returns a JSON-able dict."""
    from floatdamp.harness.design.optimize import den_hartog_start, on_bounds, search, search_bounds

    opts = dict(model_options(model), **(options or {}))
    obj = SeaObjective(config, mass_ratio, states, weights, opts, hydro, max_stroke,
                       budget=budget, progress=progress)
    names = TUNABLES[config]
    box = search_bounds(mass_ratio)
    if start is None:
        from floatdamp.dynamics.model import DEFAULT_OMEGA

        tmd = den_hartog_start("pitch", mass_ratio, DEFAULT_OMEGA, hydro)
        start = tmd if config == "tmd" else dict(tmd, b=OC4.damper_mass(mass_ratio), kd=tmd["k"])
    if max_stroke is not None and not math.isfinite(obj(start)):
        # the extreme barrier needs a feasible start: the stiffest, most damped corner
        start = {n: box[n][1] / 1.0001 for n in names}
        if config == "tid":
            start["b"] = box["b"][0] * 1.0001
        if not math.isfinite(obj(start)):
            raise FloatdampInputError("--max-stroke", max_stroke, "a stroke some damper within "
                                      "the search bounds keeps to (none found)")
    # on the coarse grid (GRID_LEVELS)
    best, fbest, _ = search(obj, names, start, box,
                            max_evals=TID_RIDGE_EVALS if config == "tid" else None)
    if config == "tid" and not obj.exhausted:
        # The TID contains the TMD: kd rigid and b at its floor leave k and c acting between
        # the column top and the mass. Searched also from the TMD optimum embedded so, the
        # TID's optimum is never worse than the TMD's (from a decay-tuned start the search
        # can stop on a ridge far from the stiff springs a sea asks for).
        tmd = optimize_sea("tmd", mass_ratio, states, weights=weights, model=model,
                           options=options, hydro=hydro, max_stroke=max_stroke,
                           budget=budget, progress=progress)
        embedded = dict(tmd["parameters"], b=box["b"][0] * 1.0001, kd=box["kd"][1] / 1.0001)
        tmd_evaluations = tmd["evaluations"]
        if math.isfinite(obj(embedded)):
            best2, f2, _ = search(obj, names, embedded, box, max_evals=TID_RIDGE_EVALS)
            if f2 < fbest:
                best, fbest = best2, f2
    else:
        tmd_evaluations = 0
    level_of_search = [c.level for c in obj.cases]
    drag = bool(opts.get("drag"))
    outer = 0
    # refined on the finer grid from the coarse optimum; with drag, its linearisation at
    # the optimum's own response, repeated until the objective settles
    for outer in range(1, 11 if drag else 2):
        if obj.exhausted:
            break
        obj.linearise_at(best if drag else None, level="refine")
        prev = obj(best)
        best2, f2, _ = search(obj, names, best, box, mesh_size=REFINE_MESH,
                              max_evals=REFINE_EVALS, polish_evals=REFINE_EVALS)
        best, fbest = (best2, f2) if f2 <= prev else (best, prev)
        if not drag or abs(prev - fbest) <= DRAG_OUTER_TOL * abs(fbest):
            break
    outer = outer if drag else 0
    search_objective = fbest
    # the optimum on the converged grid (its drag linearised at its own response); a stroke
    # limit broken there by the grid's last digits: refined on that grid
    obj.linearise_at(best, level="converged")
    stds = obj.evaluate(best)
    if not obj.feasible(stds) and not obj.exhausted:
        best, _, _ = search(obj, names, best, box, mesh_size=REFINE_MESH,
                            max_evals=REFINE_EVALS, polish_evals=REFINE_EVALS)
        stds = obj.evaluate(best)
    fbest = obj.value(stds)
    return {"config": config, "mass_ratio": mass_ratio, "objective": fbest,
            "parameters": best, "evaluations": obj.evaluations + tmd_evaluations,
            "on_bound": on_bounds(best, box),
            "bounds": {n: list(box[n]) for n in names}, "weights": obj.weights,
            "budget_exhausted": obj.exhausted, "max_evaluations": budget,
            "max_stroke_m": max_stroke, "drag_relinearisations": outer,
            "search_objective": search_objective,
            "grid_levels": {"search": level_of_search, "verified": [c.level for c in obj.cases]},
            "sea_states": [dict(hs=c.state.hs, tp=c.state.tp, gamma=c.state.gamma,
                                probability=c.state.probability, std=st, baseline_std=b)
                           for c, st, b in zip(obj.cases, stds, obj.baseline)]}


def pareto_front(config: str, mass_ratio: float, state: SeaState, n: int = 9, **kw) -> list[dict]:
    """Optima of ``w heave + (1 - w) pitch`` (each a fraction of the baseline's) for ``n``
    weights from 0 to 1: each row the weight, the parameters (keys with units,
    ``k_N_per_m`` ...), the heave (m) and pitch (deg) standard deviations, the baseline's
    (the same in every row: `floatdamp sea --config baseline`) and the changes against it
    (%)."""
    from floatdamp.harness.results import PARAMETER_KEYS

    rows, start = [], None
    for w in np.linspace(0.0, 1.0, n):
        res = optimize_sea(config, mass_ratio, [state], weights={"heave": w, "pitch": 1 - w},
                           start=start, **kw)
        st, base = res["sea_states"][0]["std"], res["sea_states"][0]["baseline_std"]
        rows.append({"weight_heave": float(w),
                     **{PARAMETER_KEYS[k]: v for k, v in res["parameters"].items()},
                     "heave_std_m": st["heave_m"], "pitch_std_deg": st["pitch_deg"],
                     "baseline_heave_std_m": base["heave_m"],
                     "baseline_pitch_std_deg": base["pitch_deg"],
                     "heave_change_pct": 100.0 * (st["heave_m"] / base["heave_m"] - 1.0),
                     "pitch_change_pct": 100.0 * (st["pitch_deg"] / base["pitch_deg"] - 1.0)})
        start = res["parameters"]
    return rows


#: Smallest span of each axis of the Pareto figure, as a fraction of the baseline's standard
#: deviation: a front 0.004 deg long is drawn as what it is, a small change, not a cliff.
PARETO_MIN_SPAN = 0.05


def _padded(values, min_span):
    """Axis limits holding ``values`` with a margin, at least ``min_span`` wide."""
    lo, hi = min(values), max(values)
    mid, half = 0.5 * (lo + hi), max(0.5 * (hi - lo) * 1.15, 0.5 * min_span)
    return mid - half, mid + half


def pareto_figure(rows, title: str):
    """The Pareto front of :func:`pareto_front` as a matplotlib figure (returned, not
    saved): the change of the heave and pitch standard deviations against the baseline (%,
    the baseline the origin, drawn), each axis at least :data:`PARETO_MIN_SPAN` of the
    baseline wide; the absolute values (m, deg) on the opposite axes; the points coloured by
    the heave weight, whose meaning the colour bar states."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    hb, pb = rows[0]["baseline_heave_std_m"], rows[0]["baseline_pitch_std_deg"]
    x = [r["heave_change_pct"] for r in rows]
    y = [r["pitch_change_pct"] for r in rows]
    w = [r["weight_heave"] for r in rows]
    fig = Figure(figsize=(6.4, 4.8))
    ax = fig.add_subplot()
    ax.plot(x, y, "-", color="0.6", lw=1, zorder=1)
    sc = ax.scatter(x, y, c=w, cmap="viridis", vmin=0, vmax=1, s=28, zorder=2,
                    label="optima of the weighted objective")
    ax.plot([0.0], [0.0], "ks", ms=7, label=f"baseline (no dampers): "
            f"σ$_\\mathrm{{heave}}$ = {hb:.4g} m, σ$_\\mathrm{{pitch}}$ = {pb:.4g} deg", zorder=3)
    # the ends of the front, labelled on their outer sides (w = 0 reduces heave least)
    for r, dx, ha in ((rows[0], 7, "left"), (rows[-1], -7, "right")):
        ax.annotate(f"w = {r['weight_heave']:g}", (r["heave_change_pct"], r["pitch_change_pct"]),
                    fontsize=8, xytext=(dx, 0), textcoords="offset points", ha=ha,
                    va="center")
    span = 100.0 * PARETO_MIN_SPAN
    ax.set_xlim(*_padded(x + [0.0], span))
    ax.set_ylim(*_padded(y + [0.0], span))
    ax.axhline(0.0, color="0.85", lw=0.8, zorder=0)
    ax.axvline(0.0, color="0.85", lw=0.8, zorder=0)
    ax.set_xlabel("change of σ$_\\mathrm{heave}$ against the baseline (%)")
    ax.set_ylabel("change of σ$_\\mathrm{pitch}$ against the baseline (%)")
    top = ax.secondary_xaxis("top", functions=(lambda v: hb * (1 + v / 100.0),
                                               lambda v: 100.0 * (v / hb - 1)))
    top.set_xlabel("σ$_\\mathrm{heave}$ (m)", fontsize=8)
    right = ax.secondary_yaxis("right", functions=(lambda v: pb * (1 + v / 100.0),
                                                   lambda v: 100.0 * (v / pb - 1)))
    right.set_ylabel("σ$_\\mathrm{pitch}$ (deg)", fontsize=8)
    for a in (top, right):
        a.tick_params(labelsize=7)
    bar = fig.colorbar(sc, ax=ax, pad=0.13, fraction=0.05)
    bar.set_label("heave weight w", fontsize=8)
    ax.legend(fontsize=7, loc="best")
    ax.set_title(title, fontsize=9)
    fig.text(0.02, 0.012, "Each point: the damper minimising w σ$_\\mathrm{heave}$/"
             "σ$_\\mathrm{heave,0}$ + (1 − w) σ$_\\mathrm{pitch}$/σ$_\\mathrm{pitch,0}$\n"
             "(index 0: the baseline; w = 0 pitch only, w = 1 heave only)", fontsize=7)
    fig.tight_layout(rect=(0, 0.07, 1, 1))
    return fig


def write_pareto(rows, csv_path, png, title: str) -> None:
    """The front as CSV (every value as Python writes it, exact round trip) and its figure."""
    with open(csv_path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        for r in rows:
            w.writerow({k: repr(v) for k, v in r.items()})
    pareto_figure(rows, title).savefig(png, dpi=130)
