"""``floatdamp hydro compute``: the OC4 hull's radiation coefficients from Capytaine."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from .options import HelpFormatter, Parser, add_command, fail, option_groups, refuse


def add_parser(sub) -> None:
    hydro = add_command(sub, "hydro", "hydrodynamic coefficients")
    hsub = hydro.add_subparsers(dest="hydro_command", required=True, parser_class=Parser,
                                metavar="SUBCOMMAND")
    hc = hsub.add_parser("compute", help="solve radiation for the OC4 hull with Capytaine",
                         parents=[option_groups()["quiet"]], formatter_class=HelpFormatter)
    hc.add_argument("--out", default="oc4_capytaine.nc", help="output NetCDF path")
    hc.add_argument("--panel-size", type=float, default=1.5, help="column panel size (m)")
    hc.add_argument("--omega-min", type=float, default=0.05, help="lowest frequency (rad/s)")
    hc.add_argument("--omega-step", type=float, default=0.05,
                    help="frequency step up to 1.5 rad/s (rad/s; 0.1 rad/s above)")
    hc.add_argument("--omega-max", type=float, default=2.0, help="highest frequency (rad/s)")
    hc.add_argument("--jobs", type=int, default=1, help="parallel Capytaine processes")
    hc.add_argument("--no-pontoons", action="store_true", dest="no_pontoons",
                    help="columns only (the lower pontoons add ~4.5 %% to A33; default: "
                         "pontoons meshed)")
    hc.add_argument("--braces", action="store_true",
                    help="also panel the inclined cross braces (default: hydrostatics only)")
    hc.set_defaults(func=run)


def run(args) -> int:
    from floatdamp.errors import check_range

    check_range("--panel-size", args.panel_size, 0.2, 10.0)
    check_range("--omega-min", args.omega_min, 0.0, 10.0, lo_open=True)
    check_range("--omega-step", args.omega_step, 0.0, 10.0, lo_open=True)
    check_range("--omega-max", args.omega_max, args.omega_min, 10.0)
    if args.jobs < 1:
        refuse("--jobs", args.jobs, "an integer >= 1")
    out = Path(args.out)
    if out.is_dir() or not out.parent.is_dir():
        refuse("--out", args.out, "a NetCDF file path in an existing folder")
    existed = out.exists()
    try:  # before an hour of solving, not after
        with open(out, "ab"):
            pass
    except OSError as exc:
        refuse("--out", args.out, f"a writable file path ({exc.strerror or exc})")
    finally:
        if not existed and out.exists() and out.stat().st_size == 0:
            out.unlink()
    try:
        from floatdamp.hydrodynamics import bem
        import capytaine  # noqa: F401
    except ImportError:
        return fail("Capytaine is not installed: pip install -e \".[bem]\"")

    top = min(1.5, args.omega_max)
    omegas = np.round(np.concatenate([np.arange(args.omega_min, top + 1e-9, args.omega_step),
                                      np.arange(1.6, args.omega_max + 1e-9, 0.1)]), 6)
    ds = bem.compute(omegas, panel_size=args.panel_size, n_jobs=args.jobs,
                     pontoons=not args.no_pontoons, braces=args.braces,
                     progress=not args.quiet)
    try:
        ds.to_netcdf(out)
    except OSError as exc:
        refuse("--out", args.out, f"a writable NetCDF file path ({exc.strerror or exc})")
    print(f"wrote {out}: {ds.sizes['omega']} frequencies, {ds.attrs['mesh_nb_faces']} panels")
    return 0
