"""The engine's numerical kernels (``fmu_src/native/kernels.c``) in this process, each C
function bound here once.

The package's Python computes with them wherever its numbers must be the native FMUs' (the
sea's refusals and components, the JONSWAP density, the dispersion relation, the catenary
lines' Newton), so that both are one code: ``tests/python_reference/`` holds their
independent references. The library is compiled on first use with gcc (the FMUs' flags,
the kernels exported) and kept by the content of its sources, in
``$XDG_CACHE_HOME/floatdamp/kernels`` (else ``~/.cache/floatdamp/kernels``; a temporary
folder when that cannot be written).
"""
from __future__ import annotations

import ctypes as ct
import functools
import hashlib
import os
import shutil
import subprocess
import tempfile
import threading
from pathlib import Path

import numpy as np

#: the C sources of the native FMUs (every FMU build compiles them from here)
NATIVE_DIR = Path(__file__).resolve().parents[2] / "native"
#: the numerical kernels every model that steps physics compiles (kernels.c includes the
#: generated catenary_forms.h)
KERNEL_FILES = ("kernels.c", "kernels.h", "catenary_forms.h")
#: gcc's flags for the native FMUs' shared objects: only the FMI functions (fmi2* or fmi3*)
#: are exported (the FMI headers mark them visible)
CFLAGS = ["-std=c99", "-O2", "-fPIC", "-shared", "-fvisibility=hidden", "-Wall", "-Wextra",
          "-Werror"]
#: libraries; ``-ldl`` only where dlopen is not in libc (glibc < 2.34)
LDLIBS = ["-lm", "-Wl,--as-needed", "-ldl"]

_DOUBLES = np.ctypeslib.ndpointer(dtype=np.float64, flags="C_CONTIGUOUS")
_D = ct.c_double


class KernelBuildError(OSError):
    """The kernels could not be compiled (no gcc, or no sources: not a source checkout)."""


class SeaRules(ct.Structure):
    """kernels.h's FdSeaRules."""
    _fields_ = [("band_lo", _D), ("band_hi", _D), ("max_steepness_regular", _D),
                ("max_steepness_jonswap", _D), ("gamma_lo", _D), ("gamma_hi", _D),
                ("g", _D), ("depth", _D)]


class CatenaryLine(ct.Structure):
    """kernels.h's FdCatenaryLine."""
    _fields_ = [("L", _D), ("w", _D), ("EA", _D), ("tol", _D), ("max_iter", ct.c_int)]


#: fd_dopri5's right-hand side: ``int f(void *ctx, const double *y, double *dy)``
DERIVATIVE = ct.CFUNCTYPE(ct.c_int, ct.c_void_p, ct.POINTER(_D), ct.POINTER(_D))

_SIGNATURES = {
    "fd_all_finite": (ct.c_int, [_DOUBLES, ct.c_int]),
    "fd_gauss_solve": (ct.c_int, [ct.c_int, _DOUBLES, ct.c_int, _DOUBLES]),
    "fd_expm": (ct.c_int, [ct.c_int, _DOUBLES, _DOUBLES]),
    "fd_symmetrise3": (None, [_DOUBLES]),
    "fd_piecewise_cubic": (_D, [_DOUBLES, ct.c_int, _DOUBLES, _D]),
    "fd_pairwise_sum": (_D, [_DOUBLES, ct.c_int]),
    "fd_splitmix64_uniform": (None, [ct.c_uint64, ct.c_int, _DOUBLES]),
    "fd_mt19937_uniform": (None, [ct.c_uint32, ct.c_long, _DOUBLES]),
    "fd_inverse_dft": (ct.c_int, [ct.c_long, _DOUBLES, _DOUBLES]),
    "fd_jonswap": (None, [_DOUBLES, ct.c_int, _D, _D, _D, _DOUBLES]),
    "fd_wavenumbers": (None, [_DOUBLES, ct.c_int, _D, _D, _DOUBLES]),
    "fd_sea_refusal": (ct.c_char_p, [ct.POINTER(SeaRules), ct.c_int, _D, _D, _D, _D, _D,
                                     ct.POINTER(_D), ct.c_char_p, ct.c_size_t]),
    "fd_jonswap_components": (_D, [ct.POINTER(SeaRules), _D, _D, _D, ct.c_uint64, _D, _D,
                                   ct.c_int, _DOUBLES, _DOUBLES, _DOUBLES, _DOUBLES]),
    "fd_catenary_residual": (None, [ct.POINTER(CatenaryLine), _D, _D, _D, _D, _DOUBLES]),
    "fd_catenary_guess": (None, [ct.POINTER(CatenaryLine), _D, _D, ct.POINTER(_D),
                                 ct.POINTER(_D)]),
    "fd_catenary_solve": (ct.c_int, [ct.POINTER(CatenaryLine), _D, _D, ct.POINTER(_D),
                                     ct.POINTER(_D)]),
    "fd_catenary_spread": (ct.c_int, [ct.POINTER(CatenaryLine), ct.c_int, _DOUBLES, _DOUBLES,
                                      _DOUBLES, _DOUBLES, _DOUBLES]),
    "fd_pose_points": (None, [ct.c_int, _DOUBLES, _D, _DOUBLES, _DOUBLES, _DOUBLES, _DOUBLES,
                              _DOUBLES]),
    "fd_moment_sum": (None, [ct.c_int, _DOUBLES, _DOUBLES, _DOUBLES]),
    "fd_dopri5": (ct.c_int, [ct.c_int, DERIVATIVE, ct.c_void_p, _DOUBLES, _D, ct.POINTER(_D),
                             ct.c_long, _DOUBLES]),
}
#: the flags the library is compiled with: the FMUs', its kernels exported
LIBRARY_FLAGS = [*CFLAGS, "-fvisibility=default"]


def _cache_folder() -> Path:
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "floatdamp" / "kernels"


def compiled_library(stem: str, source: Path, depends=(), flags=LIBRARY_FLAGS,
                     libs=LDLIBS, what: str = "floatdamp's numerical kernels") -> Path:
    """The shared library gcc makes of ``source`` (C) with ``flags`` and ``libs``, compiled
    when its content changed (``source``, the files it includes ``depends``, the flags and
    gcc's version) and kept by that content in the cache folder (module docstring).
    KernelBuildError, naming ``what``, without gcc, without the sources or without a folder
    to write."""
    if shutil.which("gcc") is None:
        raise KernelBuildError(f"{what}: compiled on first use, which needs a C compiler: "
                               "install gcc (Debian: apt-get install gcc)")
    sources = [Path(source), *map(Path, depends)]
    if not all(p.is_file() for p in sources):
        raise KernelBuildError(f"the C sources of {what} are not in {Path(source).parent}: "
                               "install floatdamp from a source checkout (pip install -e .)")
    h = hashlib.sha256(" ".join([*flags, *libs]).encode())
    h.update(subprocess.run(["gcc", "--version"], capture_output=True, text=True).stdout.encode())
    for p in sources:
        h.update(p.name.encode() + b"\0" + p.read_bytes())
    name = f"{stem}-{h.hexdigest()[:16]}.so"
    spare = Path(tempfile.gettempdir()) / f"floatdamp-kernels-{getattr(os, 'getuid', int)()}"
    for folder in (_cache_folder(), spare):
        try:
            folder.mkdir(parents=True, exist_ok=True)
        except OSError:
            continue
        if (folder / name).is_file() or os.access(folder, os.W_OK):
            break
    else:
        raise KernelBuildError(f"no folder to keep {what} in once compiled: {_cache_folder()} "
                               f"and {spare} cannot be written")
    path = folder / name
    if not path.is_file():
        fd, part = tempfile.mkstemp(prefix=f".{name}.", suffix=".part", dir=folder)
        os.close(fd)
        try:
            cmd = ["gcc", *flags, str(source), "-o", part, *libs]
            try:
                subprocess.run(cmd, check=True, capture_output=True, text=True, timeout=300)
            except subprocess.CalledProcessError as exc:
                raise KernelBuildError(f"gcc could not compile {source}: "
                                       + " ".join(exc.stderr.split())[:400]) from None
            os.replace(part, path)  # concurrent builds of one content both succeed
        finally:
            if os.path.exists(part):
                os.remove(part)
    return path


_LOCK = threading.Lock()


def library() -> ct.CDLL:
    """The kernels' shared library, compiled when its sources changed, every function's
    signature declared (loaded once per process)."""
    with _LOCK:
        return _library()


@functools.lru_cache(maxsize=1)
def _library() -> ct.CDLL:
    main, *rest = (NATIVE_DIR / f for f in KERNEL_FILES)
    lib = ct.CDLL(str(compiled_library("floatdamp_kernels", main, rest)))
    for fn_name, (restype, argtypes) in _SIGNATURES.items():
        fn = getattr(lib, fn_name)
        fn.restype, fn.argtypes = restype, argtypes
    return lib


def _doubles(x, shape=None, name="array") -> np.ndarray:
    """x as a C-contiguous float64 array (at least 1-d), of ``shape`` where given (-1: any
    length there): the kernels read exactly that much."""
    a = np.ascontiguousarray(x, dtype=np.float64)
    if shape is not None and (a.ndim != len(shape) or any(
            want not in (-1, got) for want, got in zip(shape, a.shape))):
        raise ValueError(f"{name} has the shape {a.shape}: expected "
                         f"{tuple('n' if d == -1 else d for d in shape)}")
    return a


# ---------------------------------------------------------------- draws and waves
def splitmix64_uniform(seed: int, n: int) -> np.ndarray:
    """``n`` uniform numbers in [0, 1) of SplitMix64 seeded with ``seed`` (modulo 2^64)."""
    out = np.empty(int(n))
    library().fd_splitmix64_uniform(int(seed) & (2 ** 64 - 1), int(n), out)
    return out


def jonswap(omega, hs: float, tp: float, gamma: float) -> np.ndarray:
    """JONSWAP density at ``omega`` (any shape; 0 where omega <= 0)."""
    w = np.asarray(omega, dtype=np.float64)
    flat = _doubles(w.ravel())
    out = np.empty_like(flat)
    library().fd_jonswap(flat, flat.size, float(hs), float(tp), float(gamma), out)
    return out.reshape(w.shape)


def wavenumbers(omega, g: float, depth: float) -> np.ndarray:
    """Wavenumbers (rad/m) of the (1-d) frequencies ``omega``, iterated together."""
    w = _doubles(np.asarray(omega, dtype=np.float64).ravel())
    out = np.empty_like(w)
    library().fd_wavenumbers(w, w.size, float(g), float(depth), out)
    return out


def sea_refusal(rules: SeaRules, model: int, height: float, period: float, gamma: float,
                lo: float, hi: float):
    """None, or ``(parameter, allowed values)`` of a refused sea (the JONSWAP peak
    period's range apart)."""
    value, allowed = _D(), ct.create_string_buffer(256)
    field = library().fd_sea_refusal(ct.byref(rules), int(model), float(height),
                                     float(period), float(gamma), float(lo), float(hi),
                                     ct.byref(value), allowed, len(allowed))
    return None if field is None else (field.decode(), allowed.value.decode())


def jonswap_components(rules: SeaRules, hs, tp, gamma, seed: int, lo, hi, n: int):
    """``(omega, amplitude, phase, d_omega)`` of the ``n`` components of a JONSWAP sea."""
    omega, amp, phase, work = np.empty(n), np.empty(n), np.empty(n), np.empty(2 * n)
    dw = library().fd_jonswap_components(ct.byref(rules), float(hs), float(tp), float(gamma),
                                         int(seed) & (2 ** 64 - 1), float(lo), float(hi),
                                         int(n), omega, amp, phase, work)
    return omega, amp, phase, dw


# ---------------------------------------------------------------- elastic catenary
def catenary_residual(line: CatenaryLine, H, V, xf, zf) -> tuple:
    """``(x - xF, z - zF, dx/dH, dx/dV, dz/dV)`` at the fairlead tensions ``(H, V)``."""
    r = np.empty(5)
    library().fd_catenary_residual(ct.byref(line), float(H), float(V), float(xf), float(zf), r)
    return tuple(float(v) for v in r)


def catenary_guess(line: CatenaryLine, xf, zf) -> tuple[float, float]:
    """Peyrot and Goulois' starting tensions ``(H, V)``."""
    H, V = _D(), _D()
    library().fd_catenary_guess(ct.byref(line), float(xf), float(zf), ct.byref(H), ct.byref(V))
    return H.value, V.value


def catenary_solve(line: CatenaryLine, xf, zf, H, V):
    """The fairlead tensions ``(H, V)`` by Newton from ``(H, V)``, or None."""
    h, v = _D(float(H)), _D(float(V))
    ok = library().fd_catenary_solve(ct.byref(line), float(xf), float(zf), ct.byref(h),
                                     ct.byref(v))
    return (h.value, v.value) if ok == 0 else None


def catenary_spread(line: CatenaryLine, anchors, x, start):
    """The lines from ``anchors`` to the fairleads ``x`` (both (n, 3), m), each solved from
    its row of ``start`` ((n, 2) float64 ``(H, V)``, not positive: none; the solutions are
    written back): ``(forces (n, 3) N, tensions (n,) N, 0)``, or ``(None, None, i + 1)`` for
    the first line no catenary reaches."""
    a = _doubles(anchors, (-1, 3), "anchors")
    n = a.shape[0]
    xs = _doubles(x, (n, 3), "fairleads")
    if not (isinstance(start, np.ndarray) and start.dtype == np.float64 and start.shape == (n, 2)
            and start.flags.c_contiguous):
        raise ValueError("start must be a C-contiguous float64 array of shape (n, 2): the "
                         "solutions are written back into it")
    f, tension = np.empty((n, 3)), np.empty(n)
    bad = library().fd_catenary_spread(ct.byref(line), n, a, xs, start, f, tension)
    return (f, tension, 0) if bad == 0 else (None, None, bad)


# ---------------------------------------------------------------- rigid-body points
def pose_points(offsets, zG: float, q, qd):
    """Positions and velocities ((n, 3) each) and levers ((n, 2): X', Z') of the body
    points of ``offsets`` ((n, 3) from the CG, m) on the planar pose ``q`` with rates ``qd``."""
    off = _doubles(offsets, (-1, 3), "offsets")
    n = off.shape[0]
    x, xd, lev = np.empty((n, 3)), np.empty((n, 3)), np.empty((n, 2))
    library().fd_pose_points(n, off, float(zG), _doubles(q, (3,), "q"), _doubles(qd, (3,), "qd"),
                             x, xd, lev)
    return x, xd, lev


def moment_sum(lev, forces) -> np.ndarray:
    """(3,) load about the CG of the forces ((n, 3), N) at the levers ((n, 2): X', Z')."""
    lv = _doubles(lev, (-1, 2), "levers")
    f = _doubles(forces, (lv.shape[0], 3), "forces")
    out = np.empty(3)
    library().fd_moment_sum(lv.shape[0], lv, f, out)
    return out
