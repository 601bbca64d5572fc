"""``floatdamp sea``: standard deviations in a JONSWAP sea, in the frequency domain, and the
response amplitude operators."""
from __future__ import annotations


from .options import (NO_OMEGA_CUMMINS, add_command, check_out_file, check_sea_flags,
                      damper_values, emit, model_kwargs, named_sea_error, param_unit, refuse,
                      sea_flags_text, unit_keys, uses_cummins)


def add_parser(sub) -> None:
    se = add_command(sub, "sea", "standard deviations in a JONSWAP sea, frequency domain "
                     "(linearised model; drag by stochastic equivalent linearisation)",
                     parents=("config", "mass_ratio", "dampers", "params", "omega", "model",
                              "hydro", "json"))
    se.add_argument("--hs", type=float, required=True, help="significant wave height (m)")
    se.add_argument("--tp", type=float, required=True, help="peak period (s)")
    se.add_argument("--gamma", type=float, default=3.3, help="JONSWAP peak enhancement, [1, 7]")
    se.add_argument("--rao", metavar="FILE",
                    help="also write the response amplitude operators as CSV: per frequency "
                         "(omega_rad_s, period_s) the surge, heave (m per m of wave amplitude) "
                         "and pitch (deg per m) magnitude and phase (deg, lead over the wave "
                         "elevation at x = 0), at the CG (_cg_) and at the still-water "
                         "reference point (_swl_); with drag at this sea's linearisation")
    se.set_defaults(func=run)


def run(args) -> int:
    from floatdamp.dynamics.model import DEFAULT_OMEGA
    from floatdamp.dynamics.spectral import (OUTPUT_POINTS, response_amplitude_operators,
                                             sea_response)
    from floatdamp.errors import FloatdampInputError

    kwargs = model_kwargs(args)
    cummins = uses_cummins(args)
    if args.omega is not None:
        if cummins:
            refuse("--omega", args.omega, NO_OMEGA_CUMMINS)
        kwargs["omega"] = args.omega
    check_sea_flags(args.hs, args.tp, args.gamma, args.hydro, calm_ok=True)
    rao = check_out_file("--rao", args.rao) if args.rao else None
    try:
        res = sea_response(args.config, hs=args.hs, tp=args.tp, gamma=args.gamma,
                           **dict(kwargs))
        table = response_amplitude_operators(args.config, res, **dict(kwargs)) if rao else None
    except FloatdampInputError as exc:
        raise named_sea_error(exc, sea_flags_text(args.hs, args.tp, args.gamma),
                              args) from None
    params = damper_values(args.config, kwargs)
    omega = None if cummins else kwargs.get("omega", DEFAULT_OMEGA)
    res.update(model=args.model, mass_ratio=kwargs.get("mass_ratio"),
               parameters=unit_keys(params), omega_rad_s=omega,
               points={k: v for k, v in OUTPUT_POINTS.items() if k in res["std"]},
               rao_csv=str(rao) if rao else None)
    if rao:
        from floatdamp.harness.files import write_csv_columns

        write_csv_columns("--rao", rao, table)
        res["rao_frequencies"] = len(table["omega_rad_s"])
    std = res["std"]
    coeffs = ("Cummins radiation" if cummins else
              f"coefficients at omega = {omega:.4f} rad/s")
    lines = [f"{args.config} in a JONSWAP sea Hs {args.hs:g} m, Tp {args.tp:g} s, gamma "
             f"{args.gamma:g} ({args.model} model, linearised, {coeffs}; {res['grid_points']} "
             f"frequencies over {res['band_rad_s'][0]:.3f}-{res['band_rad_s'][1]:.3f} rad/s"
             + (f", drag linearised in {res['drag_iterations']} iterations" if
                res["drag_iterations"] else "") + ")"]
    if params:
        lines.append(f"  dampers: mu = {res['mass_ratio']:g}, " + ", ".join(
            f"{k} = {v:g} {param_unit(k)}" for k, v in params.items()))
    lines.append("  standard deviations:")
    lines += [f"  {k:28s} {v:.6g}" + (f"  ({OUTPUT_POINTS[k]})" if k in OUTPUT_POINTS
                                       and k.startswith("surge") else "")
              for k, v in std.items()]
    if rao:
        lines.append(f"  RAOs (per metre of wave amplitude, CG and still-water point) at "
                     f"{res['rao_frequencies']} frequencies: {rao}")
    emit(res, args.json, lines)
    return 0
