"""Study report: logarithmic fits, the equal-performance mass table, figures, report.md.

Rows are those of ``study.csv`` (:mod:`floatdamp.harness.study.run`, file units: RMS in m or deg as
``rms_unit`` says). The fit of the RMS reduction over the mass ratio is
``r(mu) = r0 + r1 ln(mu) + r2 ln(mu)^2`` (percent); its coefficients are called r0, r1, r2
so that they do not read as the damper's b and c.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from floatdamp.dynamics.model import options_need_nonlinear
from floatdamp.mechanics.networks import NETWORKS
from floatdamp.platform import OC4
from floatdamp.harness import files as _files
from floatdamp.harness.results import PARAMETER_KEYS, TESTS, model_label, parameters_of
from floatdamp.harness.design.metrics import free_stroke

#: Relative tolerance when matching a row's mass ratio to the run's.
_MU_TOL = 1e-9


def log_fit(mass_ratios, reductions) -> tuple[float, float, float]:
    """Least-squares ``r(mu) = r0 + r1 ln(mu) + r2 ln(mu)^2``; returns (r0, r1, r2) (%).

    With three points the curve interpolates; with two or fewer it is not defined.
    """
    mu = np.asarray(mass_ratios, float)
    r = np.asarray(reductions, float)
    if mu.size < 3:
        raise ValueError("the logarithmic fit needs at least three mass ratios")
    L = np.log(mu)
    X = np.column_stack([np.ones_like(L), L, L * L])
    coef, *_ = np.linalg.lstsq(X, r, rcond=None)
    return tuple(float(v) for v in coef)


def evaluate_fit(coef, mu):
    r0, r1, r2 = coef
    L = np.log(mu)
    return r0 + r1 * L + r2 * L * L


def equal_performance_mass_ratio(coef, target: float, near: float) -> float:
    """Mass ratio at which the fitted curve ``coef`` reaches ``target`` (%): the root of
    ``r2 L^2 + r1 L + (r0 - target) = 0`` in ``L = ln(mu)`` closest to ``ln(near)``."""
    r0, r1, r2 = coef
    if abs(r2) < 1e-15:
        roots = [(target - r0) / r1] if r1 else []
    else:
        disc = r1 * r1 - 4 * r2 * (r0 - target)
        if disc < 0:
            return float("nan")
        roots = [(-r1 + s * math.sqrt(disc)) / (2 * r2) for s in (1, -1)]
    if not roots:
        return float("nan")
    L = min(roots, key=lambda x: abs(x - math.log(near)))
    return float(math.exp(L))


def _series(rows, test, config):
    return sorted((r for r in rows if r["test"] == test and r["config"] == config),
                  key=lambda r: r["mass_ratio"])


def equal_performance_table(rows, m1: float = OC4.m1) -> list[dict]:
    """For each test and TMD mass ratio: the TID mass ratio with the same reduction, from
    the fitted curves, and the damper mass saved (kg). ``extrapolated`` marks a TID mass
    ratio outside the TID mass ratios studied (the fit is then used beyond its data)."""
    out = []
    for test in TESTS:
        tmd, tid = _series(rows, test, "tmd"), _series(rows, test, "tid")
        if len(tmd) < 3 or len(tid) < 3:
            continue
        f_tmd = log_fit([r["mass_ratio"] for r in tmd], [r["reduction_pct"] for r in tmd])
        f_tid = log_fit([r["mass_ratio"] for r in tid], [r["reduction_pct"] for r in tid])
        lo, hi = tid[0]["mass_ratio"], tid[-1]["mass_ratio"]
        for r in tmd:
            mu = r["mass_ratio"]
            target = float(evaluate_fit(f_tmd, mu))
            mu_tid = equal_performance_mass_ratio(f_tid, target, mu)
            inside = lo * (1 - _MU_TOL) <= mu_tid <= hi * (1 + _MU_TOL)
            out.append({"test": test, "tmd_mass_ratio": mu, "reduction_pct": target,
                        "tid_mass_ratio": mu_tid, "mass_saved_kg": (mu - mu_tid) * m1,
                        "extrapolated": not inside})
    return out


# ---------------------------------------------------------------- figures
def _closest(rows, test, config, mu):
    cand = [r for r in rows if r["test"] == test and r["config"] == config]
    return min(cand, key=lambda r: abs(r["mass_ratio"] - mu)) if cand else None


def _trajectory(config, test, row, omega, hydro=None):
    from floatdamp.harness.evaluation.backends import CoreBackend

    if config == "baseline":
        return CoreBackend(hydro).trajectory("baseline", test, None, omega)
    return CoreBackend(hydro).trajectory(config, test, row["mass_ratio"], omega,
                                         parameters_of(row))


def _legend_outside(ax, **kw):
    """Legend to the right of the axes, off the data."""
    return ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0, **kw)


def mass_ratio_ticks(mass_ratios, max_ticks: int = 8, min_gap_decades: float = 0.06):
    """Tick positions on a log mass-ratio axis: the studied values when they are few and
    far enough apart to be read, else every 1, 2, 5 x 10^n inside their span."""
    mus = np.unique(np.asarray(mass_ratios, float))
    if 0 < mus.size <= max_ticks and (mus.size < 2 or
                                      np.min(np.diff(np.log10(mus))) >= min_gap_decades):
        return mus
    lo, hi = mus.min(), mus.max()
    ticks = [m * 10.0 ** e for e in range(int(math.floor(math.log10(lo))) - 1,
                                          int(math.ceil(math.log10(hi))) + 1)
             for m in (1, 2, 5)]
    inside = [t for t in ticks if lo / 1.0001 <= t <= hi * 1.0001]
    return np.array(inside if len(inside) >= 2 else [lo, hi])


def _configs(rows) -> list[str]:
    """The damped configurations of ``rows``: TMD, TID, then network files, in row order."""
    return list(dict.fromkeys(["tmd", "tid"] + [r["config"] for r in rows]))


def _config_colors(rows):
    others = iter(("C2", "C1", "C4", "C5", "C6", "C8", "C9"))
    return [(c, {"tmd": "C0", "tid": "C3"}.get(c) or next(others, "k")) for c in
            _configs(rows)]


def make_figures(rows, out: Path, hydro=None) -> list[str]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import FixedLocator, FuncFormatter, NullLocator

    files = []

    def save(fig, name):
        with _files.atomic_path(out / name) as tmp:
            fig.savefig(tmp, dpi=120, bbox_inches="tight", format="png")
        plt.close(fig)
        files.append(name)

    # 1. heave decay, baseline vs TMD, with a damper stroke
    r = _closest(rows, "heave", "tmd", 0.05)
    if r is not None:
        base = _trajectory("baseline", "heave", r, r["omega_rad_s"], hydro)
        tmd = _trajectory("tmd", "heave", r, r["omega_rad_s"], hydro)
        fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
        ax1.plot(base.t, base.heave, lw=0.8, label="baseline")
        ax1.plot(tmd.t, tmd.heave, lw=0.8, label=rf"TMD, $\mu$ = {r['mass_ratio']:g}")
        ax1.set_ylabel(r"heave $z_1$ (m)")
        _legend_outside(ax1)
        ax1.set_title("Heave free decay (1 m), optimised TMD")
        ax2.plot(tmd.t, tmd.coordinate("L2"), lw=0.8, color="C1")
        ax2.set_ylabel(r"column 2 damper stroke $L_2 - L_{2,0}$ (m)")
        ax2.set_xlabel(r"time $t$ (s)")
        fig.tight_layout()
        save(fig, "fig_heave_decay_tmd.png")
        # 2. objective surface over (k, c) around the optimum
        from floatdamp.dynamics.exact import FreeDecayRMS

        f = FreeDecayRMS("tmd", "heave", mass_ratio=r["mass_ratio"], omega=r["omega_rad_s"],
                         hydro=hydro)
        k0, c0 = r[PARAMETER_KEYS["k"]], r[PARAMETER_KEYS["c"]]
        ks = k0 * np.logspace(-0.6, 0.6, 41)
        cs = c0 * np.logspace(-1.5, 1.5, 41)
        Z = np.array([[f({"k": k, "c": c}) for k in ks] for c in cs])
        fig, ax = plt.subplots(figsize=(7, 5.5))
        cf = ax.contourf(ks, cs, Z, levels=30, cmap="viridis")
        ax.contour(ks, cs, Z, levels=10, colors="k", linewidths=0.4)
        ax.plot(k0, c0, "r*", ms=12, label="pattern-search optimum")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel(r"damper spring $k$ (N/m)")
        ax.set_ylabel(r"damper dashpot $c$ (N s/m)")
        ax.set_title(rf"Heave RMS (m) of the TMD, $\mu$ = {r['mass_ratio']:g}")
        fig.colorbar(cf, ax=ax, label="heave RMS (m)")
        ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.13), frameon=False)
        fig.tight_layout()
        save(fig, "fig_objective_surface_tmd_heave.png")
    # 3. pitch decays at mu = 0.05: baseline, TMD, TID
    r_tmd, r_tid = _closest(rows, "pitch", "tmd", 0.05), _closest(rows, "pitch", "tid", 0.05)
    if r_tmd is not None and r_tid is not None:
        fig, ax = plt.subplots(figsize=(9, 4.5))
        for config, row, label in (("baseline", r_tmd, "baseline"),
                                   ("tmd", r_tmd, rf"TMD, $\mu$ = {r_tmd['mass_ratio']:g}"),
                                   ("tid", r_tid, rf"TID, $\mu$ = {r_tid['mass_ratio']:g}")):
            tr = _trajectory(config, "pitch", row, row["omega_rad_s"], hydro)
            ax.plot(tr.t, np.degrees(tr.pitch), lw=0.8, label=label)
        ax.set_xlabel(r"time $t$ (s)")
        ax.set_ylabel(r"pitch $\theta_1$ (deg)")
        ax.set_title("Pitch free decay (5 deg), optimised dampers")
        _legend_outside(ax)
        fig.tight_layout()
        save(fig, "fig_pitch_decays.png")
    # 4. reduction vs mass ratio with the fitted curves (log axis: the fit is in ln mu)
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.4))
    all_mus = sorted({r["mass_ratio"] for r in rows})
    handles = {}
    for ax, test in zip(axes, TESTS):
        for config, color in _config_colors(rows):
            pts = _series(rows, test, config)
            if not pts:
                continue
            mu = np.array([p["mass_ratio"] for p in pts])
            red = np.array([p["reduction_pct"] for p in pts])
            h, = ax.plot(mu, red, "o", color=color)
            label = config.upper() if config in NETWORKS else config
            handles[label] = h
            if len(pts) >= 3:
                coef = log_fit(mu, red)
                grid = np.geomspace(mu.min(), mu.max(), 200)
                h, = ax.plot(grid, evaluate_fit(coef, grid), "-", color=color, lw=1)
                handles[label + r" fit $r_0 + r_1 \ln\mu + r_2 \ln^2\mu$"] = h
        ax.set_xscale("log")
        if all_mus:
            ax.xaxis.set_major_locator(FixedLocator(mass_ratio_ticks(all_mus)))
            ax.xaxis.set_major_formatter(FuncFormatter(lambda v, _pos: f"{v:g}"))
            ax.xaxis.set_minor_locator(NullLocator())
        ax.set_xlabel(r"mass ratio $\mu$")
        ax.set_ylabel(r"RMS reduction $r$ (%)")
        ax.set_title(f"{test} decay")
        ax.grid(alpha=0.3)
    fig.legend(list(handles.values()), list(handles), loc="upper center",
               bbox_to_anchor=(0.5, 0.0), ncol=2, frameon=False)
    fig.tight_layout()
    save(fig, "fig_reduction_vs_mass_ratio.png")
    return files


# ---------------------------------------------------------------- report.md
def _in_run(row, mass_ratios) -> bool:
    return any(math.isclose(row["mass_ratio"], m, rel_tol=_MU_TOL) for m in mass_ratios)


def _fmt(v, spec=".4g"):
    return "" if v is None or (isinstance(v, float) and math.isnan(v)) else format(v, spec)


def model_sentence(options: dict | None) -> str:
    """One sentence stating the platform model of the cells."""
    o = dict(options or {})
    label = model_label(o)
    if not options_need_nonlinear(o) and o.get("radiation", "constant") == "constant":
        return (f"Platform model: `{label}` (the reference study's setting: constant added "
                "mass and radiation damping at the coefficient frequency omega, no viscous "
                f"drag, mooring {o.get('mooring', 'none')}).")
    parts = [f"radiation {o.get('radiation', 'constant')}",
             "Morison drag" if o.get("drag") else "no drag",
             f"mooring {o.get('mooring', 'none')}",
             "dampers replacing ballast" if o.get("ballast_compensation") else "dampers added"]
    return (f"Platform model: `{label}` ({', '.join(parts)}). With drag or MoorDyn there is "
            "no closed form: each optimum is searched on the exact RMS of the linearised "
            "model (Cummins memory kept, MoorDyn by its catenary stiffness, drag by its "
            "equivalent linear damping for the baseline decay of the test) and its RMS and "
            "reduction are those of the full nonlinear time simulation.")


def write_report(rows, out: Path, mass_ratios=None, hydro=None, options=None) -> Path:
    """``report.md``, ``equal_performance.csv`` and the figures for the cells of the run's
    ``mass_ratios`` (all rows when None); cells at other mass ratios (earlier runs into the
    same folder) are listed, not used."""
    from floatdamp.harness.design.optimize import (BOUNDS, INERTANCE_RATIO_MAX, MESH_TOL, ON_BOUND_DECADES,
                                  search_bounds)

    out = Path(out)
    run = [r for r in rows if mass_ratios is None or _in_run(r, mass_ratios)]
    in_run = {id(r) for r in run}
    older = sorted({r["mass_ratio"] for r in rows if id(r) not in in_run})
    figs = make_figures(run, out, hydro)
    table = equal_performance_table(run)
    backends = ", ".join(f"`{b}`" for b in sorted({r["backend"] for r in run})) or "none"
    hydro_ids = ", ".join(sorted({r["hydro"] for r in run}))
    inerter = "; ".join(f"{search_bounds(m)['b'][1]:.3g} kg at mu = {m:g}"
                        for m in sorted({r["mass_ratio"] for r in run}))
    bounds = (f"k in [{BOUNDS['k'][0]:g}, {BOUNDS['k'][1]:g}] N/m, "
              f"c in [{BOUNDS['c'][0]:g}, {BOUNDS['c'][1]:g}] N s/m, "
              f"kd in [{BOUNDS['kd'][0]:g}, {BOUNDS['kd'][1]:g}] N/m, "
              f"b from {BOUNDS['b'][0]:g} kg to {INERTANCE_RATIO_MAX:g} x one column's damper "
              f"mass m_d = mu m1 / 3 (a physical inertance ratio, floatdamp.harness.design.optimize: "
              f"{inerter or 'no cells'})")
    lines = ["# floatdamp mass-ratio study", "",
             "OC4 DeepCwind semisubmersible + NREL 5 MW, surge/heave/pitch about the CG, three "
             "column dampers. Free decays of 250 s sampled every 0.01 s (heave 1 m, pitch "
             "5 deg); objective: RMS of heave (m) or pitch (deg). Damper parameters by "
             f"generalised pattern search in log10 space; objective backend of these cells: "
             f"{backends}; hydrodynamic data id {hydro_ids}. Every optimum re-run through the "
             "Python FMU (`RMS via FMU`, empty when not verified).", "",
             model_sentence(options), "",
             f"Search bounds: {bounds}; search stops at a mesh of {MESH_TOL:g} decades. "
             f"A value marked † lies on a bound (within {ON_BOUND_DECADES:g} decades, four "
             "final mesh steps): the optimum may lie beyond it.", ""]
    if older:
        lines += [f"`study.csv` also holds cells at mu = {', '.join(f'{m:g}' for m in older)} "
                  "from earlier runs into this folder; they are not in this report.", ""]
    lines += ["| test | config | mu | omega (rad/s) | RMS | baseline RMS | reduction (%) "
              "| k (N/m) | c (N s/m) | b (kg) | kd (N/m) | RMS via FMU | evaluations |",
              "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    builtin = [r for r in run if r["config"] in NETWORKS]
    own = [r for r in run if r["config"] not in NETWORKS]
    for r in builtin:
        unit = r["rms_unit"]
        flagged = {f.split(":")[0] for f in r["on_bound"].split(";") if f}
        cells = {}
        for name, col in PARAMETER_KEYS.items():
            cells[name] = _fmt(r[col]) + (" †" if name in flagged else "")
        lines.append(f"| {r['test']} | {r['config'].upper()} | {r['mass_ratio']:g} | "
                     f"{r['omega_rad_s']:.4f} | {r['rms']:.6g} {unit} | "
                     f"{r['baseline_rms']:.6g} {unit} | {r['reduction_pct']:.2f} | "
                     f"{cells['k']} | {cells['c']} | {cells['b']} | {cells['kd']} | "
                     f"{_fmt(r['rms_fmu'], '.6g')} | {r['evaluations']} |")
    if own:
        lines += ["", "## Damper networks from files", "",
                  "Each optimum's parameters by the names of its network file (SI; † on a "
                  "bound of the file's search box, the inerters' upper bound at "
                  f"{INERTANCE_RATIO_MAX:g} m_d).", "",
                  "| test | network | mu | omega (rad/s) | RMS | baseline RMS | reduction (%) "
                  "| parameters | RMS via FMU | evaluations |",
                  "|---|---|---|---|---|---|---|---|---|---|"]
        for r in own:
            unit = r["rms_unit"]
            flagged = {f.split(":")[0] for f in r["on_bound"].split(";") if f}
            params = ", ".join(f"{n} = {_fmt(v)}" + (" †" if n in flagged else "")
                               for n, v in parameters_of(r).items())
            lines.append(f"| {r['test']} | {r['config']} | {r['mass_ratio']:g} | "
                         f"{r['omega_rad_s']:.4f} | {r['rms']:.6g} {unit} | "
                         f"{r['baseline_rms']:.6g} {unit} | {r['reduction_pct']:.2f} | "
                         f"{params} | {_fmt(r['rms_fmu'], '.6g')} | {r['evaluations']} |")
    free = free_stroke()
    lines += ["", "## Design checks of each optimum", "",
              "From the optimum's own decay (the cells' backend): the largest and the RMS "
              "damper stroke over the three columns, the largest axial damper force on a "
              "column top, the period and damping ratio of the damper-tuned mode (the mode "
              "sharing most of its energy between the dampers and the tested motion), and the "
              "RMS change when the spring k (a network file's spring from the column top to "
              "the mass) is 10 % softer or stiffer. The damper hangs in "
              f"the upper column: {free:g} m of free stroke from rest (OC4 geometry, "
              "floatdamp.harness.design.metrics); ‡ marks a stroke beyond it.", "",
              "| test | config | mu | max stroke (m) | RMS stroke (m) | peak force (kN) "
              "| tuned T (s) | tuned zeta | RMS change k -10 % | RMS change k +10 % |",
              "|---|---|---|---|---|---|---|---|---|---|"]
    for r in run:
        over = " ‡" if r["stroke_max_m"] > free else ""
        lines.append(f"| {r['test']} | {r['config'].upper()} | {r['mass_ratio']:g} | "
                     f"{r['stroke_max_m']:.3g}{over} | {r['stroke_rms_m']:.3g} | "
                     f"{r['damper_force_max_N'] / 1e3:.4g} | {r['tuned_period_s']:.3f} | "
                     f"{r['tuned_damping_ratio']:.3g} | "
                     f"{r['rms_change_k_minus_10_pct']:+.2f} % | "
                     f"{r['rms_change_k_plus_10_pct']:+.2f} % |")
    lines += ["", "## Reduction vs mass ratio: r(μ) = r0 + r1 ln μ + r2 ln² μ", "",
              "| test | config | r0 (%) | r1 (%) | r2 (%) |", "|---|---|---|---|---|"]
    for test in TESTS:
        for config in _configs(run):
            pts = _series(run, test, config)
            if len(pts) >= 3:
                r0, r1, r2 = log_fit([p["mass_ratio"] for p in pts],
                                     [p["reduction_pct"] for p in pts])
                name = config.upper() if config in NETWORKS else config
                lines.append(f"| {test} | {name} | {r0:.4f} | {r1:.4f} | {r2:.4f} |")
    lines += ["", "## Equal performance: TID mass ratio matching a TMD", "",
              "From the fitted curves. *Extrapolated*: the TID mass ratio lies outside the "
              "TID mass ratios studied, so the fit is used beyond its data.", "",
              "| test | TMD mu | reduction (%) | TID mu | damper mass saved (kg) | "
              "extrapolated |", "|---|---|---|---|---|---|"]
    for e in table:
        lines.append(f"| {e['test']} | {e['tmd_mass_ratio']:g} | {e['reduction_pct']:.2f} | "
                     f"{_fmt(e['tid_mass_ratio'], '.4f')} | {_fmt(e['mass_saved_kg'])} | "
                     f"{'yes' if e['extrapolated'] else 'no'} |")
    lines += ["", "## Figures", ""] + [f"![{f}]({f})" for f in figs]
    with _files.atomic_path(out / "equal_performance.csv") as tmp, open(tmp, "w") as fh:
        fh.write("test,tmd_mass_ratio,reduction_pct,tid_mass_ratio,mass_saved_kg,"
                 "extrapolated\n")
        for e in table:
            fh.write(f"{e['test']},{e['tmd_mass_ratio']!r},{e['reduction_pct']!r},"
                     f"{e['tid_mass_ratio']!r},{e['mass_saved_kg']!r},"
                     f"{str(e['extrapolated']).lower()}\n")
    path = out / "report.md"
    _files.write_text(path, "\n".join(lines) + "\n")
    return path
