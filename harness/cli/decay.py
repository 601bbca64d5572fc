"""``floatdamp decay``: one free decay of the protocol, its RMS, period and damping ratio."""
from __future__ import annotations


from .options import (NO_OMEGA_CUMMINS, add_command, backend_of, damper_values, emit, fail,
                      hydro_name, json_number, model_kwargs, model_options_of, nonlinear,
                      omega_for, refuse, typed_dampers, unit_keys, uses_cummins)


def add_parser(sub) -> None:
    de = add_command(sub, "decay", "one free decay and its RMS",
                     parents=("config", "test", "mass_ratio", "dampers", "params", "omega",
                              "model", "backend", "hydro", "json", "quiet"))
    de.add_argument("--csv", metavar="FILE",
                    help="write the time series (time_s, surge_m, heave_m, pitch_deg and the "
                         "strokes stroke_2_m..stroke_4_m with dampers) of the same model: the "
                         "engine's time stepping, or with --backend exact its exact linear step")
    de.set_defaults(func=run)


def run(args) -> int:
    from floatdamp.dynamics.model import SemisubModel
    from floatdamp.harness.evaluation.backends import AGREEMENT, agrees_with_exact
    from floatdamp.harness.evaluation.fmu_runner import FMURunError
    from floatdamp.harness.results import RMS_UNIT, rms_units

    kw = model_kwargs(args)
    mu = kw.get("mass_ratio")
    cummins = uses_cummins(args)
    if cummins and args.omega is not None:
        refuse("--omega", args.omega, NO_OMEGA_CUMMINS)
    omega = omega_for(args, args.test)  # with Cummins unused by the model, passed along
    params = damper_values(args.config, kw)
    SemisubModel(args.config, mass_ratio=mu, omega=omega, hydro=args.hydro, params=params)
    backend = backend_of(args, (args.config,))
    try:
        rms = backend.rms(args.config, args.test, mu, omega, params)
    except FMURunError as exc:
        typed = typed_dampers(args) or "these damper values"
        return fail(f"{typed} not allowed with --backend {backend.name}: the FMU refused the "
                    f"run ({' '.join(str(exc).split())[:200]}); use --backend exact")
    options = model_options_of(args)
    if backend.name not in ("exact", "core") and not nonlinear(options):
        ok, exact = agrees_with_exact(backend, args.config, args.test, mu, omega, params, rms,
                                      hydro=args.hydro)
        if not ok:
            typed = typed_dampers(args) or "these damper values"
            return fail(f"{typed} not allowed with --backend {backend.name}: its time "
                        f"stepping gives RMS {rms_units(args.test, rms):.7g} against the "
                        f"exact {rms_units(args.test, exact):.7g} {RMS_UNIT[args.test]} "
                        f"(more than {AGREEMENT:g} apart; the damper is too stiff for a "
                        "matrix-exponential step); use --backend exact")
    unit = RMS_UNIT[args.test]
    # period and damping from the time series (the exact backend's own linear step, or
    # the engine's)
    from floatdamp.dynamics.analysis import log_decrement_damping, zero_upcrossing_period
    from floatdamp.harness.evaluation.backends import CoreBackend

    stepper = backend if backend.name == "exact" else CoreBackend(args.hydro, options)
    traj = backend.last_trajectory if getattr(backend, "last_trajectory", None) else \
        stepper.trajectory(args.config, args.test, mu, omega, params)
    x = traj.heave if args.test == "heave" else traj.pitch
    period, zeta = zero_upcrossing_period(traj.t, x), log_decrement_damping(traj.t, x)
    if args.csv:
        from floatdamp.harness.evaluation.backends import decay_columns
        from floatdamp.harness.files import write_csv_columns

        write_csv_columns("--csv", args.csv, decay_columns(traj, args.config != "baseline"))
    res = {"config": args.config, "test": args.test, "backend": backend.name,
           "model": args.model, "options": {k: v for k, v in options.items()},
           "mass_ratio": mu, "omega_rad_s": None if cummins else omega,
           "parameters": unit_keys(params),
           "rms": rms_units(args.test, rms), "rms_unit": unit,
           "period_s": json_number(period), "damping_ratio": json_number(zeta),
           "hydro": hydro_name(args.hydro)}
    coeffs = "Cummins radiation" if cummins else f"omega = {omega:.4f} rad/s"
    emit(res, args.json, [f"{args.config} {args.test} decay ({backend.name} backend, "
                          f"{coeffs}): RMS = {res['rms']:.6g} {unit}"])
    return 0
