"""The platform's rigid-body outputs as closed forms: stated once here (sympy), linearised
about rest by sympy, and generated into Python (``_generated/outputs.py``, committed) and C
(the native FMUs' ``model.h``, at build).

Body frame about the CG (x downwind, z up, pitch theta1 positive tilting the tower
downwind); ``q = (x1, z1, theta1)`` the CG's surge, heave and pitch, ``_d`` and ``_dd`` their
rates and accelerations. The hub sits at body-frame height ``hub_lever`` (``hub_height - zG``)
above the CG, the tower base B at ``Z_B`` (``TOWER_BASE_HEIGHT - zG``); ``Sx, Sz, J_B`` are the
first moments and pitch inertia about B of the structure above it
(:data:`floatdamp.platform.TOWER_TOP`), ``F_hub`` the horizontal thrust at the hub (N, +x).

* ``hub_surge = x1 + hub_lever sin(theta1)``, ``hub_velocity`` its time derivative;
* ``tower_base_moment``: the fore-aft moment about B of the loads on the rigid structure
  above it (thrust, weight and the d'Alembert forces ``-m a``, ``-J theta1''``), positive
  tilting the tower downwind::

      M = (hub_lever - Z_B) cos(th) F_hub + (Sx cos(th) + Sz sin(th)) (g + z1'')
          - (Sz cos(th) - Sx sin(th)) x1'' - (J_B + Z_B Sz) th'' - Z_B Sx th'^2

  At rest ``M = g Sx`` (the rotor hangs upwind).

The linear model's outputs are the first-order Taylor expansion of these about rest
(``q = q' = q'' = 0``, ``F_hub = 0``), taken here by sympy, not written by hand.
"""
from __future__ import annotations

#: the closed forms' arguments and results, in order
ARGUMENTS = ("x1", "z1", "theta1", "x1_d", "z1_d", "theta1_d", "x1_dd", "z1_dd", "theta1_dd",
             "F_hub", "hub_lever", "Z_B", "g", "Sx", "Sz", "J_B")
RESULTS = ("hub_surge", "hub_velocity", "tower_base_moment")
FUNCTION, LINEAR_FUNCTION = "platform_outputs", "platform_outputs_linear"
#: the arguments the linearisation is about (the rest is data)
MOTION = ARGUMENTS[:10]


def expressions():
    """``(argument symbols, exact results, results linearised about rest)``."""
    import sympy as sp

    args = sp.symbols(ARGUMENTS, real=True)
    a = dict(zip(ARGUMENTS, args))
    th, thd = a["theta1"], a["theta1_d"]
    c, s = sp.cos(th), sp.sin(th)
    zb = a["Z_B"]
    exact = [
        a["x1"] + a["hub_lever"] * s,
        a["x1_d"] + a["hub_lever"] * c * thd,
        ((a["hub_lever"] - zb) * c * a["F_hub"]
         + (a["Sx"] * c + a["Sz"] * s) * (a["g"] + a["z1_dd"])
         - (a["Sz"] * c - a["Sx"] * s) * a["x1_dd"]
         - (a["J_B"] + zb * a["Sz"]) * a["theta1_dd"] - zb * a["Sx"] * thd ** 2),
    ]
    rest = {a[m]: 0 for m in MOTION}
    linear = [sp.collect(sp.expand(e.subs(rest) + sum(sp.diff(e, a[m]).subs(rest) * a[m]
                                                      for m in MOTION)), [a[m] for m in MOTION])
              for e in exact]
    return args, exact, linear


def render_python() -> str:
    """The generated Python module: ``platform_outputs(*ARGUMENTS)`` and
    ``platform_outputs_linear(*ARGUMENTS)``, each the tuple :data:`RESULTS`."""
    from .codegen import closed_forms_python

    args, exact, linear = expressions()
    return closed_forms_python("floatdamp.mechanics.outputs", [
        (FUNCTION, ARGUMENTS, exact), (LINEAR_FUNCTION, ARGUMENTS, linear)])


def render_c() -> str:
    """The generated C functions ``platform_outputs(a, out)`` and
    ``platform_outputs_linear(a, out)``: ``a`` the :data:`ARGUMENTS`, ``out`` the
    :data:`RESULTS`, in order."""
    from .codegen_c import closed_form_c

    args, exact, linear = expressions()
    lines = [f"/* {', '.join(RESULTS)} of {', '.join(ARGUMENTS)} (floatdamp.mechanics.outputs) */"]
    lines += closed_form_c(FUNCTION, args, exact)
    lines.append("/* the same linearised about rest */")
    lines += closed_form_c(LINEAR_FUNCTION, args, linear)
    return "\n".join(lines) + "\n"
