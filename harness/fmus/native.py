"""Build the native FMUs: C generated from the same sympy derivation, compiled with gcc.

Each FMU is a source FMU (``sources/``: the co-simulation frame that every FMU of floatdamp
shares, ``fmu_src/native/frame.c/.h``, with its FMI 2.0 layer ``fmi2_frame.c`` (FMI 3.0:
``fmi3_frame.c``), the numerical kernels ``kernels.c/.h``, the Semisub model
``semisub_model.c`` with its modules per physics (``semisub.h``), the MoorDyn run-time module ``moordyn_runtime.c/.h``, a generated
``model.h`` and the FMI headers that fmpy ships) with a compiled
``binaries/linux64/<ModelIdentifier>.so`` that depends on libc and libm only (and, where
mingw-w64 is installed, ``binaries/win64/<ModelIdentifier>.dll``, :mod:`floatdamp.harness.fmus.win64`).
Variables, names, units, defaults and value references are those of the Python FMUs (one variable
table, :mod:`floatdamp.engine.variables`). Everything numeric comes from the Python core,
printed with 17 significant digits (exact round trip), so no coefficient exists twice:

* the hydrodynamic table (interpolated at ``hydro_omega`` inside the FMU), the
  infinite-frequency added mass and the Cummins radiation state space
  (:class:`~floatdamp.hydrodynamics.radiation.RadiationStateSpace`, about the data's
  reference point; the FMU moves it to the CG of its ``zG``);
* the Morison drag strips, :meth:`floatdamp.hydrodynamics.drag.MorisonDrag.strip_table`;
* the sea state's constants (:mod:`floatdamp.hydrodynamics.waves`), the wave excitation of
  the data (``HydroTable.X``, about its reference point) and the drag points' still-water
  positions where the waves' water velocity is taken (:func:`waves_header`);
* the MoorDyn coupling: fairleads and anchors of
  :data:`floatdamp.hydrodynamics.mooring.OC4_MOORING`, the MoorDyn input written by
  :func:`~floatdamp.hydrodynamics.mooring.write_moordyn_input` (shipped in ``resources/``),
  the wheel's MoorDyn library (:func:`~floatdamp.hydrodynamics.mooring.moordyn_shared_library`,
  BSD-3-Clause, shipped in ``binaries/linux64/`` with its license in
  ``documentation/licenses/``) and the layout of its serialised state (which words are
  counts), used by the FMU to validate MoorDyn words inside FMU states;
* the quasi-static catenary lines (``mooring_model = 3``): the line's length, wet weight
  and EA, Newton's limits and each line's tensions at rest from
  :func:`~floatdamp.hydrodynamics.mooring.rest_tensions` (:func:`catenary_header`).

The MoorDyn library (and, through it, libstdc++) is loaded at run time only by instances
with ``mooring_model = 2``; the catenary lines are plain C.
"""
from __future__ import annotations

import functools
import hashlib
import math
import shutil
import subprocess
import tempfile
import uuid
import zipfile
from pathlib import Path
from xml.etree.ElementTree import Element, SubElement, indent, tostring

from scipy.interpolate import PchipInterpolator

import floatdamp
from floatdamp.mechanics import ballast, outputs as output_forms, reference_point
from floatdamp.dynamics.model import (MOORING_MODELS, NONLINEAR_MOORINGS, RADIATION_MODELS,
                                      TUNABLES, UNITS, generated)
from floatdamp.mechanics.derive import COLUMN_NAMES, parameter_names
from floatdamp.mechanics.networks import CONFIGS, fingerprint, network, tag_suffix
from floatdamp.hydrodynamics.hydro import OC4_MOORING_STIFFNESS_SWL, as_table, displaced_volume
from floatdamp.platform import OC4, TOWER_BASE_HEIGHT, TOWER_TOP
from floatdamp.engine.variables import model_name, value_range, variables_for
from floatdamp.engine.kernels import CFLAGS, KERNEL_FILES, LDLIBS  # noqa: F401 (re-export)
from floatdamp.harness import files
from floatdamp.harness.fmus import win64
from floatdamp.harness.fmus.sources import (  # noqa: F401 (re-export)
    NATIVE_DIR, build_each, core_tag, fmi_headers_dir)

#: the numerical kernels every model that steps physics compiles (kernels.c includes the
#: generated catenary_forms.h)
KERNEL_FILES = ("kernels.c", "kernels.h", "catenary_forms.h")
#: the FMI versions a native FMU is built for, and the frame's layer for each
FMI_LAYERS = {2: "fmi2_frame.c", 3: "fmi3_frame.c"}
#: the FMI headers (from fmpy) each version compiles with; the frame speaks FMI 2.0's types
FMI_HEADERS = {2: ("fmi2Functions.h", "fmi2FunctionTypes.h", "fmi2TypesPlatform.h"),
               3: ("fmi3Functions.h", "fmi3FunctionTypes.h", "fmi3PlatformTypes.h",
                   "fmi2FunctionTypes.h", "fmi2TypesPlatform.h")}


#: the binaries' folder of this platform in each FMI version (FMI 3.0: <arch>-<sys>)
BINARY_FOLDER = {2: "linux64", 3: "x86_64-linux"}
#: the Windows binaries' folder (floatdamp.harness.fmus.win64: cross-built when mingw-w64 is installed)
WIN64_FOLDER = {2: "win64", 3: "x86_64-windows"}


#: the Semisub model: one module per physics behind its shared header, and the model itself
SEMISUB_FILES = ("semisub.h", "semisub_hydro.c", "semisub_waves.c", "semisub_drag.c",
                 "semisub_mooring.c", "semisub_values.c", "semisub_states.c", "semisub_dynamics.c",
                 "semisub_model.c")


def c_files(fmi: int = 2) -> tuple[str, ...]:
    """Every file of the native implementation copied into ``sources/`` (C files compiled):
    the frame and its FMI layer, the numerical kernels, the Semisub model and the MoorDyn
    run-time module."""
    return ("frame.c", "frame.h", FMI_LAYERS[fmi], *KERNEL_FILES, *SEMISUB_FILES,
            "moordyn_runtime.c", "moordyn_runtime.h")


C_FILES = c_files(2)
#: the MoorDyn input's name in ``resources/``
MOORDYN_INPUT = "oc4_moordyn.txt"
#: native-FMU bounds of the MoorDyn coupling (see check_mooring_domain in semisub_model.c):
#: fairlead speed (m/s), line-node distance from the origin (m) and speed (m/s), and the
#: largest real accepted in a MoorDyn state word
from floatdamp.hydrodynamics.mooring import MAX_FAIRLEAD_SPEED as MOORDYN_MAX_SPEED  # noqa: E402
MOORDYN_NODE_MAX_DISTANCE = 1.0e5
MOORDYN_NODE_MAX_SPEED = 1.0e4
MOORDYN_REAL_MAX = 1.0e15
_ROLE_NAMES = ("mass_ratio", "hydro_omega", "x1_0", "z1_0", "theta1_0",
               "nonlinear", "radiation_model", "viscous_drag", "mooring_model",
               "ballast_compensation", "m1", "J1",
               "J_damper", "Lx", "Lz", "L_mass0", "L_inter0", "zG", "F_surge", "F_heave",
               "M_pitch", "F_hub", "surge", "heave", "pitch", "surge_velocity", "heave_velocity",
               "pitch_velocity", "stroke_2", "damper_force_2", "hub_surge", "hub_velocity",
               "wave_model", "wave_height", "wave_period", "wave_gamma", "wave_seed",
               "wave_steady_start",
               "wave_elevation", "tower_base_moment", "fairlead_tension_1")
_TYPE_CODES = {"Real": "TYPE_REAL", "Integer": "TYPE_INTEGER", "Boolean": "TYPE_BOOLEAN"}  # frame.h


def _c_double(v: float) -> str:
    if v == float("inf"):
        return "HUGE_VAL"
    if v == float("-inf"):
        return "(-HUGE_VAL)"
    return repr(float(v))


def _c_string(s: str) -> str:
    return '"' + s.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n") + '"'


def _allowed_text(v) -> str:
    """The allowed values of one variable, as the FMU's messages print them."""
    if v.causality == "input":
        return "a finite value"
    if v.type == "Integer":
        return f"an integer from {v.min:g} to {v.max:g}"
    if v.type == "Boolean":
        return "true or false"
    return v.allowed()


def _c_list(values, fmt=None) -> str:
    return ", ".join(fmt(v) if fmt else _c_double(v) for v in values)


def _c_rows(name: str, ctype: str, data, dims: str) -> str:
    """``static const ctype name[dims] = {{...}, ...};`` of a 2-D array."""
    rows = ["{" + _c_list(row) + "}" for row in data]
    return f"static const {ctype} {name}{dims} = {{\n    " + ",\n    ".join(rows) + "};"


def radiation_header(table) -> list[str]:
    """The Cummins radiation of the data about its reference point: ``A_inf`` (3, 3) and the
    memory state space (``RAD_A`` sparse by rows, ``RAD_B`` (nr, 3), ``RAD_C`` (3, nr)),
    :class:`~floatdamp.hydrodynamics.radiation.RadiationStateSpace`. ``HYD_NR 0`` when the
    data has no infinite-frequency limit (the FMU then refuses ``radiation_model = 1``)."""
    import numpy as np

    if table.A_inf is None:
        return ["#define HYD_NR 0", "static const double HYD_AINF[9] = {0};",
                "static const int RAD_A_ROW[1] = {0};", "static const int RAD_A_COL[1] = {0};",
                "static const double RAD_A_VAL[1] = {0};",
                "static const double RAD_B[1][3] = {{0}};", "static const double RAD_C[3][1] = {{0}, {0}, {0}};"]
    table.radiation_state_space(OC4)  # makes the fit if the data carries none (cached)
    ss = table.radiation
    A, B, C = (np.asarray(m, float) for m in (ss.A, ss.B, ss.C))
    nr = A.shape[0]
    rows, cols, vals = [0], [], []
    for i in range(nr):
        nz = np.flatnonzero(A[i])
        cols += nz.tolist()
        vals += A[i, nz].tolist()
        rows.append(len(cols))
    return [f"/* Cummins radiation about HYD_REF ({ss.info.get('method', 'fit')}; orders "
            f"{ss.orders}) */",
            f"#define HYD_NR {nr}",
            "static const double HYD_AINF[9] = {" + _c_list(np.asarray(table.A_inf).ravel()) + "};",
            f"static const int RAD_A_ROW[{nr + 1}] = {{{_c_list(rows, str)}}};",
            f"static const int RAD_A_COL[{len(cols)}] = {{{_c_list(cols, str)}}};",
            f"static const double RAD_A_VAL[{len(vals)}] = {{{_c_list(vals)}}};",
            _c_rows("RAD_B", "double", B, f"[{nr}][3]"),
            _c_rows("RAD_C", "double", C, f"[3][{nr}]")]


def drag_header() -> list[str]:
    """The Morison drag strips of :class:`~floatdamp.hydrodynamics.drag.MorisonDrag` (OC4
    platform, zG = ``DRAG_ZG``), from its :meth:`strip_table`: (x, z) rows of the strip start
    relative to the CG, its extent, the unit axis or face normal, its y component, and the
    coefficients (N s^2/m^2). Strips first, then the faces with axial drag."""
    from floatdamp.hydrodynamics.drag import MorisonDrag

    drag = MorisonDrag(OC4)
    t = drag.strip_table()
    xz = lambda a: a[:, [0, 2]].T  # noqa: E731
    return ["/* Morison drag strips: floatdamp.hydrodynamics.drag.MorisonDrag(OC4).strip_table() */",
            f"#define DRAG_NP {drag.n_points}", f"#define DRAG_NSTRIPS {drag.n_strips}",
            f"#define DRAG_ZG {_c_double(OC4.zG)}",
            _c_rows("DRAG_A", "double", xz(t["end_a"]), "[2][DRAG_NP]"),
            _c_rows("DRAG_D", "double", xz(t["delta"]), "[2][DRAG_NP]"),
            _c_rows("DRAG_T", "double", xz(t["axis"]), "[2][DRAG_NP]"),
            "static const double DRAG_TY[DRAG_NP] = {" + _c_list(t["axis"][:, 1]) + "};",
            "static const double DRAG_KT[DRAG_NP] = {" + _c_list(t["k_transverse"]) + "};",
            "static const double DRAG_KA[DRAG_NP] = {" + _c_list(t["k_axial"]) + "};"]


#: gammas of the JONSWAP period table (over waves.GAMMA_RANGE), and how far beyond its
#: interpolated range (relative) the FMU still accepts a peak period: more than the table's
#: interpolation error (2.5e-6 for the shipped data), so the FMU never refuses a sea that
#: :class:`~floatdamp.hydrodynamics.waves.Sea` accepts
JONSWAP_TABLE_POINTS = 61
JONSWAP_TABLE_TOL = 1e-5


@functools.lru_cache(maxsize=8)
def jonswap_period_table(lo: float, hi: float):
    """``(gamma, t_min, t_max)`` (n,) each: the JONSWAP peak periods a sea may have for data
    on ``lo``-``hi`` rad/s (:meth:`~floatdamp.hydrodynamics.waves.Sea.jonswap_period_range`),
    at :data:`JONSWAP_TABLE_POINTS` gammas; where no period is accepted, an empty range
    (``t_min > t_max`` around the middle period)."""
    import numpy as np

    from floatdamp.hydrodynamics import waves

    gamma = np.linspace(*waves.GAMMA_RANGE, JONSWAP_TABLE_POINTS)
    t = np.array([waves.Sea.jonswap_period_range(g, (lo, hi)) for g in gamma])
    none = t[:, 0] >= t[:, 1]
    t[none, 0], t[none, 1] = t[none, 0] * 1.001, t[none, 1] * 0.999
    return gamma, t[:, 0], t[:, 1]


def _c_pchip(x, y) -> str:
    """scipy's PCHIP of ``y(x)`` as a C initialiser ``{{c3, c2, c1, c0}, ...}``, one
    ``[4]`` per interval, highest power first (``fd_piecewise_cubic`` evaluates it)."""
    c = PchipInterpolator(x, y).c  # (4, n - 1)
    return "{" + ", ".join("{" + ", ".join(_c_double(v) for v in c[:, k]) + "}"
                           for k in range(c.shape[1])) + "}"


def _jonswap_table_rows(omega_range) -> list[str]:
    """The JONSWAP period table as model.h carries it: the gammas and scipy's PCHIP
    coefficients of t_min and t_max [interval][power] (the C evaluates them)."""
    gamma, t_min, t_max = jonswap_period_table(*(float(w) for w in omega_range))
    rows = [f"static const double WAVE_TP_GAMMA[WAVE_TP_N] = {{{', '.join(map(_c_double, gamma))}}};"]
    for name, t in (("WAVE_TP_MIN", t_min), ("WAVE_TP_MAX", t_max)):
        rows.append(f"static const double {name}[WAVE_TP_N - 1][4] = "
                    f"{_c_pchip(gamma, t)};")
    return rows


def waves_header(table) -> list[str]:
    """The sea-state constants of :mod:`floatdamp.hydrodynamics.waves` and of the engine
    (:data:`floatdamp.engine.schedule.WAVE_SUBSTEP`), the water depth and gravity of the
    dispersion relation (the FMU platform's, :class:`~floatdamp.platform.Platform`), the
    wave excitation of the data about ``HYD_REF`` in its stored (Capytaine) convention,
    ``HYD_XRE``/``HYD_XIM`` [omega][Surge, Heave, Pitch] (``HYD_HAS_EXCITATION 0`` when the
    data has none: the FMU then refuses seas that are not still water), and the drag points'
    still-water positions (x, z), ``MorisonDrag(OC4).strip_points((0, 0, 0))``, where the
    water velocity of the waves is taken (the body frame's points do not depend on zG)."""
    from floatdamp.engine import schedule
    from floatdamp.hydrodynamics import waves
    from floatdamp.hydrodynamics.drag import MorisonDrag

    lines = ["/* Waves: floatdamp.hydrodynamics.waves and floatdamp.engine.schedule.WAVE_SUBSTEP */",
             f"#define WAVE_N_COMPONENTS {int(waves.N_COMPONENTS)}",
             f"#define WAVE_BAND_LO {_c_double(waves.BAND[0])}",
             f"#define WAVE_BAND_HI {_c_double(waves.BAND[1])}",
             f"#define WAVE_MAX_VARIANCE_OUTSIDE {_c_double(waves.MAX_VARIANCE_OUTSIDE)}",
             f"#define WAVE_MAX_STEEPNESS_REGULAR {_c_double(waves.MAX_STEEPNESS_REGULAR)}",
             f"#define WAVE_MAX_STEEPNESS_JONSWAP {_c_double(waves.MAX_STEEPNESS_JONSWAP)}",
             f"#define WAVE_GAMMA_LO {_c_double(waves.GAMMA_RANGE[0])}",
             f"#define WAVE_GAMMA_HI {_c_double(waves.GAMMA_RANGE[1])}",
             f"#define WAVE_TP_N {JONSWAP_TABLE_POINTS}",
             f"#define WAVE_TP_TOL {_c_double(JONSWAP_TABLE_TOL)}",
             *_jonswap_table_rows(table.frequency_range),
             f"#define WAVE_SUBSTEP {_c_double(schedule.WAVE_SUBSTEP)}",
             f"#define MAX_STEP {_c_double(schedule.MAX_STEP)} /* s: engine.schedule.MAX_STEP */",
             f"#define WAVE_DEPTH {_c_double(OC4.water_depth)}",
             f"#define WAVE_G {_c_double(OC4.g)}",
             f"#define HYD_SOURCE {_c_string(str(table.attrs.get('source', '?')))}"]
    if table.X is None:
        lines += ["#define HYD_HAS_EXCITATION 0",
                  "static const double HYD_XRE[1][3] = {{0}};",
                  "static const double HYD_XIM[1][3] = {{0}};"]
    else:
        lines += ["#define HYD_HAS_EXCITATION 1",
                  _c_rows("HYD_XRE", "double", table.X.real, "[HYD_NW][3]"),
                  _c_rows("HYD_XIM", "double", table.X.imag, "[HYD_NW][3]")]
    p0 = MorisonDrag(OC4).strip_points((0.0, 0.0, 0.0))
    lines.append(_c_rows("DRAG_P0", "double", p0[:, [0, 2]].T, "[2][DRAG_NP]"))
    return lines


def moordyn_layout(words, n_points: int, n_lines: int) -> list[tuple[int, int]]:
    """(position, value) of every count word in a serialised MoorDyn 2.7 state of a system
    with ``n_points`` points, ``n_lines`` lines, no bodies or rods, and the RK2 scheme; the
    other words are reals.

    The grammar is MoorDyn's own (FloatingArrayDesign/MoorDyn v2.7.1, commit 319ff99):
    ``MoorDyn::Serialize`` (source/MoorDyn2.cpp) = count npW, the time integrator, the
    points, the lines. RK2 is ``SchemeBase<2, 2>`` (source/Time.hpp): its time, then two
    states and two derivatives, each a ``State`` (source/State.cpp: a count n, then n
    matrices, each rows, cols and rows x cols reals, source/IO.hpp). ``Point::Serialize``
    (source/Point.cpp): five vectors and one 3 x 3 matrix, 24 reals. ``Line::Serialize``
    (source/Line.cpp): its time, then r, rd, q, qs (vectors of 3-vectors), l, lstr, ldstr,
    Kurv (vectors of reals), M (vector of 3 x 3), V (reals), T, Td, Bs, W, Dp, Dq, Ap, Aq,
    B, Fnet (vectors of 3-vectors), F (reals); each vector is a count, then its items.
    Raises RuntimeError when ``words`` do not follow it to the last word.
    """
    words = [int(w) for w in words]
    pos = 0
    counts = []

    def count():
        nonlocal pos
        if pos >= len(words):
            raise RuntimeError("MoorDyn state shorter than its layout")
        counts.append((pos, words[pos]))
        pos += 1
        return words[pos - 1]

    def reals(k):
        nonlocal pos
        pos += k
        if pos > len(words) or k > len(words):
            raise RuntimeError("MoorDyn state shorter than its layout")

    count()  # npW
    reals(1)  # integrator time
    for _ in range(4):  # RK2: two states, two derivatives
        for _ in range(count()):
            rows, cols = count(), count()
            reals(rows * cols)
    for _ in range(n_points):
        reals(24)
    for _ in range(n_lines):
        reals(1)  # line time
        for per_item in (3, 3, 3, 3, 1, 1, 1, 1, 9, 1) + (3,) * 10 + (1,):
            reals(per_item * count())
    if pos != len(words):
        raise RuntimeError(f"MoorDyn state has {len(words)} words, its layout {pos}")
    return counts


@functools.lru_cache(maxsize=1)
def moordyn_header() -> tuple[str, ...]:
    """The MoorDyn coupling constants (module docstring); measures the state layout of the
    OC4 lines with the wheel's library (one MoorDyn system, about 0.3 s)."""
    import numpy as np

    import re

    from floatdamp.hydrodynamics.mooring import MOORDYN_GRID_TOL, OC4_MOORING, moordyn_rest_state

    # one grid tolerance, declared in Python, checked against the C's (moordyn_runtime.h)
    tol = re.search(r"#define FDMD_GRID_TOL (\S+)", (NATIVE_DIR / "moordyn_runtime.h").read_text())
    if tol is None or float(tol.group(1)) != MOORDYN_GRID_TOL:
        raise RuntimeError(f"moordyn_runtime.h: FDMD_GRID_TOL differs from MOORDYN_GRID_TOL = "
                           f"{MOORDYN_GRID_TOL!r} of floatdamp.hydrodynamics.mooring")
    lines = OC4_MOORING
    words = np.frombuffer(moordyn_rest_state(OC4, lines), dtype=np.uint64)
    layout = moordyn_layout(words, 2 * lines.n_lines, lines.n_lines)
    return ("/* MoorDyn coupling: floatdamp.hydrodynamics.mooring (OC4_MOORING) */",
            f"#define MD_NLINES {lines.n_lines}",
            _c_rows("MD_FAIRLEAD", "double", lines.fairleads(), "[MD_NLINES][3]"),
            _c_rows("MD_ANCHOR", "double", lines.anchors(), "[MD_NLINES][3]"),
            f"#define MD_MAX_REACH {_c_double(2.0 * lines.unstretched_length)}",
            f"#define MD_MAX_SPEED {_c_double(MOORDYN_MAX_SPEED)}",
            f"#define MD_NODE_MAX_DISTANCE {_c_double(MOORDYN_NODE_MAX_DISTANCE)}",
            f"#define MD_NODE_MAX_SPEED {_c_double(MOORDYN_NODE_MAX_SPEED)}",
            f"#define MD_REAL_MAX {_c_double(MOORDYN_REAL_MAX)}",
            "#define MD_DT_MAX 10.0 /* a MoorDyn step: dt in (0, 10] s */",
            f"#define MD_LIB_FILE {_c_string(_moordyn_library().name)}",
            f"#define MD_INPUT_FILE {_c_string(MOORDYN_INPUT)}",
            f"#define MD_STATE_WORDS {len(words)}",
            f"#define MD_N_COUNTS {len(layout)}",
            f"static const unsigned int MD_COUNT_POS[MD_N_COUNTS] = {{{_c_list([p for p, _ in layout], str)}}};",
            "static const uint64_t MD_COUNT_VAL[MD_N_COUNTS] = {"
            + _c_list([v for _, v in layout], lambda v: f"UINT64_C({v})") + "};")


def catenary_header() -> tuple[str, ...]:
    """The quasi-static catenary constants (mooring_model = 3): the line data, Newton's
    limits and each line's tensions at rest (its start), from
    :mod:`floatdamp.hydrodynamics.mooring`."""
    from floatdamp.hydrodynamics.mooring import (
        CATENARY_MAX_ITER, CATENARY_TOL, OC4_MOORING, rest_tensions)

    return ("/* quasi-static catenary: floatdamp.hydrodynamics.mooring */",
            f"#define CAT_L {_c_double(OC4_MOORING.unstretched_length)}",
            f"#define CAT_W {_c_double(OC4_MOORING.wet_weight(OC4.rho, OC4.g))}",
            f"#define CAT_EA {_c_double(OC4_MOORING.EA)}",
            f"#define CAT_TOL {_c_double(CATENARY_TOL)}",
            f"#define CAT_MAX_ITER {int(CATENARY_MAX_ITER)}",
            _c_rows("CAT_REST", "double", rest_tensions(OC4, OC4_MOORING), "[MD_NLINES][2]"))


def _moordyn_library() -> Path:
    from floatdamp.hydrodynamics.mooring import moordyn_shared_library

    return moordyn_shared_library()


def header_prologue(name: str, guid: str, n_vars: int, generator: str) -> list[str]:
    """The lines every generated model header starts with: the identity the frame's
    FrameModel takes, the variable count and the log categories."""
    return [f"/* {name}: GENERATED by {generator}, do not edit. */",
            f"#define MODEL_IDENTIFIER {_c_string(name)}",
            f"#define MODEL_GUID {_c_string(guid)}",
            f"#define N_VARS {n_vars}",
            f"#define N_LOG_CATEGORIES {len(_LOG_CATEGORIES)}",
            "static const char *const LOG_CATEGORIES[N_LOG_CATEGORIES] = {"
            + ", ".join(_c_string(cat) for cat, _ in _LOG_CATEGORIES) + "};"]


#: the frame's codes (frame.h) of the types and causalities of a floatdamp.aero table
_AERO_TYPE = {"Real": "TYPE_REAL", "Integer": "TYPE_INTEGER"}
_AERO_CAUSALITY = {"parameter": "CAUSALITY_FIXED", "input": "CAUSALITY_INPUT",
                   "output": "CAUSALITY_OUTPUT"}


def table_header(table) -> list[str]:
    """The ``VR_*`` defines, ``VAR_*`` arrays and ``VALUE_TABLE`` (``values.h``) of a turbine
    model's header (Wind, Rotor5MW) from its :class:`floatdamp.aero.Variable` table."""
    def arr(ctype, name, values):
        return f"static const {ctype} {name}[N_VARS] = {{{', '.join(values)}}};"

    return [*[f"#define VR_{v.name.upper()} {i}" for i, v in enumerate(table)],
            arr("char *const", "VAR_NAME", [_c_string(v.name) for v in table]),
            arr("char *const", "VAR_UNIT", [_c_string(v.unit) for v in table]),
            arr("int", "VAR_TYPE", [_AERO_TYPE[v.type] for v in table]),
            arr("int", "VAR_CAUSALITY", [_AERO_CAUSALITY[v.causality] for v in table]),
            arr("double", "VAR_MIN", [_c_double(v.min) for v in table]),
            arr("double", "VAR_MAX", [_c_double(v.max) for v in table]),
            arr("double", "VAR_START", [_c_double(float(v.start)) for v in table]),
            "static const ValueTable VALUE_TABLE = {N_VARS, VAR_NAME, VAR_UNIT, VAR_TYPE, "
            "VAR_CAUSALITY, VAR_MIN, VAR_MAX, VAR_START}; /* values.h */"]


def table_model_description(name: str, table, guid: str, fmi: int, *, description: str,
                            tool: str, sources, can_state: bool, step_size: str) -> bytes:
    """``modelDescription.xml`` (FMI 2.0 or 3.0) of a turbine FMU (Wind, Rotor5MW) from its
    :class:`floatdamp.aero.Variable` table: units, log categories, a one-hour
    DefaultExperiment at ``step_size``, the C ``sources`` (FMI 2.0 SourceFiles), and outputs
    that depend on no input (they follow the state set in doStep: no algebraic loop)."""
    state = "true" if can_state else "false"
    common = dict(modelName=name, description=description, author=AUTHOR, license=LICENSE,
                  version=floatdamp.__version__, variableNamingConvention="structured",
                  generationTool=f"floatdamp {floatdamp.__version__} ({tool}, gcc)")
    if fmi == 2:
        root = Element("fmiModelDescription", fmiVersion="2.0", guid=guid,
                       numberOfEventIndicators="0", **common)
        cs = SubElement(root, "CoSimulation", modelIdentifier=name, needsExecutionTool="false",
                        canHandleVariableCommunicationStepSize="true",
                        canInterpolateInputs="false",
                        canBeInstantiatedOnlyOncePerProcess="false",
                        canNotUseMemoryManagementFunctions="true", canGetAndSetFMUstate=state,
                        canSerializeFMUstate=state, providesDirectionalDerivative="false")
        files_ = SubElement(cs, "SourceFiles")
        for f in sources:
            if f.endswith(".c"):
                SubElement(files_, "File", name=f)
    else:
        root = Element("fmiModelDescription", fmiVersion="3.0", instantiationToken=guid,
                       **common)
        SubElement(root, "CoSimulation", modelIdentifier=name, needsExecutionTool="false",
                   canBeInstantiatedOnlyOncePerProcess="false", canGetAndSetFMUState=state,
                   canSerializeFMUState=state, canHandleVariableCommunicationStepSize="true",
                   hasEventMode="false", providesIntermediateUpdate="false")
    units = SubElement(root, "UnitDefinitions")
    for u in sorted({v.unit for v in table if v.unit} | ({"s"} if fmi == 3 else set())):
        SubElement(units, "Unit", name=u)
    cats = SubElement(root, "LogCategories")
    for cat, text in _LOG_CATEGORIES:
        SubElement(cats, "Category", name=cat, description=text)
    SubElement(root, "DefaultExperiment", startTime="0.0", stopTime="3600.0",
               stepSize=step_size)
    mv = SubElement(root, "ModelVariables")
    for vr, v in enumerate(table):
        attrs = dict(name=v.name, valueReference=str(vr), description=v.description,
                     causality=v.causality, variability=v.variability)
        bounds = {}
        if v.causality == "output":
            attrs["initial"] = "calculated"
        else:
            fmt = (lambda x: str(int(x))) if v.type == "Integer" else repr
            bounds = {k: fmt(float(x)) for k, x in (("min", v.min), ("max", v.max))
                      if math.isfinite(x)}
            bounds["start"] = fmt(float(v.start))
        if v.type == "Real" and v.unit:
            bounds["unit"] = v.unit
        if fmi == 2:
            SubElement(SubElement(mv, "ScalarVariable", **attrs), v.type, **bounds)
        else:
            SubElement(mv, {"Real": "Float64", "Integer": "Int32"}[v.type], **attrs, **bounds)
    if fmi == 3:
        SubElement(mv, "Float64", name="time", valueReference=str(len(table)),
                   causality="independent", variability="continuous", unit="s",
                   description="simulation time")
    ms = SubElement(root, "ModelStructure")
    outputs = [vr for vr, v in enumerate(table) if v.causality == "output"]
    if fmi == 2:
        outs, init = SubElement(ms, "Outputs"), SubElement(ms, "InitialUnknowns")
        for vr in outputs:
            SubElement(outs, "Unknown", index=str(vr + 1), dependencies="")
            SubElement(init, "Unknown", index=str(vr + 1))
    else:
        for vr in outputs:
            SubElement(ms, "Output", valueReference=str(vr), dependencies="")
        for vr in outputs:
            SubElement(ms, "InitialUnknown", valueReference=str(vr))
    indent(root)
    return b'<?xml version="1.0" encoding="UTF-8"?>\n' + tostring(root, encoding="utf-8") + b"\n"


def included_by_every_module(lines: list[str]) -> list[str]:
    """The header as every module of the model includes it: once per translation unit, and
    each module uses only some of its tables and functions (GCC and Clang would warn of the
    rest; other compilers do not)."""
    quiet = ["#if defined(__GNUC__)", "#pragma GCC diagnostic push",
             '#pragma GCC diagnostic ignored "-Wunused-const-variable"',
             '#pragma GCC diagnostic ignored "-Wunused-function"', "#endif"]
    return ([lines[0], "#ifndef FLOATDAMP_MODEL_H", "#define FLOATDAMP_MODEL_H", *quiet]
            + lines[1:] + ["#if defined(__GNUC__)", "#pragma GCC diagnostic pop", "#endif",
                           "#endif"])


def _parameter_tables(config: str, names: list) -> list[str]:
    """How build_model packs the equations' parameters (floatdamp.mechanics.ballast): the
    closed form's arguments (FMU variable, its default, a factor: the columns' x are
    ``COLUMN_X_PER_LX`` times Lx), its results' slots, the slots of the FMU variables of the
    other names, the network's damper values; a built-in damper value the network lacks
    stays 0."""
    slots = list(parameter_names(network(config)))
    own = list(TUNABLES[config])
    columns = {f"x{c}": col.x_top / OC4.Lx for c, col in zip(COLUMN_NAMES, OC4.columns)}

    def vr(name):
        return names.index(name) if name in names else -1

    args = [("Lx", columns[a]) if a in columns else (a, 1.0) for a in ballast.ARGUMENTS]
    plain = [n for n in slots if n not in ballast.RESULTS and n not in own and n not in UNITS]
    missing = [n for n in plain if not hasattr(OC4, n)]
    if missing:
        raise RuntimeError(f"no value for the mechanics parameters {missing}")
    return [f"#define N_BODY_ARG {len(args)}",
            "static const int BODY_ARG_VR[N_BODY_ARG] = {"
            + ", ".join(str(vr(n)) for n, _ in args) + "};",
            "static const double BODY_ARG_DEF[N_BODY_ARG] = {"
            + ", ".join(_c_double(float(getattr(OC4, n, 0.0))) for n, _ in args) + "};",
            "static const double BODY_ARG_SCALE[N_BODY_ARG] = {"
            + ", ".join(_c_double(f) for _, f in args) + "};",
            f"#define N_BODY_RESULT {len(ballast.RESULTS)}",
            "static const int BODY_RESULT_P[N_BODY_RESULT] = {"
            + ", ".join(str(slots.index(n)) for n in ballast.RESULTS) + "};",
            f"#define N_PLAIN_PARAM {len(plain)}",
            "static const int PLAIN_PARAM_P[N_PLAIN_PARAM] = {"
            + ", ".join(str(slots.index(n)) for n in plain) + "};",
            "static const int PLAIN_PARAM_VR[N_PLAIN_PARAM] = {"
            + ", ".join(str(vr(n)) for n in plain) + "};",
            "static const double PLAIN_PARAM_DEF[N_PLAIN_PARAM] = {"
            + ", ".join(_c_double(float(getattr(OC4, n))) for n in plain) + "};",
            f"#define N_NET_PARAM {len(own)}",
            "static const int NET_PARAM_VR[N_NET_PARAM + 1] = {"
            + ", ".join([str(vr(n)) for n in own] + ["-1"]) + "};",
            "static const int NET_PARAM_P[N_NET_PARAM + 1] = {"
            + ", ".join([str(slots.index(n)) for n in own] + ["-1"]) + "};"]


def model_header(config: str, guid: str, hydro=None) -> str:
    """The generated ``model.h``: equations, variable table, hydrodynamic table."""
    table = as_table(hydro)
    variables = variables_for(config)
    names = [v.name for v in variables]
    lines = header_prologue(model_name(config), guid, len(variables),
                            "floatdamp build --native") + [""]
    for role in _ROLE_NAMES:
        lines.append(f"#define VR_{role.upper()} {names.index(role) if role in names else -1}")
    lines += _parameter_tables(config, names)
    outputs = [i for i, v in enumerate(variables) if v.causality == "output"]
    for group, first in (("stroke", 2), ("damper_force", 2), ("fairlead_tension", 1)):
        if f"{group}_{first}" in names and [names.index(f"{group}_{first + i}")
                                            for i in range(3)] != [
                names.index(f"{group}_{first}") + i for i in range(3)]:
            raise RuntimeError(f"semisub_model.c needs {group}_{first}..{first + 2} consecutive")
    if outputs != list(range(outputs[0], outputs[0] + len(outputs))):
        raise RuntimeError("semisub_model.c needs the outputs last and contiguous in the table")
    # the codes of mooring_model and radiation_model (their tables' indices), and the rule of
    # the nonlinear path (dynamics.model.needs_nonlinear_path)
    lines += [f"#define MOORING_{m.upper()} {i}" for i, m in enumerate(MOORING_MODELS)]
    lines += [f"#define RADIATION_{r.upper()} {i}" for i, r in enumerate(RADIATION_MODELS)]
    lines.append("#define NONLINEAR_MOORING(m) (" + " || ".join(
        f"(m) == MOORING_{m.upper()}" for m in NONLINEAR_MOORINGS) + ")")
    lines += [f"#define VR_OUT0 {outputs[0]}", f"#define N_OUT {len(outputs)}",
              f"#define DEF_HUB_HEIGHT {_c_double(OC4.hub_height)}",
              "/* above the tower base: floatdamp.platform.TOWER_TOP (tower_base_moment) */",
              f"#define TWR_BASE_HEIGHT {_c_double(TOWER_BASE_HEIGHT)}",
              f"#define TWR_SX {_c_double(TOWER_TOP.Sx)}",
              f"#define TWR_SZ {_c_double(TOWER_TOP.Sz)}",
              f"#define TWR_JB {_c_double(TOWER_TOP.J_B)}", ""]
    for field in ("m1", "J1", "J_damper", "Lx", "Lz", "L_mass0", "L_inter0", "zG"):
        lines.append(f"#define DEF_{field.upper()} {_c_double(getattr(OC4, field))}")
    lines += ballast.render_c().splitlines()  # the body's parameters (_parameter_tables)
    lines += output_forms.render_c().splitlines()
    lines += reference_point.render_c().splitlines()
    caus = {("parameter", "fixed"): "CAUSALITY_FIXED", ("parameter", "tunable"): "CAUSALITY_TUNABLE",
            ("input", "continuous"): "CAUSALITY_INPUT", ("output", "continuous"): "CAUSALITY_OUTPUT"}

    def arr(ctype, name, values):
        return f"static const {ctype} {name}[N_VARS] = {{{', '.join(values)}}};"

    lines += ["", arr("char *const", "VAR_NAME", [_c_string(v.name) for v in variables]),
              arr("char *const", "VAR_UNIT", [_c_string(v.unit) for v in variables]),
              arr("char *const", "VAR_ALLOWED", [_c_string(_allowed_text(v)) for v in variables]),
              arr("int", "VAR_CAUSALITY", [caus[(v.causality, v.variability)] for v in variables]),
              arr("int", "VAR_TYPE", [_TYPE_CODES[v.type] for v in variables]),
              arr("int", "VAR_LO_OPEN", ["1" if v.lo_open else "0" for v in variables]),
              arr("double", "VAR_MIN", [_c_double(v.min) for v in variables]),
              arr("double", "VAR_MAX", [_c_double(v.max) for v in variables]),
              arr("double", "VAR_START", [_c_double(float(v.start)) for v in variables]), ""]
    nw = len(table.omega)
    lines.append(f"#define HYD_NW {nw}")
    lines.append(f"static const double HYD_OMEGA[HYD_NW] = {{{', '.join(map(_c_double, table.omega))}}};")
    # A(omega), B(omega) as HydroTable.interpolate takes them: scipy's PCHIP, its piecewise
    # coefficients [entry][interval][power] computed here (the C evaluates them)
    for name, data in (("HYD_A_PCHIP", table.A), ("HYD_B_PCHIP", table.B)):
        rows = [_c_pchip(table.omega, y) for y in data.reshape(nw, 9).T]
        lines.append(f"static const double {name}[9][HYD_NW - 1][4] = {{\n    "
                     + ",\n    ".join(rows) + "};")
    lines.append("static const double HYD_K[9] = {" + ", ".join(map(_c_double, table.K.ravel())) + "};")
    lines.append("static const double HYD_REF[3] = {" + ", ".join(map(_c_double, table.reference_point)) + "};")
    lines.append(f"#define HYD_VOL {_c_double(displaced_volume(table.attrs, OC4.displaced_volume))}")
    lines.append(f"#define HYD_RHO {_c_double(OC4.rho)}")
    lines.append(f"#define HYD_G {_c_double(OC4.g)}")
    lines.append("static const double MOORING_K[9] = {"
                 + ", ".join(map(_c_double, OC4_MOORING_STIFFNESS_SWL.ravel())) + "};")
    lines += ["", *radiation_header(table), "", *drag_header(), "", *waves_header(table), "",
              *moordyn_header(), *catenary_header()]
    lines += ["", generated(config).C_SOURCE]
    return "\n".join(included_by_every_module(lines)) + "\n"


AUTHOR = "floatdamp developers"
LICENSE = "Apache-2.0"
_LOG_CATEGORIES = (("logStatusError", "fmi2Error messages (always delivered)"),
                   ("logStatusDiscard", "fmi2Discard messages (always delivered)"),
                   ("logAll", "all messages"))


def feedthrough_outputs(config: str) -> set[str]:
    """The outputs of ``config`` that depend directly on the inputs (Variable.feedthrough;
    None: the damper forces, when the derived force on the column top holds the acceleration
    of a coordinate that the mass matrix couples to the platform's, on which the inputs act:
    the inputs then reach that acceleration at once)."""
    inertial = generated(config).TOP_FORCE_FEEDTHROUGH
    return {v.name for v in variables_for(config) if v.causality == "output"
            and (v.feedthrough or (v.feedthrough is None and inertial))}


def _knowns(variables, base: int) -> tuple[list[str], list[str]]:
    """(inputs, parameters) as ModelStructure dependencies: indices from ``base`` (FMI 2.0:
    1-based indices, FMI 3.0: value references from 0)."""
    return tuple([str(vr + base) for vr, v in enumerate(variables) if v.causality == kind]
                 for kind in ("input", "parameter"))


def _shared_elements(root, variables, extra_units=frozenset()):
    """UnitDefinitions, LogCategories and DefaultExperiment, as both FMI versions write them;
    returns the ModelVariables element."""
    units = SubElement(root, "UnitDefinitions")
    for u in sorted({v.unit for v in variables if v.unit} | set(extra_units)):
        SubElement(units, "Unit", name=u)
    cats = SubElement(root, "LogCategories")
    for cat, text in _LOG_CATEGORIES:
        SubElement(cats, "Category", name=cat, description=text)
    SubElement(root, "DefaultExperiment", startTime="0.0", stopTime="250.0", stepSize="0.01")
    return SubElement(root, "ModelVariables")


def _variable_attributes(vr: int, v) -> dict:
    attrs = dict(name=v.name, valueReference=str(vr), description=v.description,
                 causality=v.causality, variability=v.variability)
    if v.causality == "output":
        attrs["initial"] = "calculated"
    return attrs


def model_description(config: str, guid: str, hydro=None, fmi: int = 2) -> bytes:
    """The native FMU's ``modelDescription.xml`` (pretty-printed UTF-8)."""
    from xml.etree.ElementTree import indent

    if fmi == 3:
        return _model_description_fmi3(config, guid, hydro)
    variables = variables_for(config)
    name = model_name(config)
    lo_hi = tuple(float(w) for w in as_table(hydro).frequency_range)
    root = Element("fmiModelDescription", fmiVersion="2.0", modelName=name, guid=guid,
                   description=f"OC4 DeepCwind semisubmersible + NREL 5 MW ({config}), native C, "
                               f"floatdamp {floatdamp.__version__}",
                   author=AUTHOR, license=LICENSE, version=floatdamp.__version__,
                   generationTool=f"floatdamp {floatdamp.__version__} (floatdamp.harness.fmus.native, gcc)",
                   variableNamingConvention="structured", numberOfEventIndicators="0")
    cs = SubElement(root, "CoSimulation", modelIdentifier=name,
                    needsExecutionTool="false", canHandleVariableCommunicationStepSize="true",
                    canInterpolateInputs="false", canBeInstantiatedOnlyOncePerProcess="false",
                    canNotUseMemoryManagementFunctions="true", canGetAndSetFMUstate="true",
                    canSerializeFMUstate="true", providesDirectionalDerivative="false")
    files = SubElement(cs, "SourceFiles")
    for f in C_FILES:
        if f.endswith(".c"):
            SubElement(files, "File", name=f)
    mv = _shared_elements(root, variables)
    for vr, v in enumerate(variables):
        sv = SubElement(mv, "ScalarVariable", **_variable_attributes(vr, v))
        if v.type == "Boolean":
            SubElement(sv, "Boolean", start="true" if v.start else "false")
        elif v.type == "Integer":
            SubElement(sv, "Integer", start=str(int(v.start)), **value_range(v))
        else:
            real = {"start": repr(float(v.start))} if v.causality != "output" else {}
            if v.unit:
                real["unit"] = v.unit
            real.update(value_range(v, lo_hi))
            SubElement(sv, "Real", **real)
    ms = SubElement(root, "ModelStructure")
    outs = SubElement(ms, "Outputs")
    init = SubElement(ms, "InitialUnknowns")
    direct, (inputs, parameters) = feedthrough_outputs(config), _knowns(variables, 1)
    for vr, v in enumerate(variables):
        if v.causality == "output":  # indices of the inputs it depends on directly, or none
            SubElement(outs, "Unknown", index=str(vr + 1),
                       dependencies=" ".join(inputs if v.name in direct else []))
            # at initialisation: the parameters too (the start pose, the model switches)
            SubElement(init, "Unknown", index=str(vr + 1), dependencies=" ".join(
                parameters + (inputs if v.name in direct else [])))
    indent(root)
    return b'<?xml version="1.0" encoding="UTF-8"?>\n' + tostring(root, encoding="utf-8") + b"\n"


def _model_description_fmi3(config: str, guid: str, hydro=None) -> bytes:
    """The FMI 3.0 ``modelDescription.xml`` of the same model: the same variables, value
    references, units and ranges (Real -> Float64, Integer -> Int32), the GUID as its
    instantiation token; its sources are listed in ``sources/buildDescription.xml``."""
    from xml.etree.ElementTree import indent

    variables = variables_for(config)
    name = model_name(config)
    lo_hi = tuple(float(w) for w in as_table(hydro).frequency_range)
    root = Element("fmiModelDescription", fmiVersion="3.0", modelName=name,
                   instantiationToken=guid,
                   description=f"OC4 DeepCwind semisubmersible + NREL 5 MW ({config}), native C, "
                               f"floatdamp {floatdamp.__version__}",
                   author=AUTHOR, license=LICENSE, version=floatdamp.__version__,
                   generationTool=f"floatdamp {floatdamp.__version__} (floatdamp.harness.fmus.native, gcc)",
                   variableNamingConvention="structured")
    SubElement(root, "CoSimulation", modelIdentifier=name, needsExecutionTool="false",
               canBeInstantiatedOnlyOncePerProcess="false", canGetAndSetFMUState="true",
               canSerializeFMUState="true", providesDirectionalDerivatives="false",
               providesAdjointDerivatives="false", canHandleVariableCommunicationStepSize="true",
               maxOutputDerivativeOrder="0", providesIntermediateUpdate="false",
               canReturnEarlyAfterIntermediateUpdate="false", hasEventMode="false",
               providesEvaluateDiscreteStates="false")
    mv = _shared_elements(root, variables, extra_units={"s"})  # s: time's
    for vr, v in enumerate(variables):
        attrs = _variable_attributes(vr, v)
        if v.type == "Boolean":
            SubElement(mv, "Boolean", **attrs, start="true" if v.start else "false")
        elif v.type == "Integer":
            SubElement(mv, "Int32", **attrs, start=str(int(v.start)), **value_range(v))
        else:
            if v.causality != "output":
                attrs["start"] = repr(float(v.start))
            if v.unit:
                attrs["unit"] = v.unit
            attrs.update(value_range(v, lo_hi))
            SubElement(mv, "Float64", **attrs)
    # FMI 3.0 declares its independent variable: the frame's time, after the model's table
    SubElement(mv, "Float64", name="time", valueReference=str(len(variables)),
               causality="independent", variability="continuous", unit="s",
               description="simulation time")
    ms = SubElement(root, "ModelStructure")
    outputs = [vr for vr, v in enumerate(variables) if v.causality == "output"]
    direct, (inputs, parameters) = feedthrough_outputs(config), _knowns(variables, 0)
    for vr in outputs:  # value references of the inputs it depends on directly, or none
        SubElement(ms, "Output", valueReference=str(vr), dependencies=" ".join(
            inputs if variables[vr].name in direct else []))
    for vr in outputs:
        SubElement(ms, "InitialUnknown", valueReference=str(vr), dependencies=" ".join(
            parameters + (inputs if variables[vr].name in direct else [])))
    indent(root)
    return b'<?xml version="1.0" encoding="UTF-8"?>\n' + tostring(root, encoding="utf-8") + b"\n"


def build_description(config: str, fmi: int = 3) -> bytes:
    """``sources/buildDescription.xml`` (FMI 3.0, 2.5.1): how a host builds the binary from
    ``sources/``."""
    from xml.etree.ElementTree import indent

    root = Element("fmiBuildDescription", fmiVersion="3.0")
    build = SubElement(root, "BuildConfiguration", modelIdentifier=model_name(config))
    files = SubElement(build, "SourceFileSet", language="C99")
    for f in c_files(fmi):
        if f.endswith(".c"):
            SubElement(files, "SourceFile", name=f)
    SubElement(build, "Library", name="m")
    indent(root)
    return b'<?xml version="1.0" encoding="UTF-8"?>\n' + tostring(root, encoding="utf-8") + b"\n"


def native_tag(hydro=None, fmi: int = 2) -> str:
    """Build tag of the native FMUs: the Python core tag plus the C implementation."""
    text = core_tag(hydro) + "".join((NATIVE_DIR / f).read_text() for f in c_files(fmi))
    h = hashlib.sha256((text + _moordyn_library().name).encode())
    table = as_table(hydro)  # the excitation goes into model.h too (core_tag omits it)
    h.update(b"no excitation" if table.X is None else table.X.tobytes())
    return h.hexdigest()[:12]


def _moordyn_license() -> Path | None:
    """The license file of the installed moordyn wheel (BSD-3-Clause), if present."""
    from importlib import metadata

    dist = metadata.distribution("moordyn")
    for f in dist.files or ():
        if "license" in f.name.lower():
            return Path(dist.locate_file(f))
    return None


def build_native_fmu(config: str, out_dir, hydro=None, fmi: int = 2) -> Path:
    """Generate, compile (gcc, warnings as errors) and zip one native FMU for FMI ``fmi``
    (2 or 3; a copy from :mod:`floatdamp.harness.fmus.fmu_cache` when its sources, data and compiler are
    unchanged)."""
    from importlib import metadata

    from floatdamp.harness.fmus.fmu_cache import cached_build, compiler_key

    if fmi not in FMI_LAYERS:
        raise ValueError(f"fmi = {fmi!r}: expected one of {sorted(FMI_LAYERS)}")
    # this generator is part of what is built: a change to it is a new FMU
    generator = hashlib.sha256(Path(__file__).read_bytes()).hexdigest()[:12]
    key = ["native", config, fingerprint(config), native_tag(hydro, fmi), generator,
           metadata.version("fmpy"), metadata.version("moordyn"),
           *compiler_key(CFLAGS + LDLIBS), *win64.compiler_key(),
           *(["fmi3"] if fmi == 3 else [])]
    return cached_build(model_name(config), key, out_dir,
                        lambda folder: _build_native_fmu(config, folder, hydro, fmi))


def _build_native_fmu(config: str, out_dir, hydro=None, fmi: int = 2) -> Path:
    from floatdamp.hydrodynamics.mooring import write_moordyn_input

    name = model_name(config)
    sources_text = {f: (NATIVE_DIR / f).read_text() for f in c_files(fmi)}
    src_all = "".join(sources_text.values())
    probe = model_header(config, "", hydro)
    guid = "{" + str(uuid.UUID(hashlib.md5((probe + src_all).encode()).hexdigest())) + "}"
    header = model_header(config, guid, hydro)
    out_dir = Path(out_dir).resolve()
    out_dir.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="floatdamp_native_") as tmp:
        root = Path(tmp)
        sources = root / "sources"
        binaries = root / "binaries" / BINARY_FOLDER[fmi]
        sources.mkdir()
        binaries.mkdir(parents=True)
        for f, text in sources_text.items():
            (sources / f).write_text(text)
        (sources / "model.h").write_text(header)
        for h in FMI_HEADERS[fmi]:
            shutil.copy(fmi_headers_dir() / h, sources / h)
        (root / "modelDescription.xml").write_bytes(model_description(config, guid, hydro, fmi))
        if fmi == 3:
            (sources / "buildDescription.xml").write_bytes(build_description(config, fmi))
        (root / "documentation").mkdir()
        (root / "documentation" / "floatdamp_tag.txt").write_text(
            native_tag(hydro, fmi) + tag_suffix(config) + "\n")
        # MoorDyn: its input in resources/, its library next to the binary (loaded at run
        # time by instances with mooring_model = 2), its license with the documentation
        (root / "resources").mkdir()
        write_moordyn_input(root / "resources" / MOORDYN_INPUT, OC4)
        shutil.copy(_moordyn_library(), binaries / _moordyn_library().name)
        lic = _moordyn_license()
        if lic is not None:
            (root / "documentation" / "licenses").mkdir()
            shutil.copy(lic, root / "documentation" / "licenses" / "MoorDyn-LICENSE.txt")
        # no MoorDyn in the Windows DLL: moordyn_runtime.c refuses mooring_model = 2 there
        return compile_and_pack(root, name, c_files(fmi), fmi, out_dir)


def compile_and_pack(root: Path, name: str, files_: tuple, fmi: int, out_dir: Path,
                     windows: bool = True) -> Path:
    """Compile ``root/sources`` (its C files among ``files_``) into ``root/binaries`` (gcc,
    warnings as errors; and, with ``windows``, the Windows DLL when mingw-w64 is installed),
    then zip ``root`` into ``out_dir/<name>.fmu``."""
    from concurrent.futures import ThreadPoolExecutor

    sources = root / "sources"
    cmd = ["gcc", *CFLAGS, f"-I{sources}",
           *[str(sources / f) for f in files_ if f.endswith(".c")], "-o",
           str(root / "binaries" / BINARY_FOLDER[fmi] / f"{name}.so"), *LDLIBS]
    with ThreadPoolExecutor(1) as pool:  # the Windows DLL compiles beside the Linux binary
        dll = pool.submit(win64.build_win64_binary, sources, name,
                          root / "binaries" / WIN64_FOLDER[fmi] / f"{name}.dll") if (
            windows and win64.mingw_compiler() is not None) else None
        proc = subprocess.run(cmd, capture_output=True, text=True)
        if dll is not None:
            dll.result()
    if proc.returncode != 0:
        raise RuntimeError(f"gcc failed for {name}:\n{proc.stderr[-4000:]}")
    fmu = Path(out_dir) / f"{name}.fmu"
    # a unique temporary name, renamed into place: concurrent builds into one folder both
    # succeed, and a killed build never leaves a truncated FMU
    with files.atomic_path(fmu) as part, zipfile.ZipFile(part, "w", zipfile.ZIP_DEFLATED) as z:
        for path in sorted(root.rglob("*")):
            if path.is_file():
                z.write(path, path.relative_to(root).as_posix())
    return fmu


def build_native_all(out_dir, configs=CONFIGS, hydro=None, progress=print,
                     fmi: int = 2) -> list[Path]:
    """The native FMUs of ``configs`` (FMI ``fmi``) in ``out_dir``."""
    return build_each(lambda c, d, h: build_native_fmu(c, d, h, fmi), out_dir, configs, hydro,
                      progress)
