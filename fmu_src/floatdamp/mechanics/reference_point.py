"""Planar rigid-body quantities moved from one reference point to another, as closed forms:
stated once here (sympy) and generated into Python (``_generated/reference_point.py``,
committed) and C (the native FMUs' ``model.h``, at build).

Surge-heave-pitch DOFs about a point P relate to those about a point Q of the same rigid
body by ``q_P = T q_Q`` with, for ``dx = x_P - x_Q`` and ``dz = z_P - z_Q`` (a small pitch
moves P by ``(dz theta, -dx theta)`` relative to Q)::

    T = [[1, 0, dz], [0, 1, -dx], [0, 0, 1]]

so a load about P acts about Q as ``T^T f`` and a matrix (added mass, damping, stiffness)
as ``T^T X T``; a row of a map into loads (the radiation memory's input) moves as ``r T``.
"""
from __future__ import annotations

#: the closed forms: (name, arguments, results)
FUNCTIONS = (
    ("rigid_transform", ("dx", "dz"), tuple(f"T{i}{j}" for i in range(3) for j in range(3))),
    ("moved_matrix", (*(f"X{i}{j}" for i in range(3) for j in range(3)), "dx", "dz"),
     tuple(f"Y{i}{j}" for i in range(3) for j in range(3))),
    ("moved_load", ("f0", "f1", "f2", "dx", "dz"), ("g0", "g1", "g2")),
)
#: the ones the native FMUs use (T itself is Python's: hydrodynamics.hydro.transform_matrix)
C_FUNCTIONS = ("moved_matrix", "moved_load")


def expressions():
    """``{name: (argument symbols, results)}`` of :data:`FUNCTIONS`."""
    import sympy as sp

    def T(dx, dz):
        return sp.Matrix([[1, 0, dz], [0, 1, -dx], [0, 0, 1]])

    out = {}
    for name, args, _ in FUNCTIONS:
        syms = sp.symbols(args, real=True)
        dx, dz = syms[-2:]
        if name == "rigid_transform":
            res = list(T(dx, dz))
        elif name == "moved_matrix":
            X = sp.Matrix(3, 3, syms[:9])
            res = list(T(dx, dz).T * X * T(dx, dz))
        else:
            res = list(T(dx, dz).T * sp.Matrix(syms[:3]))
        out[name] = (syms, res)
    return out


def render_python() -> str:
    """The generated Python module: each of :data:`FUNCTIONS` as a function of its
    arguments returning the tuple of its results (matrices row-major)."""
    from .codegen import closed_forms_python

    forms = expressions()
    return closed_forms_python("floatdamp.mechanics.reference_point",
                               [(name, args, forms[name][1]) for name, args, _ in FUNCTIONS])


def render_c() -> str:
    """The generated C functions ``name(a, out)`` of :data:`C_FUNCTIONS`: ``a`` the
    arguments, ``out`` the results, in order (matrices row-major)."""
    from .codegen_c import closed_form_c

    forms = expressions()
    lines = ["/* moved to another reference point (floatdamp.mechanics.reference_point) */"]
    for name in C_FUNCTIONS:
        lines += closed_form_c(name, *forms[name])
    return "\n".join(lines) + "\n"
