"""The reference study's published tables, their consistency, and the coefficient frequency
that reproduces them.

Lambert and Zuo (2023) take constant added mass and radiation damping at one frequency and
do not say which. :func:`calibrate` finds the frequency from the data, honestly: for each
candidate ``omega`` it optimises every published cell of a test exactly as the study does
(pattern search on the free-decay RMS, :func:`floatdamp.harness.design.optimize.optimize_cell`, exact
backend) and compares the optimal reductions with the published ones (percentage points).

Search: the residual is not unimodal in ``omega`` (the A(w), B(w) curves have a peak and a
trough), so a grid over the data's frequency range locates the basin first, using the TMD
cells, which cost milliseconds each (a TID cell costs seconds). Then all cells (TMD and TID)
are evaluated at the best grid points and a golden-section search on the full residual
refines the frequency between the grid neighbours of the best one. The sharpness of the fit
is the frequency interval over which the RMS residual stays within 1 pp of its minimum.

The published tables are shipped as data (``harness/data/lambert_zuo_2023.csv``, with the
citation). :func:`consistency` checks them against themselves: RMS columns against the %
columns, and the heave baseline RMS against what a 1 m release can give (a free decay from
rest never exceeds its release amplitude, so its RMS is at most 1 m, and about 0.707 m for a
lightly damped one).
"""
from __future__ import annotations

import csv
import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from floatdamp.errors import FloatdampInputError, check_choice
from floatdamp.harness import DATA

PUBLISHED = DATA / "lambert_zuo_2023.csv"
CITATION = ("D. L. Lambert and L. Zuo, Vibration reduction of semisubmersible floating wind "
            "turbine using optimized tuned mass and tuned inerter dampers, IFAC 2023, "
            "Tables 2 and 3")
UNITS = {"heave": "m", "pitch": "deg"}


@dataclass
class Table:
    """Published (or target) results of one test.

    Attributes:
        test: ``"heave"`` or ``"pitch"``.
        baseline_rms: baseline RMS in the test's unit (m or deg), or None.
        cells: ``{(config, mass_ratio): (rms or None, reduction_pct)}``.
    """

    test: str
    baseline_rms: float | None
    cells: dict = field(default_factory=dict)


def read_table(test: str, path=None) -> Table:
    """Read one test's rows of a results CSV (columns ``test, config, mass_ratio, rms, unit,
    reduction_pct``; ``#`` lines are comments). ``path`` None: the published tables."""
    check_choice("test", test, tuple(UNITS))
    path = Path(path) if path is not None else PUBLISHED
    try:
        with open(path, newline="") as fh:
            rows = list(csv.DictReader(line for line in fh if not line.startswith("#")))
    except OSError as exc:
        raise FloatdampInputError("--target", str(path), f"a readable CSV file ({exc.strerror})")
    table = Table(test, None)
    required = {"test", "config", "mass_ratio", "reduction_pct"}
    if not rows or not required <= set(rows[0]):
        raise FloatdampInputError("--target", str(path),
                                  "a CSV with columns " + ", ".join(sorted(required)))
    for r in rows:
        if r["test"] != test:
            continue
        try:
            rms = float(r["rms"]) if r.get("rms") else None
            if r["config"] == "baseline":
                table.baseline_rms = rms
                continue
            mu = float(r["mass_ratio"])
            red = float(r["reduction_pct"])
        except ValueError:
            raise FloatdampInputError("--target", str(path), "numbers in mass_ratio, rms and "
                                      f"reduction_pct (row {r})") from None
        check_choice("--target config", r["config"], ("tmd", "tid"))
        table.cells[(r["config"], mu)] = (rms, red)
    if not table.cells:
        raise FloatdampInputError("--target", str(path), f"at least one {test} row of a tmd "
                                  "or tid cell")
    return table


def consistency(table: Table) -> list[str]:
    """Findings of the table checked against itself (one sentence each)."""
    out = []
    if table.baseline_rms is not None:
        worst = (0.0, None)
        for (config, mu), (rms, red) in sorted(table.cells.items()):
            if rms is None:
                continue
            implied = 100.0 * (1.0 - rms / table.baseline_rms)
            if abs(implied - red) > abs(worst[0]):
                worst = (implied - red, (config, mu, rms, red, implied))
        if worst[1] is not None and abs(worst[0]) > 0.1:
            config, mu, rms, red, implied = worst[1]
            base = rms / (1.0 - red / 100.0)
            out.append(f"{table.test} {config.upper()} mu = {mu:g}: RMS {rms:g} against the "
                       f"baseline {table.baseline_rms:g} is a {implied:.2f} % reduction, the "
                       f"table prints {red:.2f} % ({worst[0]:+.2f} pp); the printed % implies "
                       f"a baseline of {base:.3f}")
        else:
            out.append(f"{table.test}: the RMS and % columns agree within 0.1 pp")
    if table.test == "heave" and table.baseline_rms is not None and table.baseline_rms > 1.0:
        out.append(f"heave baseline RMS {table.baseline_rms:g} m exceeds 1 m, which no free "
                   "decay released from 1 m at rest can reach (its RMS is at most the release "
                   "amplitude, about 0.71 m when lightly damped); the published heave RMS "
                   "values cannot all be RMS of a 1 m decay, so only the reductions are used")
    return out


@dataclass
class Evaluation:
    """Optimal reductions of every cell at one frequency."""

    omega: float
    baseline_rms: float  # the test's unit
    reductions: dict  # (config, mu) -> reduction_pct
    parameters: dict = field(default_factory=dict)  # (config, mu) -> optimum

    def residuals(self, table: Table, configs) -> dict:
        return {key: self.reductions[key] - table.cells[key][1]
                for key in table.cells if key[0] in configs and key in self.reductions}


def _rms_residual(res: dict) -> float:
    return float(math.sqrt(np.mean(np.square(list(res.values()))))) if res else math.inf


class Calibration:
    """Frequency search for one test (see the module docstring).

    Args:
        table: targets (published or synthetic).
        hydro: hydro data (default shipped).
        grid: candidate frequencies for the first stage (rad/s); default 40 points over the
            data's range, denser where the coefficients vary fastest.
        progress: callable taking one line of progress, or None.
    """

    def __init__(self, table: Table, *, hydro=None, grid=None, progress=None):
        from floatdamp.hydrodynamics.hydro import as_table
        from floatdamp.harness.evaluation.backends import ExactBackend

        self.table = table
        self.hydro = as_table(hydro)
        self.backend = ExactBackend(self.hydro)
        lo, hi = self.hydro.frequency_range
        self.grid = np.asarray(grid, float) if grid is not None else np.unique(np.concatenate(
            [np.geomspace(lo, hi, 24), np.linspace(0.6, min(1.6, hi), 21)]))
        self.progress = progress
        self._cache: dict[tuple, Evaluation] = {}

    def evaluate(self, omega: float, configs=("tmd", "tid")) -> Evaluation:
        """Optimal reductions of the table's cells of ``configs`` at ``omega``."""
        from floatdamp.harness.design.optimize import optimize_cell

        key = round(float(omega), 12)
        ev = self._cache.get(key)
        scale = 1.0 if self.table.test == "heave" else math.degrees(1.0)
        if ev is None:
            base = self.backend.rms("baseline", self.table.test, None, omega)
            ev = self._cache[key] = Evaluation(float(omega), base * scale, {})
        for (config, mu) in sorted(self.table.cells):  # tmd before tid: the TID starts there
            if config not in configs or (config, mu) in ev.reductions:
                continue
            opt = optimize_cell(config, self.table.test, mu, omega, self.backend,
                                hydro=self.hydro, tmd_start=ev.parameters.get(("tmd", mu)),
                                baseline_rms=ev.baseline_rms / scale)
            ev.reductions[(config, mu)] = opt.reduction_pct
            ev.parameters[(config, mu)] = opt.parameters
        return ev

    def residual(self, omega: float, configs=("tmd", "tid")) -> float:
        return _rms_residual(self.evaluate(omega, configs).residuals(self.table, configs))

    def run(self, tol: float = 1e-3) -> dict:
        """Calibrate; returns the result dict (see :func:`calibrate`)."""
        configs_all = tuple(sorted({c for c, _ in self.table.cells}))
        locate = ("tmd",) if "tmd" in configs_all else configs_all
        coarse = []
        for i, w in enumerate(self.grid):
            coarse.append(self.residual(w, locate))
            if self.progress:
                self.progress(f"grid {i + 1}/{len(self.grid)}: omega = {w:.4f} rad/s, "
                              f"residual {coarse[-1]:.2f} pp ({'+'.join(locate)})")
        coarse = np.array(coarse)
        # full residual at the three best local minima of the grid, then refine the best
        local = [i for i in range(len(coarse))
                 if coarse[i] <= coarse[max(i - 1, 0)] and coarse[i] <= coarse[min(i + 1, len(coarse) - 1)]]
        local = sorted(local, key=lambda i: coarse[i])[:3]
        full = {i: self.residual(self.grid[i], configs_all) for i in local}
        best = min(full, key=full.get)
        a = self.grid[max(best - 1, 0)]
        b = self.grid[min(best + 1, len(self.grid) - 1)]
        omega, res = _golden(lambda w: self.residual(w, configs_all), a, b, tol,
                             self.progress)
        if full[best] < res:
            omega, res = self.grid[best], full[best]
        ev = self.evaluate(omega, configs_all)
        resid = ev.residuals(self.table, configs_all)
        lo_w, hi_w = self._interval(omega, res, configs_all, locate, coarse)
        unit = UNITS[self.table.test]
        return {
            "test": self.table.test,
            "omega_rad_s": float(omega),
            "rms_residual_pp": float(res),
            "residual_pp": {c: {f"{mu:g}": round(float(v), 4) for (cc, mu), v in
                                sorted(resid.items()) if cc == c} for c in configs_all},
            "reduction_pct": {c: {f"{mu:g}": round(float(ev.reductions[(c, mu)]), 4)
                                  for (cc, mu) in sorted(self.table.cells) if cc == c}
                              for c in configs_all},
            "baseline_rms": {"published": self.table.baseline_rms,
                             "ours": float(ev.baseline_rms), "unit": unit},
            "sharpness": {"within_1pp_rad_s": [float(lo_w), float(hi_w)],
                          "grid_omega_rad_s": [float(w) for w in self.grid],
                          "grid_residual_pp": [float(r) for r in coarse],
                          "grid_configs": list(locate)},
            "consistency": consistency(self.table),
        }

    def _interval(self, omega, res, configs, locate, coarse):
        """Frequencies around ``omega`` where the full residual stays within res + 1 pp
        (walking out on the grid, then bisecting the crossing)."""
        def within(w):
            return self.residual(w, configs) <= res + 1.0

        ends = []
        for direction in (-1, 1):
            inside = omega
            outside = None
            for w in (self.grid[::-1] if direction < 0 else self.grid):
                if (w - omega) * direction <= 0:
                    continue
                if within(w):
                    inside = w
                else:
                    outside = w
                    break
            if outside is None:
                ends.append(inside)
                continue
            for _ in range(6):
                mid = 0.5 * (inside + outside)
                if within(mid):
                    inside = mid
                else:
                    outside = mid
            ends.append(inside)
        return min(ends), max(ends)


def _golden(f, a, b, tol, progress=None):
    """Minimise ``f`` on [a, b] by golden-section search; returns (x, f(x))."""
    g = (math.sqrt(5) - 1) / 2
    c, d = b - g * (b - a), a + g * (b - a)
    fc, fd = f(c), f(d)
    while b - a > tol:
        if fc <= fd:
            b, d, fd = d, c, fc
            c = b - g * (b - a)
            fc = f(c)
        else:
            a, c, fc = c, d, fd
            d = a + g * (b - a)
            fd = f(d)
        if progress:
            progress(f"refine: omega in [{a:.4f}, {b:.4f}] rad/s, residual "
                     f"{min(fc, fd):.3f} pp")
    return (c, fc) if fc <= fd else (d, fd)


def calibrate(test: str, target=None, *, hydro=None, grid=None, tol: float = 1e-3,
              progress=None) -> dict:
    """Find the coefficient frequency reproducing a test's published (or ``target``)
    reductions. Returns a JSON-able dict with ``omega_rad_s``, ``residual_pp`` per cell
    (``{config: {mass_ratio: ours - published}}``), ``baseline_rms`` (published and ours,
    with the unit), ``rms_residual_pp``, ``reduction_pct`` (ours), ``sharpness`` (the
    frequency interval within 1 pp of the best residual, and the grid curve) and
    ``consistency`` (findings on the target table)."""
    table = read_table(test, target)
    return Calibration(table, hydro=hydro, grid=grid, progress=progress).run(tol)


def side_by_side(rows, tables: dict[str, Table]) -> str:
    """Markdown table published vs ours per cell: ``rows`` are study rows with ``test``,
    ``config``, ``mass_ratio``, ``reduction_pct``; ``tables`` maps test -> published."""
    lines = ["| test | config | mu | published % | ours % | difference (pp) |",
             "|---|---|---|---|---|---|"]
    for r in sorted(rows, key=lambda r: (r["test"], r["config"], float(r["mass_ratio"]))):
        table = tables.get(r["test"])
        key = (r["config"], float(r["mass_ratio"]))
        if table is None or key not in table.cells:
            continue
        pub = table.cells[key][1]
        ours = float(r["reduction_pct"])
        lines.append(f"| {r['test']} | {r['config'].upper()} | {key[1]:g} | {pub:.2f} | "
                     f"{ours:.2f} | {ours - pub:+.2f} |")
    return "\n".join(lines)


def write_json(result: dict, path) -> None:
    Path(path).write_text(json.dumps(result, indent=2) + "\n")


def preset_frequencies(out, hydro=None, progress=None) -> dict:
    """The reference study's calibrated coefficient frequencies ``{test: rad/s}``, each
    cached in ``out/calibration_<test>.json`` (computed when missing)."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    omegas = {}
    for test in ("heave", "pitch"):
        path = out / f"calibration_{test}.json"
        if path.exists():
            res = json.loads(path.read_text())
        else:
            if progress:
                progress(f"floatdamp: calibrating the {test} coefficient frequency against "
                         "Lambert and Zuo (2023)")
            res = calibrate(test, hydro=hydro, progress=progress)
            write_json(res, path)
        omegas[test] = res["omega_rad_s"]
    return omegas


def append_side_by_side(out, rows) -> None:
    """The published tables and the study's ``rows`` side by side, appended to
    ``out/report.md`` with the calibrations cached by :func:`preset_frequencies`."""
    out = Path(out)
    tables = {t: read_table(t) for t in ("heave", "pitch")}
    cal = {t: json.loads((out / f"calibration_{t}.json").read_text()) for t in tables}
    lines = ["", "## The reference study, side by side", "",
             f"Published: {CITATION} (shipped as `harness/data/lambert_zuo_2023.csv`). "
             "Coefficient frequencies calibrated with `floatdamp calibrate`: heave "
             f"{cal['heave']['omega_rad_s']:.4f} rad/s, pitch "
             f"{cal['pitch']['omega_rad_s']:.4f} rad/s.", "",
             side_by_side(rows, tables), ""]
    for t in tables:
        lines += [f"* {s}" for s in cal[t]["consistency"]]
    with open(out / "report.md", "a") as fh:
        fh.write("\n".join(lines) + "\n")
