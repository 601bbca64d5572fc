"""The mechanics parameters of the body and the dampers as a closed form: derived once here
(sympy) and generated into Python (``_generated/ballast.py``, committed) and C (the native
FMUs' ``model.h``, at build). The equations' other parameters are the platform's (or the
FMU's) values of the same names; the network's own take its damper values.

Each damper mass is ``m_d = mu m1 / 3``. Without ballast compensation the dampers add to
the platform: the body keeps ``m1``, ``J1`` (about the system CG) and ``zP = 0``. With it
(and dampers, ``mu > 0``) each damper replaces ballast of its own mass at its rest position:
column top ``x_i`` (body frame), ``z_r = Lz - L_mass0`` above the CG. The platform body
keeps ``m1' = m1 - 3 m_d``; its own CG moves by ``zP = -3 m_d z_r / m1'`` so that the system
CG (the coordinate origin) stays put; and, by parallel axes,
``J1' = J1 - m_d sum_i (x_i^2 + z_r^2) - 3 J_damper - m1' zP^2``.
"""
from __future__ import annotations

#: the closed form's arguments (``ballast_compensation``: 1 on, 0 off) and its results, the
#: equations' parameters of those names, in order
ARGUMENTS = ("m1", "J1", "J_damper", "mass_ratio", "x2", "x3", "x4", "Lz", "L_mass0",
             "ballast_compensation")
RESULTS = ("m1", "J1", "zP", "m_damper")
FUNCTION = "body_parameters"


def expressions():
    """``(argument symbols, [m1 of the body, J1 of the body, zP, m_damper])``."""
    import sympy as sp

    m1, J1, Jd, mu, x2, x3, x4, Lz, Lm, ballast = args = sp.symbols(ARGUMENTS, real=True)
    m_d = mu * m1 / 3
    z_r = Lz - Lm
    m_body = m1 - 3 * m_d
    zP = -3 * m_d * z_r / m_body
    J_body = J1 - m_d * sum(x ** 2 + z_r ** 2 for x in (x2, x3, x4)) - 3 * Jd - m_body * zP ** 2
    replaces = sp.And(ballast > sp.Rational(1, 2), mu > 0)
    return args, [sp.Piecewise((m_body, replaces), (m1, True)),
                  sp.Piecewise((J_body, replaces), (J1, True)),
                  sp.Piecewise((zP, replaces), (0, True)), m_d]


def render_python() -> str:
    """The generated Python module."""
    from .codegen import closed_forms_python

    args, exprs = expressions()
    return closed_forms_python("floatdamp.mechanics.ballast", [(FUNCTION, ARGUMENTS, exprs)])


def render_c() -> str:
    """The generated C function: ``body_parameters(a, out)`` with ``a`` the
    :data:`ARGUMENTS` and ``out`` the :data:`RESULTS`, in order."""
    from .codegen_c import closed_form_c

    args, exprs = expressions()
    lines = [f"/* {', '.join(RESULTS)} of {', '.join(ARGUMENTS)} (floatdamp.mechanics.ballast) */"]
    return "\n".join(lines + closed_form_c(FUNCTION, args, exprs)) + "\n"
