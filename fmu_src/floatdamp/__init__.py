"""floatdamp physics core: platform, hydrodynamics, damper networks, equations of motion.

Imports only numpy and scipy at module load (xarray, sympy, Capytaine lazily). The Python
FMUs carry none of it but its binding of the compiled engine (``engine/compiled.py``).
"""
__version__ = "0.1.0"
