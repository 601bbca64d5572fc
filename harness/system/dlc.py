"""``floatdamp dlc``: a design load set of normal operation, in the manner of IEC 61400-3
DLC 1.2 (fatigue), for the baseline, the TMD and the TID on the same seeds.

Per mean wind speed ``V`` (hub height, m/s) of ``--wind-speeds A:B:STEP``:

* wind: the normal turbulence model (NTM) of IEC 61400-1 for turbulence class B,
  ``sigma_1 = I_ref (0.75 V + 5.6)`` with ``I_ref = 0.14``, so ``TI = sigma_1 / V``
  (:func:`ntm_turbulence_intensity`);
* sea: the normal sea state of the wind-wave table (``--scatter FILE``, default the shipped
  :data:`DEFAULT_TABLE`, whose header names its source), linear in ``V`` between its rows,
  the end rows held beyond them; a peak period below the platform FMU's JONSWAP range is
  raised to its lower bound (reported per wind speed in ``dlc.json``);
* one load case of :mod:`floatdamp.harness.system.loadcase` (the same runner: operating-point start, default
  transient, sea-optimum dampers where none are given, fatigue, drift check), in
  ``DIR/U<V>/``; all the cases of all wind speeds share one pool (local processes or Dask)
  and one FMU folder (``DIR/fmus``), and a rerun resumes case by case.

Lifetime weighting: Weibull probabilities of the wind-speed bins
(:func:`floatdamp.harness.system.fatigue.weibull_bin_probabilities`, ``--weibull-k``, ``--weibull-mean``) and
:func:`floatdamp.harness.system.fatigue.lifetime_del` per configuration and signal; reductions against the
baseline's lifetime DEL. Results: ``dlc.csv``, ``dlc.json``, ``del_vs_wind.png``,
``pitch_std_vs_wind.png``.
"""
from __future__ import annotations

import csv
import json
import math
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from floatdamp.errors import FloatdampInputError, check_range
from floatdamp.harness import files as _files
from floatdamp.harness.system import loadcase as _lc
from floatdamp.harness import DATA

#: IEC 61400-1 turbulence class B reference intensity (NTM).
I_REF_CLASS_B = 0.14
DEFAULT_TABLE = DATA / "wind_wave_weis_dtu.csv"
SETTINGS_FILE = "dlc_settings.json"


def ntm_turbulence_intensity(v: float, i_ref: float = I_REF_CLASS_B) -> float:
    """Turbulence intensity of the normal turbulence model at hub-height mean wind ``v``."""
    return i_ref * (0.75 * v + 5.6) / v


def parse_speeds(text: str) -> tuple[float, ...]:
    """``"4:24:2"`` (start:stop:step, stop included) or ``"4,8,12"`` -> wind speeds (m/s)."""
    flag = "--wind-speeds"
    try:
        if ":" in text:
            a, b, h = (float(x) for x in text.split(":"))
            if not (h > 0 and b >= a):
                raise ValueError
            n = int(math.floor((b - a) / h + 1e-9))
            speeds = [a + i * h for i in range(n + 1)]
        else:
            speeds = [float(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise FloatdampInputError(flag, text, "START:STOP:STEP (STEP > 0, STOP >= START) or "
                                  "a comma-separated list of speeds (m/s)") from None
    if not speeds or any(not math.isfinite(v) for v in speeds) or any(
            b <= a for a, b in zip(speeds, speeds[1:])):
        raise FloatdampInputError(flag, text, "increasing finite wind speeds (m/s)")
    if len(speeds) > 100:
        raise FloatdampInputError(flag, text, "at most 100 wind speeds")
    return tuple(round(v, 9) for v in speeds)


def read_table(path, field: str = "--scatter") -> np.ndarray:
    """Rows (V m/s, Hs m, Tp s) of a wind-wave table (``#`` comments; columns
    ``wind_speed_m_per_s,hs_m,tp_s``), sorted by V."""
    path = Path(path)
    try:
        lines = [ln for ln in path.read_text().splitlines()
                 if ln.strip() and not ln.lstrip().startswith("#")]
    except OSError as exc:
        raise FloatdampInputError(field, str(path), f"a readable wind-wave table "
                                  f"({exc.strerror})") from None
    rows = list(csv.DictReader(lines))
    need = ("wind_speed_m_per_s", "hs_m", "tp_s")
    try:
        data = np.array([[float(r[k]) for k in need] for r in rows], float)
    except (KeyError, TypeError, ValueError):
        raise FloatdampInputError(field, str(path), "a CSV with the columns "
                                  + ",".join(need) + " of numbers") from None
    if len(data) == 0 or not np.all(np.isfinite(data)) or np.any(data[:, 0] < 0) or np.any(
            data[:, 1] < 0) or np.any(data[:, 2] <= 0):
        raise FloatdampInputError(field, str(path), "rows with V >= 0 m/s, Hs >= 0 m, Tp > 0 s")
    data = data[np.argsort(data[:, 0])]
    if np.any(np.diff(data[:, 0]) <= 0):
        raise FloatdampInputError(field, str(path), "one row per wind speed")
    return data


def sea_for(v: float, table: np.ndarray) -> dict:
    """The sea state of wind speed ``v`` from the table (module docstring)."""
    from floatdamp.harness.system.ssp import tp_range

    hs = float(np.interp(v, table[:, 0], table[:, 1]))
    tp = float(np.interp(v, table[:, 0], table[:, 2]))
    lo, _hi = tp_range()
    out = {"hs_m": hs, "tp_s": tp, "tp_table_s": tp}
    if hs > 0 and tp < lo:
        # rounded up so that the check accepts it (the range's own rounding is inwards)
        out["tp_s"] = math.ceil(lo * 1e6) / 1e6
    out["tp_raised"] = out["tp_s"] != tp
    return out


@dataclass(frozen=True)
class DesignLoadSet:
    """The design load set's settings (SI); one LoadCase per wind speed."""

    wind_speeds: tuple
    seeds: int
    duration: float
    transient: float | None = None
    step: float = _lc.DEFAULT_STEP
    model: str = "paper"
    native: bool = False
    mooring: str | None = None
    start: str = "equilibrium"
    controller: str | None = None
    peak_shaving: bool = True
    rotor: str = "operating"
    mass_ratio: float | None = None
    tmd: dict | None = None
    tid: dict | None = None
    wohler: dict | None = None
    scatter: str | None = None
    weibull_k: float = 2.0
    weibull_mean: float = 10.0

    def table(self) -> np.ndarray:
        return read_table(self.scatter or DEFAULT_TABLE)

    def cases(self) -> list[tuple[float, "_lc.LoadCase", dict]]:
        """(V, checked LoadCase, sea info) per wind speed; every input checked."""
        check_range("--weibull-k", self.weibull_k, 0.0, 100.0, lo_open=True)
        check_range("--weibull-mean", self.weibull_mean, 0.0, 100.0, lo_open=True)
        table = self.table()
        out = []
        for v in self.wind_speeds:
            sea = sea_for(v, table)
            ti = ntm_turbulence_intensity(v) if v > 0 else 0.0
            lc = _lc.LoadCase(
                wind=v, ti=ti, hs=sea["hs_m"], tp=sea["tp_s"] if sea["hs_m"] > 0 else None,
                duration=self.duration, seeds=self.seeds, transient=self.transient,
                step=self.step, model=self.model, native=self.native,
                mass_ratio=self.mass_ratio, tmd=self.tmd, tid=self.tid, mooring=self.mooring,
                start=self.start, controller=self.controller, peak_shaving=self.peak_shaving,
                rotor=self.rotor, wohler=self.wohler)
            try:
                lc = lc.checked()
            except FloatdampInputError as exc:
                if exc.field in ("--wind", "--ti"):
                    raise FloatdampInputError("--wind-speeds", v, f"speeds whose wind and NTM "
                                              f"turbulence the Wind FMU takes ({exc.field} "
                                              f"{exc.allowed})") from None
                raise
            out.append((v, lc, dict(sea, ti=ti)))
        return out


def folder_name(v: float) -> str:
    return f"U{v:05.2f}".replace(".", "p")


def run(dls: DesignLoadSet, out, workers: int = 1, scheduler: str | None = None,
        progress=print) -> dict:
    """Run (or resume) the design load set into ``out``; returns the summary (also written).
    Everything (every wind speed's case, the damper tuning, the cluster) is settled before
    ``out`` is created or locked."""
    from floatdamp.harness.study.run import StudyFolder, _executor, check_scheduler

    cases = dls.cases()
    _lc.check_environment()
    if scheduler:
        check_scheduler(scheduler, field="--scheduler")
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise FloatdampInputError("--out", str(out), "a folder (it is a file)")
    mine = json.loads(json.dumps(asdict(dls)))
    mine.pop("seeds")
    settings = out / SETTINGS_FILE
    if settings.exists() and json.loads(settings.read_text()) != mine:
        raise FloatdampInputError("--out", str(out), "a folder of this design load set (it "
                                  "holds cases of other settings: use another --out)")
    resolved = []
    for v, lc, sea in cases:
        progress(f"wind {v:g} m/s: TI {sea['ti']:.3f}, Hs {sea['hs_m']:.3g} m, Tp "
                 f"{sea['tp_s']:.3g} s" + (f" (table {sea['tp_table_s']:.3g} s, raised to the "
                                           "FMU's range)" if sea["tp_raised"] else ""))
        used, how = _lc.resolve(lc, out / folder_name(v), progress)
        resolved.append((v, lc, used, how, sea))
    pool = _executor(workers, scheduler, field="--scheduler")
    try:
        with StudyFolder(out, field="--out", what="design load set"):
            if not settings.exists():
                _files.write_text(settings, json.dumps(mine, indent=1))
            jobs = []
            for v, lc, used, how, _sea in resolved:
                sub = out / folder_name(v)
                sub.mkdir(exist_ok=True)
                systems = _lc.prepare(used, sub, progress, given=_lc._settings(lc), how=how,
                                      fmu_dir=out / "fmus")
                jobs.append((used, sub, systems))
            _lc.run_cases(pool, jobs, workers, scheduler, progress)
            result = summarise(dls, out, resolved)
    except BaseException:
        pool.close(abort=True)
        raise
    pool.close()
    return result


def summarise(dls: DesignLoadSet, out: Path, resolved) -> dict:
    """Per wind speed the load cases' summaries; per configuration and fatigue signal the
    lifetime DEL and its reduction; dlc.csv, dlc.json and the figures."""
    from floatdamp.harness.system.fatigue import lifetime_del, weibull_bin_probabilities

    speeds = [v for v, *_ in resolved]
    prob = weibull_bin_probabilities(speeds, dls.weibull_k, dls.weibull_mean)
    per_speed = []
    for (v, _lc0, used, how, sea), p in zip(resolved, prob):
        s = _lc.summarise(used, out / folder_name(v), how)
        per_speed.append({"wind_speed_m_per_s": v, "probability": float(p), "sea": sea,
                          "ti": sea["ti"], "transient_s": used.transient, "tmd": used.tmd,
                          "tid": used.tid, "fatigue": s["fatigue"], "max_abs": s["max_abs"],
                          "pitch_std_deg": {c: s["statistics"][c]["pitch"]["std"]
                                            for c in _lc.CONFIGS},
                          "warnings": s["warnings"]})
    lifetime = {}
    for c in _lc.CONFIGS:
        lifetime[c] = {}
        names = set.intersection(*(set(ps["fatigue"][c]) for ps in per_speed))
        for name in sorted(names):
            m = per_speed[0]["fatigue"][c][name]["wohler_exponent"]
            d = lifetime_del([ps["fatigue"][c][name]["del"] for ps in per_speed], prob, m)
            lifetime[c][name] = {"del": d, "wohler_exponent": m}
    for c in _lc.CONFIGS:
        for name, f in lifetime[c].items():
            base = lifetime["baseline"].get(name, {}).get("del")
            f["del_reduction_pct"] = 100.0 * (1.0 - f["del"] / base) if base else None
    with _files.atomic_path(out / "dlc.csv") as tmp, open(tmp, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["wind_speed_m_per_s", "probability", "config", "signal", "del",
                    "del_reduction_pct", "wohler_exponent", "pitch_std_deg"])
        for ps in per_speed:
            for c in _lc.CONFIGS:
                for name, fa in sorted(ps["fatigue"][c].items()):
                    red = fa.get("del_reduction_pct")
                    w.writerow([repr(ps["wind_speed_m_per_s"]), repr(ps["probability"]), c,
                                name, repr(fa["del"]), "" if red is None else f"{red:.3f}",
                                f"{fa['wohler_exponent']:g}", repr(ps["pitch_std_deg"][c])])
        for c in _lc.CONFIGS:
            for name, fa in lifetime[c].items():
                red = fa["del_reduction_pct"]
                w.writerow(["lifetime", "1.0", c, name, repr(fa["del"]),
                            "" if red is None else f"{red:.3f}", f"{fa['wohler_exponent']:g}",
                            ""])
    figures = _figures(out, per_speed)
    summary = {"design_load_set": asdict(dls), "table": str(dls.scatter or DEFAULT_TABLE),
               "turbulence": {"model": "NTM", "class": "B", "i_ref": I_REF_CLASS_B},
               "wind_speeds": per_speed, "lifetime": lifetime,
               "figures": [str(p) for p in figures]}
    _files.write_text(out / "dlc.json", json.dumps(summary, indent=1))
    return summary


def _figures(out: Path, per_speed) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    v = [ps["wind_speed_m_per_s"] for ps in per_speed]
    styles = dict(zip(_lc.CONFIGS, ("k-o", "C0-s", "C3--^")))
    names = sorted({n for ps in per_speed for c in _lc.CONFIGS for n in ps["fatigue"][c]})
    # loads that are 0 throughout (fairlead tensions of linear mooring) are named, not drawn
    zero = [n for n in names if all(ps["fatigue"][c][n]["del"] == 0 for ps in per_speed
                                    for c in _lc.CONFIGS if n in ps["fatigue"][c])]
    names = [n for n in names if n not in zero]
    paths = []
    if names:
        fig, axes = plt.subplots(len(names), 1, figsize=(7, 2.4 * len(names) + 0.6),
                                 sharex=True, squeeze=False)
        for ax, name in zip(axes[:, 0], names):
            for c in _lc.CONFIGS:
                if all(name in ps["fatigue"][c] for ps in per_speed):
                    ax.plot(v, [ps["fatigue"][c][name]["del"] for ps in per_speed],
                            styles[c], ms=4, lw=1.2, label=c)
            unit = "N m" if name == "tower_base_moment" else "N"
            m = next(ps["fatigue"][c][name]["wohler_exponent"] for ps in per_speed
                     for c in _lc.CONFIGS if name in ps["fatigue"][c])
            ax.set_ylabel(f"DEL ({unit})", fontsize=8)
            ax.set_title(f"{name.replace('_', ' ')} (m = {m:g}, 1 Hz)", fontsize=9)
            ax.legend(fontsize=7)
        axes[-1, 0].set_xlabel("mean wind speed at hub height $U$ (m/s)")
        fig.suptitle("damage-equivalent loads per wind speed" + (
            f"\n(0 throughout, not drawn: {', '.join(zero)})" if zero else ""), fontsize=9)
        fig.tight_layout()
        path = out / "del_vs_wind.png"
        with _files.atomic_path(path) as tmp:
            fig.savefig(tmp, dpi=110, format="png")
        plt.close(fig)
        paths.append(path)
    fig, ax = plt.subplots(figsize=(7, 4))
    for c in _lc.CONFIGS:
        ax.plot(v, [ps["pitch_std_deg"][c] for ps in per_speed], styles[c], ms=4, lw=1.2,
                label=c)
    ax.set_xlabel("mean wind speed at hub height $U$ (m/s)")
    ax.set_ylabel("platform pitch std (deg)")
    ax.set_title("normal operation (NTM class B, normal sea state per wind speed)", fontsize=9)
    ax.legend(fontsize=8)
    fig.tight_layout()
    path = out / "pitch_std_vs_wind.png"
    with _files.atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110, format="png")
    plt.close(fig)
    paths.append(path)
    return paths


__all__ = ["DesignLoadSet", "I_REF_CLASS_B", "DEFAULT_TABLE", "ntm_turbulence_intensity",
           "parse_speeds", "read_table", "sea_for", "run", "summarise"]
