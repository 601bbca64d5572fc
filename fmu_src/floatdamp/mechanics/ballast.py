"""Ballast compensation as a closed form: derived once here (sympy) and generated into Python
(``_generated/ballast.py``, committed) and C (the native FMUs' ``model.h``, at build).

With ballast compensation each damper replaces ballast of its own mass ``m_d = mu m1 / 3``
at its rest position: column top ``x_i`` (body frame), ``z_r = Lz - L_mass0`` above the CG.
The platform body keeps ``m1' = m1 - 3 m_d``; its own CG moves by ``zP = -3 m_d z_r / m1'``
so that the system CG (the coordinate origin) stays put; and, by parallel axes,
``J1' = J1 - m_d sum_i (x_i^2 + z_r^2) - 3 J_damper - m1' zP^2``.
"""
from __future__ import annotations

#: the closed form's arguments and results, in order
ARGUMENTS = ("m1", "J1", "J_damper", "mass_ratio", "x2", "x3", "x4", "Lz", "L_mass0")
RESULTS = ("m1_body", "J1_body", "zP")
FUNCTION = "ballast_parameters"


def expressions():
    """``(argument symbols, [m1', J1', zP])``."""
    import sympy as sp

    m1, J1, Jd, mu, x2, x3, x4, Lz, Lm = args = sp.symbols(ARGUMENTS, real=True)
    m_d = mu * m1 / 3
    z_r = Lz - Lm
    m_body = m1 - 3 * m_d
    zP = -3 * m_d * z_r / m_body
    J_body = J1 - m_d * sum(x ** 2 + z_r ** 2 for x in (x2, x3, x4)) - 3 * Jd - m_body * zP ** 2
    return args, [m_body, J_body, zP]


def render_python() -> str:
    """The generated Python module."""
    from .codegen import closed_forms_python

    args, exprs = expressions()
    return closed_forms_python("floatdamp.mechanics.ballast", [(FUNCTION, ARGUMENTS, exprs)])


def render_c() -> str:
    """The generated C function: ``ballast_parameters(a, out)`` with ``a`` the
    :data:`ARGUMENTS` and ``out`` the :data:`RESULTS`, in order."""
    from .codegen_c import closed_form_c

    args, exprs = expressions()
    lines = [f"/* {', '.join(RESULTS)} of {', '.join(ARGUMENTS)} (floatdamp.mechanics.ballast) */"]
    return "\n".join(lines + closed_form_c(FUNCTION, args, exprs)) + "\n"
