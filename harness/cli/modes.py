"""``floatdamp modes``: natural periods, damping ratios and energy shares of the linear
model."""
from __future__ import annotations


import numpy as np

from .options import add_command, emit, model_kwargs


def add_parser(sub) -> None:
    mo = add_command(sub, "modes", "natural periods and damping ratios of the linear model",
                     parents=("config", "mass_ratio", "dampers", "params", "omega", "model",
                              "hydro", "json"))
    mo.set_defaults(func=run)


#: What the modes of a model with drag leave out.
MODES_DRAG_NOTE = ("the damping ratios leave out Morison drag: quadratic in velocity, it has "
                   "no linear part about rest, and its equivalent linear damping depends on "
                   "the motion's amplitude (a decay's: `floatdamp decay`, with its period and "
                   "damping ratio; a sea's: `floatdamp sea`)")


def run(args) -> int:
    from floatdamp.dynamics.model import SemisubModel
    from floatdamp.dynamics.modes import mode_shares, natural_modes
    from floatdamp.hydrodynamics.hydro import as_table

    kwargs = model_kwargs(args)
    kwargs["hydro"] = as_table(kwargs.get("hydro"))  # read once
    res = natural_modes(args.config, omega=args.omega, **kwargs)
    names, shares = [], []
    for T, w in zip(res["periods_s"], res["omega_rad_s"]):
        lin = SemisubModel(args.config, omega=w, **kwargs).linear()
        periods, _, V = lin.modes()
        s = mode_shares(lin, V[:, int(np.argmin(np.abs(periods - T)))])
        shares.append(s)
        names.append(max(s, key=s.get))
    # a platform motion that no mode is dominated by (the oc4 TID's pitch, whose energy sits
    # mostly in the dampers) names the mode with most of it: "pitch-damper"
    for dof in ("surge", "heave", "pitch"):
        if shares and dof not in names:
            j = max(range(len(shares)), key=lambda i: shares[i][dof])
            if shares[j][dof] >= 0.05 and names[j] == "damper":
                names[j] = f"{dof}-damper"
    res.update(mode_names=names, mode_shares=shares,
               mass_ratio=kwargs.get("mass_ratio") if args.config != "baseline" else None)
    drag = bool(kwargs.get("drag"))
    res["drag_included"] = False if drag else None
    if drag:
        res["note"] = MODES_DRAG_NOTE
    lines = [f"{args.config}: natural periods and damping ratios (linear model"
             + ("; WITHOUT drag damping" if drag else "") + ")"]
    width = max(6, *(len(n) for n in names)) if names else 6
    for T, z, w, name, s in zip(res["periods_s"], res["damping_ratios"], res["omega_rad_s"],
                                names, shares):
        mix = ", ".join(f"{g} {100 * v:.0f} %" for g, v in
                        sorted(s.items(), key=lambda kv: -kv[1]) if v >= 0.05)
        lines.append(f"  {name:{width}s}  T = {T:9.3f} s   zeta = {z:<10.4g}  "
                     f"(coefficients at {w:.4f} rad/s; energy {mix})")
    if drag:
        lines.append(f"  note: {MODES_DRAG_NOTE}")
    emit(res, args.json, lines)
    return 0
