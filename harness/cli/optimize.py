"""``floatdamp optimize``: the optimal damper parameters of one cell, by pattern search on
the decay RMS or on the sea objective."""
from __future__ import annotations

import math

from .options import (add_command, backend_of, check_sea_flags, emit, hydro_name,
                      model_options_of, omega_for, param_unit, parse_weights, progress_of, refuse,
                      sea_flags_text, sea_json, sea_result_lines, unit_keys)


def add_parser(sub) -> None:
    op = add_command(sub, "optimize", "optimal damper parameters by pattern search",
                     parents=("damped", "test_decay", "mass_ratio_required", "omega", "model",
                              "backend", "hydro", "sea_design", "json", "quiet"))
    op.add_argument("--objective", choices=("decay", "sea"), default="decay",
                    help="decay: the RMS of a free decay (--test); sea: heave and pitch "
                         "standard deviations in a JONSWAP sea (--hs, --tp), frequency domain")
    op.add_argument("--hs", type=float, help="significant wave height (m), with --objective sea")
    op.add_argument("--tp", type=float, help="peak period (s), with --objective sea")
    op.add_argument("--gamma", type=float, default=3.3, help="JONSWAP peak enhancement")
    op.add_argument("--cross-check", dest="cross_check", action="store_true",
                    help="confirm the optimum with differential evolution (default: off)")
    op.set_defaults(func=run)


def _run_sea(args) -> int:
    from floatdamp.harness.design.sea_design import SeaState, optimize_sea

    for flag, value in (("--test", args.test), ("--backend", args.backend),
                        ("--omega", args.omega)):
        if value is not None:
            refuse(flag, value, "no value with --objective sea (frequency domain, "
                   "coefficients of the --model)")
    if args.cross_check:
        refuse("--cross-check", True, "no cross-check with --objective sea")
    check_sea_flags(args.hs, args.tp, args.gamma, args.hydro)
    if args.max_stroke is not None:
        from floatdamp.errors import check_range

        check_range("--max-stroke", args.max_stroke, 0.0, math.inf, lo_open=True)
    flags = sea_flags_text(args.hs, args.tp, args.gamma)
    res = optimize_sea(args.config, args.mass_ratio,
                       [SeaState(args.hs, args.tp, args.gamma, source=flags)],
                       weights=parse_weights(args.weights), model=args.model,
                       options={k: v for k, v in model_options_of(args).items()},
                       hydro=args.hydro, max_stroke=args.max_stroke, progress=progress_of(args))
    res["model"] = args.model
    emit(sea_json(res), args.json, sea_result_lines(res))
    return 0


def run(args) -> int:
    from floatdamp.dynamics.model import SemisubModel

    if args.objective == "sea":
        return _run_sea(args)
    for flag in ("hs", "tp", "weights", "max_stroke"):
        if getattr(args, flag) is not None:
            refuse("--" + flag.replace("_", "-"), getattr(args, flag),
                   "no value with --objective decay (use --objective sea)")
    if args.test is None:
        refuse("--test", None, "heave or pitch with --objective decay")
    from floatdamp.harness.design.optimize import on_bounds, optimize_cell, search_bounds
    from floatdamp.harness.results import PARAMETER_KEYS, RMS_UNIT, rms_units

    mu = args.mass_ratio
    omega = omega_for(args, args.test)
    SemisubModel(args.config, mass_ratio=mu, omega=omega, hydro=args.hydro)
    backend = backend_of(args, ("baseline", args.config))
    opt = optimize_cell(args.config, args.test, mu, omega, backend, hydro=args.hydro,
                        with_cross_check=args.cross_check)
    unit = RMS_UNIT[args.test]
    box = search_bounds(mu, config=args.config)
    flags = on_bounds(opt.parameters, box)
    res = {"config": args.config, "test": args.test, "backend": backend.name,
           "model": args.model, "options": model_options_of(args),
           "mass_ratio": mu, "omega_rad_s": omega, "rms": rms_units(args.test, opt.rms),
           "baseline_rms": rms_units(args.test, opt.baseline_rms), "rms_unit": unit,
           "reduction_pct": opt.reduction_pct, "parameters": unit_keys(opt.parameters),
           "evaluations": opt.evaluations, "on_bound": flags,
           "bounds": {PARAMETER_KEYS[n]: list(box[n]) for n in opt.parameters},
           "hydro": hydro_name(args.hydro)}
    lines = [f"{args.config} {args.test}, mu = {mu:g}, omega = {omega:.4f} rad/s "
             f"({backend.name} backend, {opt.evaluations} evaluations)",
             "  " + ", ".join(f"{k} = {v:.6g} {param_unit(k)}"
                              for k, v in opt.parameters.items()),
             f"  RMS = {res['rms']:.6g} {unit} (baseline {res['baseline_rms']:.6g} {unit}), "
             f"reduction {opt.reduction_pct:.2f} %"]
    for f in flags:
        name, side = f.split(":")
        lo, hi = box[name]
        lines.append(f"  {name} is on the {side} search bound of [{lo:g}, {hi:g}] "
                     f"{param_unit(name)}: the optimum may lie beyond it")
    from floatdamp.harness.design.metrics import optimum_metrics

    d = optimum_metrics(args.config, args.test, mu, omega, opt.parameters,
                        options=model_options_of(args), hydro=args.hydro, backend=backend,
                        rms=lambda p: backend.rms(args.config, args.test, mu, omega, p))
    res["design"] = d
    tm, mis = d["tuned_mode"], d.get("mistuning_rms_change_pct", {})
    lines += [f"  stroke: max {d['stroke_max_m']:.3g} m, RMS {d['stroke_rms_m']:.3g} m (free "
              f"stroke in the column {d['free_stroke_m']:.3g} m"
              + (", EXCEEDED" if d["exceeds_free_stroke"] else "") + f"); peak damper force "
              f"{d['damper_force_max_N']:.3g} N",
              f"  tuned mode: T = {tm['period_s']:.3f} s, zeta = {tm['damping_ratio']:.3g}; "
              + ("RMS change with " + ", ".join(f"{k[:-4]} {k[-4:-1]} %: {v:+.2f} %"
                                                 for k, v in mis.items()) if mis else "")]
    if opt.cross_check:
        cc = dict(opt.cross_check)
        cc["rms"] = rms_units(args.test, cc["rms"])
        cc["parameters"] = unit_keys(cc["parameters"])
        res["cross_check"] = cc
        lines.append(f"  cross-check ({cc['optimizer']}): RMS = {cc['rms']:.6g} {unit}, "
                     f"{'agrees' if cc['agrees'] else 'FOUND A BETTER OPTIMUM'}")
    emit(res, args.json, lines)
    return 0
