"""Quasi-steady NREL 5 MW rotor, rigid drivetrain and the ROSCO controller (DISCON interface).

Model (SI units, radians inside; x downwind, see :mod:`floatdamp.aero`):

- Relative wind ``V = wind_speed - hub_velocity`` (m/s): the hub moving downwind sees less
  wind. This is the whole source of the aerodynamic damping of platform surge and pitch.
- Quasi-steady aerodynamics from ROSCO's rotor performance surfaces (``Cp_Ct_Cq.NREL5MW.txt``,
  written by the ROSCO toolbox from CCBlade for the NREL 5 MW, shipped in the ``rosco`` 2.10.6
  wheel under ``Examples/Test_Cases/NREL-5MW/``), functions of tip-speed ratio
  ``lambda = Omega R / V`` and collective pitch ``beta``:
  aerodynamic torque ``Q = 1/2 rho A R Cq V^2``, thrust ``T = 1/2 rho A Ct V^2``, shaft
  power ``Q Omega`` (= 1/2 rho A Cp V^3 up to the file's rounding), with ``A = pi R^2``. No dynamic inflow, no induction lag, no
  tower shadow, shear or tilt: the rotor responds instantly to V, Omega and beta.
  Bilinear interpolation in (lambda, beta); points outside the tables (lambda in [2, 14.5],
  beta in [-5, 30] deg) are clipped to the nearest table edge. V is floored at
  ``V_MIN = 0.1`` m/s so lambda stays finite (the rotor then sees an almost calm wind).
- Rigid drivetrain, no gearbox losses: ``J dOmega/dt = Q - N Q_gen`` with the drivetrain
  inertia cast to the low-speed shaft ``J = J_rotor + N^2 J_gen`` = 38,759,228 +
  97^2 x 534.116 = 43,784,725 kg m^2 (Jonkman et al. 2009, NREL/TP-500-38060, Sec. 7.3: the
  rotor inertia about the shaft includes the blades' offset from the hub centre; the often
  quoted 3.54e7 kg m^2 is three blades about their roots plus the hub, Tables 2-1 and 4-1).
  Gearbox ratio N = 97, generator efficiency 94.4 % (ibid., Table 1-1 and Sec. 5).
  Electrical power ``P_el = eta Q_gen N Omega``.
- Controller: ROSCO (``rosco`` 2.10.6 ``lib/libdiscon.so``) with its NREL 5 MW ``DISCON.IN``,
  called through the Bladed-style DISCON interface as a sampled-data controller at a fixed
  sample time ``controller_dt``: at ``t0 + k dt`` it reads the measurements and returns the
  collective pitch command (avrSWAP 45) and generator torque demand (avrSWAP 47), both held
  (zero-order hold) until the next sample. The rotor speed is integrated with classical RK4
  between samples (and between a sample and a communication point), so the result does
  not depend on the host's step as long as the steps land on samples.
- Pitch actuator: ideal (the blade pitch is the command). ROSCO already limits the command rate
  to PC_MaxRat = 0.1745 rad/s and its PA_Mode = 0 in DISCON.IN (no actuator model), so the
  pitch that ROSCO measures (avrSWAP 4, 33, 34) is its own last command.
- Nacelle measurements that ROSCO receives: generator and rotor speed, pitch, generator torque,
  electrical power, the relative wind (a nacelle anemometer moves with the hub) and the
  tower-top fore-aft acceleration estimated from the hub velocity input by a backward difference
  between communication points (used only by ROSCO's floating feedback, Fl_Mode = 1).

Controller settings: ROSCO's NREL 5 MW DISCON.IN as shipped (TSR tracking VS_ControlMode 2
with the EKF wind speed estimator, constant power above rated, gain-scheduled PI pitch
control), with two switches exposed: ``peak_shaving`` (PS_Mode; 1 as shipped: a minimum
pitch schedule PS_BldPitchMin of the estimated wind, 3.0 deg at 11.4 m/s, which lowers the
thrust peak) and ``floating_feedback_gain`` (Fl_Kp; the shipped file has Fl_Mode = 0, no
floating feedback, so above rated the pitch loop turns the aerodynamic damping of platform
motion negative). A non-zero gain sets Fl_Mode = 1 (pitch offset ``-Fl_Kp x`` nacelle
velocity, integrated by ROSCO from the fore-aft acceleration) and F_FlCornerFreq =
(``floating_filter_frequency``, 1.0), the ROSCO toolbox's choice of the platform pitch
frequency. The toolbox's gain is ``(dQ/dV) / (dQ/dbeta)`` at 1.05 x rated wind (about
-0.07 s here). ``pitch_loop_frequency`` > 0 replaces the shipped gain schedule (land tuning,
0.6 rad/s) by the one :func:`floatdamp.aero.tuning.tune_pitch_loop` places at that
closed-loop frequency and ``pitch_loop_damping``; the DISCON.IN run is
:func:`floatdamp.aero.tuning.controller_discon` of the parameters (``RotorStepper.discon``;
``floatdamp.harness.system.ssp`` writes the same file into the system's archive). A non-zero
``floating_feedback_gain`` overrides the file's Fl_Mode/Fl_Kp; 0 keeps them.

Rotor states (``rotor_state``): 0 operating; 1 parked (blades feathered to 90 deg, rotor held
at zero speed); 2 idling (feathered, no generator torque, free to spin). Feathered blades are
far beyond the performance tables (pitch up to 30 deg, where Ct and Cq are not those of a
feathered rotor), so their aerodynamic load is not modelled: thrust and torque 0 (the profile
drag of three feathered blades, about 1/2 rho V^2 x 660 m^2 of planform x Cd 0.02, is below
1 kN at 10 m/s; tower-top drag is not modelled either). An idling rotor therefore keeps its
initial speed (``initial_rotor_speed``, 0 by default). ROSCO is neither loaded nor called.

ROSCO keeps its whole state in Fortran ``SAVE`` variables of the library, so each
:class:`DisconController` loads a private copy of ``libdiscon.so`` (copied to a temporary file,
dlopen-ed, the file deleted at once). It writes no files: the temporary DISCON.IN has
LoggingLevel = 0 and Echo = 0 (no ``.RO.dbg*`` or ``.echo`` files) and no restart is
requested (status -8), and the temporary folder is removed after the first call (ROSCO reads
DISCON.IN and the Cp/Ct/Cq file only then). ROSCO prints a banner and its warnings (e.g. about
unused notch-filter arrays, or when its wind speed estimator leaves its operating range during
a transient) to standard output: each call runs with file descriptor 1 redirected to a private
file (libgfortran loaded unbuffered), and the text is handed to the caller (the FMU logs it)
instead of mixing with the host's output. A thread of the host printing during a call would
be captured the same way.
"""
from __future__ import annotations

from bisect import bisect_right
from dataclasses import dataclass, replace
import ctypes
import math
import os
from pathlib import Path
import re
import shutil
import tempfile
import uuid

import numpy as np

from ..console import console_lock
from ..errors import FloatdampInputError
from ..platform import OC4, platform_data
from . import Variable, VariableStore

# --------------------------------------------------------------------------- NREL 5 MW data
# the [rotor] table of the platform file (Jonkman et al. 2009, each value with its source)
_ROTOR = platform_data()["rotor"]
RHO_AIR = _ROTOR["air_density"]            # kg/m^3
ROTOR_RADIUS = _ROTOR["radius"]            # m
GEARBOX_RATIO = _ROTOR["gearbox_ratio"]    # -
J_ROTOR = _ROTOR["inertia"]                # kg m^2 about the low-speed shaft
J_GENERATOR = _ROTOR["generator_inertia"]  # kg m^2 about the high-speed shaft
J_DRIVETRAIN = J_ROTOR + GEARBOX_RATIO ** 2 * J_GENERATOR   # 43,784,725 kg m^2 (ibid. Sec. 7.3)
GENERATOR_EFFICIENCY = _ROTOR["generator_efficiency"]  # -
HUB_HEIGHT = OC4.hub_height                # m above still water
AREA = math.pi * ROTOR_RADIUS ** 2
V_MIN = 0.1                # m/s, floor of the relative wind (keeps lambda finite)
RPM = 60.0 / (2.0 * math.pi)  # rad/s -> rpm

ROSCO_CASE = ("Examples", "Test_Cases", "NREL-5MW")
DISCON_NAME = "DISCON.IN"
PERF_NAME = "Cp_Ct_Cq.NREL5MW.txt"


# --------------------------------------------------------------------------- ROSCO files
@dataclass(frozen=True)
class RoscoFiles:
    """Where the controller library, its runtime libraries and the input files are."""

    library: Path          # libdiscon.so
    runtime: tuple         # libgfortran, libquadmath, ... it links against (auditwheel copies)
    discon: Path           # DISCON.IN (NREL 5 MW)
    performance: Path      # Cp_Ct_Cq.NREL5MW.txt
    windows_library: Path | None = None  # DISCON.dll cross-built by install-rosco, if any

    def check(self) -> None:
        for p in (self.library, self.discon, self.performance, *self.runtime):
            if not Path(p).is_file():
                raise FileNotFoundError(f"ROSCO file not found: {p}")


ROSCO_VERSION = "2.10.6"    # the DISCON interface and the NREL 5 MW inputs this model is tested with
#: where ``floatdamp install-rosco`` puts ROSCO's Windows DLL (built from the sdist), in rosco_home()
WINDOWS_LIBRARY = "win64/DISCON.dll"
ROSCO_INSTALL_COMMAND = "floatdamp install-rosco"


def rosco_home() -> Path:
    """Where ``floatdamp install-rosco`` unpacks the controller: inside this Python environment
    (``$FLOATDAMP_ROSCO_HOME`` overrides), so that pip never sees an installed ``rosco``
    distribution whose own dependencies (WISDEM, OpenMDAO, ...) are missing."""
    import sys

    env = os.environ.get("FLOATDAMP_ROSCO_HOME")
    return Path(env) if env else Path(sys.prefix) / "share" / "floatdamp" / f"rosco-{ROSCO_VERSION}"


def _rosco_files_under(site: Path) -> RoscoFiles:
    """The files as the ``rosco`` wheel lays them out (``Examples/`` beside ``rosco/``)."""
    runtime = tuple(sorted((site / "rosco.libs").glob("*.so*")))
    case = site.joinpath(*ROSCO_CASE)
    return RoscoFiles(site / "rosco" / "lib" / "libdiscon.so", runtime, case / DISCON_NAME,
                      case / PERF_NAME)


def installed_rosco_files() -> RoscoFiles:
    """ROSCO's files: those unpacked by ``floatdamp install-rosco``, else those of an installed
    ``rosco`` package."""
    import importlib.util

    home = rosco_home()
    if (home / "rosco" / "lib" / "libdiscon.so").is_file():
        files = _rosco_files_under(home)
        files.check()
        dll = home / WINDOWS_LIBRARY
        return replace(files, windows_library=dll) if dll.is_file() else files
    spec = importlib.util.find_spec("rosco")
    if spec is None or spec.origin is None:
        raise FileNotFoundError(
            f"ROSCO's controller is not installed: run `{ROSCO_INSTALL_COMMAND}` (unpacks the "
            f"rosco {ROSCO_VERSION} wheel into {home}, no other packages)")
    files = _rosco_files_under(Path(spec.origin).resolve().parent.parent)
    files.check()
    return files


def bundled_rosco_files(folder) -> RoscoFiles:
    """The files as :func:`floatdamp.harness.fmus.turbine_build.build_rotor_fmu` lays them in the FMU."""
    folder = Path(folder)
    runtime = tuple(sorted((folder / "runtime").glob("*.so*")))
    files = RoscoFiles(folder / "libdiscon.so", runtime, folder / DISCON_NAME,
                       folder / PERF_NAME)
    files.check()
    return files


# --------------------------------------------------------------------------- DISCON.IN
class DisconFile:
    """A ROSCO ``DISCON.IN``: ``value(s)  ! Name - description`` lines, read and rewritten."""

    def __init__(self, text: str):
        self.lines = text.splitlines()
        self.index = {}
        for i, line in enumerate(self.lines):
            value, sep, comment = line.partition("!")
            words = comment.split()
            if sep and value.strip() and words:
                self.index[words[0]] = i

    @classmethod
    def read(cls, path) -> "DisconFile":
        return cls(Path(path).read_text())

    def raw(self, name: str) -> str:
        if name not in self.index:
            raise KeyError(f"DISCON.IN has no entry {name}")
        return self.lines[self.index[name]].partition("!")[0].strip()

    def floats(self, name: str) -> np.ndarray:
        return np.array([float(w) for w in self.raw(name).split()])

    def float(self, name: str) -> float:
        return float(self.raw(name).split()[0])

    def set(self, name: str, value) -> None:
        """Replace the value field of ``name`` (a number, a sequence or a quoted string)."""
        if isinstance(value, str):
            text = f'"{value}"'
        elif np.ndim(value):
            text = "  ".join(f"{v:.10g}" for v in value)
        else:
            text = f"{value:.10g}"
        i = self.index[name]
        comment = self.lines[i].partition("!")[2]
        # ROSCO's parser needs a blank between the values and the "!" of a long array line
        self.lines[i] = f"{text:<19} !{comment}"

    def text(self) -> str:
        return "\n".join(self.lines) + "\n"


# --------------------------------------------------------------------------- Cp/Ct/Cq
class PerformanceTables:
    """ROSCO rotor performance surfaces Cp, Ct, Cq (-) on a (TSR, pitch) grid.

    ``tsr`` (n_tsr,) and ``pitch`` (n_pitch,) in rad are increasing; ``table`` is
    (n_tsr, n_pitch, 3) holding (Cp, Ct, Cq).
    """

    def __init__(self, tsr, pitch, cp, ct, cq):
        self.tsr = np.asarray(tsr, float)
        self.pitch = np.asarray(pitch, float)
        self.table = np.stack([cp, ct, cq], axis=-1).astype(float)
        if self.table.shape != (self.tsr.size, self.pitch.size, 3):
            raise ValueError("performance table shape does not match its TSR and pitch vectors")
        self._tsr = self.tsr.tolist()
        self._pitch = self.pitch.tolist()
        self._rows = self.table.tolist()

    @classmethod
    def read(cls, path) -> "PerformanceTables":
        """Parse a ROSCO ``Cp_Ct_Cq`` text file (pitch vector in deg, TSR vector, 3 matrices)."""
        blocks, current = [], None
        for line in Path(path).read_text().splitlines():
            s = line.strip()
            if s.startswith("#"):
                current = []
                blocks.append((s, current))
            elif s and current is not None:
                current.append([float(w) for w in s.split()])
        by_title = {}
        for title, rows in blocks:
            t = title.lower()
            for key in ("pitch angle", "tsr vector", "power", "thrust", "torque"):
                if key in t and rows:
                    by_title[key] = rows
        missing = {"pitch angle", "tsr vector", "power", "thrust", "torque"} - set(by_title)
        if missing:
            raise ValueError(f"{path}: no {', '.join(sorted(missing))} block")
        pitch = np.radians(by_title["pitch angle"][0])
        tsr = np.array(by_title["tsr vector"][0])
        return cls(tsr, pitch, *(np.array(by_title[k]) for k in ("power", "thrust", "torque")))

    @staticmethod
    def _locate(grid, x):
        """Index i and weight w with x = (1-w) grid[i] + w grid[i+1], x clipped to the grid."""
        if x <= grid[0]:
            return 0, 0.0
        if x >= grid[-1]:
            return len(grid) - 2, 1.0
        i = bisect_right(grid, x) - 1
        return i, (x - grid[i]) / (grid[i + 1] - grid[i])

    def coefficients(self, tsr: float, pitch: float):
        """(Cp, Ct, Cq) at tip-speed ratio ``tsr`` (-) and pitch (rad); bilinear, clipped."""
        i, u = self._locate(self._tsr, tsr)
        j, w = self._locate(self._pitch, pitch)
        r0, r1 = self._rows[i], self._rows[i + 1]
        a, b, c, d = r0[j], r0[j + 1], r1[j], r1[j + 1]
        return tuple((1 - u) * ((1 - w) * a[k] + w * b[k]) + u * ((1 - w) * c[k] + w * d[k])
                     for k in range(3))

    def cq(self, tsr: float, pitch: float) -> float:
        i, u = self._locate(self._tsr, tsr)
        j, w = self._locate(self._pitch, pitch)
        r0, r1 = self._rows[i], self._rows[i + 1]
        return ((1 - u) * ((1 - w) * r0[j][2] + w * r0[j + 1][2])
                + u * ((1 - w) * r1[j][2] + w * r1[j + 1][2]))


# --------------------------------------------------------------------------- aerodynamics
class Rotor:
    """Quasi-steady rotor loads from the performance tables (see the module docstring)."""

    def __init__(self, tables: PerformanceTables, radius=ROTOR_RADIUS, rho=RHO_AIR):
        self.tables = tables
        self.radius = radius
        self.rho = rho
        self.area = math.pi * radius ** 2

    def torque(self, omega: float, pitch: float, v: float) -> float:
        """Aerodynamic torque (N m) at rotor speed omega (rad/s), pitch (rad), relative wind v."""
        v = max(v, V_MIN)
        return 0.5 * self.rho * self.area * self.radius * self.tables.cq(omega * self.radius / v,
                                                                         pitch) * v * v

    def loads(self, omega: float, pitch: float, v: float):
        """(thrust N, torque N m, shaft power W, tip-speed ratio) at the operating point.

        The power is torque x omega from the Cq surface (the one the drivetrain integrates),
        not from Cp: bilinear interpolation of Cp and of Cq = Cp / lambda differ by up to a few
        percent where Cp is small (high pitch, low lambda), and this keeps the steady power
        balance exact.
        """
        v = max(v, V_MIN)
        tsr = omega * self.radius / v
        _, ct, cq = self.tables.coefficients(tsr, pitch)
        q = 0.5 * self.rho * self.area * v * v
        torque = q * self.radius * cq
        return q * ct, torque, torque * omega, tsr


# --------------------------------------------------------------------------- ROSCO's output
#: DISCON.IN arrays and the entry giving their length. With a length of 0 (the shipped NREL
#: 5 MW file: F_NumNotchFilts = 0, no notch filter) the file still holds one placeholder
#: value, and ROSCO says "ROSCO Warning: Did not find correct size F_NotchFreqs in input
#: file. Using default value of [0.0]" at every start: a note, not a problem.
ARRAY_LENGTHS = {"F_NotchFreqs": "F_NumNotchFilts", "F_NotchBetaNum": "F_NumNotchFilts",
                 "F_NotchBetaDen": "F_NumNotchFilts"}
_SIZE_NOTE = re.compile(r"Did not find correct size (\w+) in input file")


def empty_arrays(discon: "DisconFile") -> frozenset:
    """The arrays of ARRAY_LENGTHS that ``discon`` declares with length 0."""
    out = set()
    for name, length in ARRAY_LENGTHS.items():
        try:
            if discon.float(length) == 0:
                out.add(name)
        except (KeyError, ValueError, IndexError):
            pass
    return frozenset(out)


def rosco_notices(lines, empty=frozenset()) -> list[tuple[bool, str]]:
    """ROSCO's printed lines as (warning?, text) messages: each line that says "warning" or
    "error" is one warning, except the size notes of arrays declared empty (``empty``);
    the rest (its banner: version, credits) and those notes are one informational message."""
    info, out = [], []
    for line in lines:
        note = _SIZE_NOTE.search(line)
        low = line.lower()
        if ("warning" in low or "error" in low) and not (note and note.group(1) in empty):
            out.append((True, line))
        else:
            info.append(line)
    return ([(False, "\n".join(info))] if info else []) + out


# --------------------------------------------------------------------------- ROSCO via ctypes
_RUNTIME_LOADED = {}


class DisconController:
    """One private instance of ROSCO's ``DISCON`` (Bladed-style interface, float32 avrSWAP).

    ``DISCON(avrSWAP, aviFAIL, accINFILE, avcOUTNAME, avcMSG)`` (ROSCO ``DISCON.F90``, BIND(C)):
    avrSWAP is a float32 array (record r is ``avrSWAP[r-1]``); aviFAIL an int that ROSCO sets
    (< 0: error, message in avcMSG); accINFILE the DISCON.IN path and avcOUTNAME the root name
    for output files, both NUL-terminated with their lengths (+1) in records 50 and 51; avcMSG
    a buffer whose size is record 49. Status (record 1): 0 first call, 1 later calls, -1 last.

    ``discon`` is the DisconFile text to use (already edited); ``files`` the ROSCO files.
    """

    N_SWAP = 2048          # >= 1018: Ext_Interface = 1 reads platform records 1001-1018
    MSG_SIZE = 1024

    def __init__(self, files: RoscoFiles, discon: DisconFile, dt: float):
        self.dt = float(dt)
        self.swap = (ctypes.c_float * self.N_SWAP)()
        self.fail = ctypes.c_int(0)
        self.msg = ctypes.create_string_buffer(self.MSG_SIZE)
        self.calls = 0
        self.finished = False
        self.messages: list[tuple[bool, str]] = []  # (warning?, text) ROSCO printed, to log
        self.empty_arrays = empty_arrays(discon)
        self._handle = None
        self._stdout = tempfile.TemporaryFile()  # ROSCO's standard output lands here
        self._tmp = Path(tempfile.mkdtemp(prefix="floatdamp_rosco_"))
        try:
            self._load(files)
            perf = self._tmp / PERF_NAME
            shutil.copyfile(files.performance, perf)
            discon.set("PerfFileName", str(perf))
            discon.set("LoggingLevel", 0)   # no .RO.dbg / .dbg2 / .dbg3 files
            discon.set("Echo", 0)           # no .echo file
            infile = self._tmp / DISCON_NAME
            infile.write_text(discon.text())
            self.infile = ctypes.create_string_buffer(str(infile).encode())
            self.outname = ctypes.create_string_buffer(str(self._tmp / "rosco").encode())
        except BaseException:
            self.close()
            raise

    def _load(self, files: RoscoFiles) -> None:
        # the copied library cannot find its runtime via $ORIGIN: load those first, by path
        # and globally, so the dynamic linker resolves them by soname
        # (they depend on each other: retry in passes until every one loads)
        pending = [Path(p) for p in files.runtime if Path(p).name not in _RUNTIME_LOADED]
        if pending:  # read by libgfortran when it loads: write units 6 at once, no buffer
            os.environ["GFORTRAN_UNBUFFERED_PRECONNECTED"] = "y"
        while pending:
            failed, error = [], None
            for lib in pending:
                try:
                    _RUNTIME_LOADED[lib.name] = ctypes.CDLL(str(lib), mode=ctypes.RTLD_GLOBAL)
                except OSError as exc:
                    failed.append(lib)
                    error = exc
            if len(failed) == len(pending):
                raise error
            pending = failed
        private = self._tmp / f"libdiscon_{uuid.uuid4().hex}.so"
        shutil.copyfile(files.library, private)
        try:
            lib = ctypes.CDLL(str(private), mode=ctypes.RTLD_LOCAL)
        finally:
            private.unlink()  # the mapping stays; nothing is left on disk
        self._lib = lib
        self._handle = lib._handle
        self._discon = lib.DISCON
        self._discon.restype = None
        self._discon.argtypes = [ctypes.POINTER(ctypes.c_float), ctypes.POINTER(ctypes.c_int),
                                 ctypes.c_char_p, ctypes.c_char_p, ctypes.c_char_p]

    def call(self, status: int, time: float, *, gen_speed: float, rotor_speed: float,
             pitch: float, gen_torque: float, elec_power: float, shaft_power: float,
             wind: float, fa_acc: float, azimuth: float):
        """One controller call; returns (pitch command rad, generator torque demand N m).

        Measurements: generator speed (rad/s, HSS), rotor speed (rad/s), blade pitch (rad),
        generator torque (N m, HSS), electrical and shaft power (W), hub-height wind (m/s),
        tower-top fore-aft acceleration (m/s^2), rotor azimuth (rad).
        Raises RuntimeError with ROSCO's message if it reports a failure.
        """
        if self.finished:
            raise RuntimeError("the ROSCO instance was already finished")
        if status == 0 and not ((self._tmp / PERF_NAME).is_file()
                                and Path(self.infile.value.decode()).is_file()):
            # ROSCO stops the whole process (a Fortran runtime error) on a missing input
            raise RuntimeError("ROSCO's input files are gone before its first call (removed "
                               "by another process?); calling it would stop the process")
        s = self.swap
        s[0] = status
        s[1] = time
        s[2] = self.dt
        s[3] = s[32] = s[33] = pitch       # records 4, 33, 34: blade pitch angles
        s[9] = 0                           # record 10: pitch position actuator requested
        s[13] = shaft_power                # record 14: measured shaft power
        s[14] = elec_power                 # record 15: measured electrical power
        s[19] = gen_speed                  # record 20
        s[20] = rotor_speed                # record 21
        s[22] = gen_torque                 # record 23: measured generator torque
        s[23] = 0.0                        # record 24: nacelle yaw error
        s[26] = wind                       # record 27: hub wind speed
        s[27] = 0                          # record 28: collective pitch control
        s[36] = 0.0                        # record 37: nacelle heading
        s[48] = self.MSG_SIZE              # record 49: message buffer size
        s[49] = len(self.infile.value) + 1  # record 50
        s[50] = len(self.outname.value) + 1  # record 51
        s[52] = fa_acc                     # record 53: tower-top fore-aft acceleration
        s[53] = 0.0                        # record 54: side-side acceleration
        s[59] = azimuth                    # record 60
        s[60] = 3                          # record 61: number of blades
        s[82] = 0.0                        # record 83: nacelle rotational acceleration
        self.fail.value = 0
        self._quiet_call()
        self.calls += 1
        if status == 0:
            shutil.rmtree(self._tmp, ignore_errors=True)  # inputs read; nothing else is written
        if self.fail.value < 0:
            raise RuntimeError("ROSCO: " + self.msg.value.decode(errors="replace").strip())
        return float(s[44]), float(s[46])

    def _quiet_call(self) -> None:
        """Call DISCON with file descriptor 1 sent to a private file, so that ROSCO's banner
        and warnings (Fortran ``print``/``write(*,*)``) do not mix with the host's standard
        output (e.g. a JSON report); they are kept in ``messages`` instead."""
        with console_lock():  # one redirection at a time in the process
            saved = os.dup(1)
            try:
                os.dup2(self._stdout.fileno(), 1)
                self._discon(self.swap, ctypes.byref(self.fail), self.infile, self.outname,
                             self.msg)
            finally:
                os.dup2(saved, 1)
                os.close(saved)
        fd = self._stdout.fileno()
        if os.fstat(fd).st_size:
            self._stdout.seek(0)
            text = self._stdout.read().decode(errors="replace")
            self._stdout.seek(0)
            self._stdout.truncate()
            lines = [ln.strip() for ln in text.splitlines()]
            self.messages += rosco_notices([ln for ln in lines if ln.strip("-* ")],
                                           self.empty_arrays)

    def close(self) -> None:
        """Last call (status -1) if it was started, then unload the private library copy."""
        if self._handle is not None and self.calls and not self.finished:
            try:
                self.swap[0] = -1
                self.fail.value = 0
                self._quiet_call()
            except Exception:
                pass
        self.finished = True
        if self._handle is not None:
            import _ctypes

            handle, self._handle = self._handle, None
            self._discon = None
            self._lib = None
            try:
                _ctypes.dlclose(handle)
            except OSError:
                pass
        shutil.rmtree(self._tmp, ignore_errors=True)
        self._stdout.close()


# --------------------------------------------------------------------------- operating point
@dataclass(frozen=True)
class ControllerSettings:
    """The DISCON.IN values the steady operating point needs (SI, HSS side for the generator)."""

    tsr_opt: float          # VS_TSRopt (-)
    gen_speed_min: float    # VS_MinOMSpd (rad/s)
    gen_speed_rated: float  # VS_RefSpd (rad/s)
    rated_power: float      # VS_RtPwr (W, electrical)
    efficiency: float       # VS_GenEff / 100
    fine_pitch: float       # PC_FinePit (rad)
    ps_wind: np.ndarray     # PS_WindSpeeds (m/s)
    ps_pitch: np.ndarray    # PS_BldPitchMin (rad)

    @classmethod
    def from_discon(cls, d: DisconFile) -> "ControllerSettings":
        return cls(d.float("VS_TSRopt"), d.float("VS_MinOMSpd"), d.float("VS_RefSpd"),
                   d.float("VS_RtPwr"), d.float("VS_GenEff") / 100.0, d.float("PC_FinePit"),
                   d.floats("PS_WindSpeeds"), d.floats("PS_BldPitchMin"))

    @property
    def rated_torque(self) -> float:
        """Generator torque at rated power and speed (N m, HSS)."""
        return self.rated_power / (self.efficiency * self.gen_speed_rated)


def operating_point(rotor: Rotor, settings: ControllerSettings, v: float,
                    peak_shaving: bool = True):
    """Steady (rotor speed rad/s, pitch rad, generator torque N m) that ROSCO aims at for wind v.

    Below rated: tip-speed-ratio tracking ``Omega = lambda_opt v / R`` between the minimum and
    rated generator speeds, pitch at its minimum (fine pitch, or the peak-shaving schedule
    PS_BldPitchMin(v) when ``peak_shaving``), generator torque balancing the aerodynamic torque.
    Above rated (balance torque above the rated torque at rated speed): rated speed and rated
    torque, pitch from the torque balance (bisection). Used for initial conditions.
    """
    n = GEARBOX_RATIO
    v = max(v, V_MIN)
    beta_min = settings.fine_pitch
    if peak_shaving:
        beta_min = max(beta_min, float(np.interp(v, settings.ps_wind, settings.ps_pitch)))
    om_min = settings.gen_speed_min / n
    om_rated = settings.gen_speed_rated / n
    omega = min(max(settings.tsr_opt * v / rotor.radius, om_min), om_rated)
    q_gen = rotor.torque(omega, beta_min, v) / n
    if omega < om_rated or q_gen <= settings.rated_torque:
        return omega, beta_min, max(q_gen, 0.0)
    target = settings.rated_torque * n
    lo, hi = beta_min, rotor.tables.pitch[-1]
    if rotor.torque(omega, hi, v) > target:
        return omega, hi, settings.rated_torque
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if rotor.torque(omega, mid, v) > target:
            lo = mid
        else:
            hi = mid
    return omega, 0.5 * (lo + hi), settings.rated_torque


# --------------------------------------------------------------------------- FMU variables
ROTOR_VARIABLES = (
    Variable("wind_speed", "input", "Real", "m/s", 8.0,
             "free-stream wind speed at hub height, along +x (downwind)", -50.0, 80.0),
    Variable("hub_velocity", "input", "Real", "m/s", 0.0,
             "fore-aft velocity of the hub along +x (downwind)", -30.0, 30.0),
    Variable("controller_dt", "parameter", "Real", "s", 0.0125,
             "ROSCO sample time (DISCON DT); rotor speed integrated between samples",
             0.001, 0.1),
    Variable("initial_rotor_speed", "parameter", "Real", "rpm", 0.0,
             "rotor speed at the start; 0: ROSCO's steady operating point for the initial "
             "relative wind", 0.0, 20.0),
    Variable("peak_shaving", "parameter", "Integer", "", 1,
             "ROSCO PS_Mode: 1 minimum-pitch schedule PS_BldPitchMin (as shipped), 0 off", 0, 1),
    Variable("floating_feedback_gain", "parameter", "Real", "s", 0.0,
             "ROSCO Fl_Kp (rad of pitch per m/s of nacelle velocity, < 0 damps); 0: Fl_Mode 0 "
             "as shipped, else Fl_Mode 1", -1.0, 1.0),
    Variable("pitch_loop_frequency", "parameter", "Real", "rad/s", 0.0,
             "closed-loop natural frequency omega_pc of the blade-pitch PI loop: the gain "
             "schedule of floatdamp.aero.tuning (ROSCO toolbox method); 0: DISCON.IN's "
             "schedule as shipped (land tuning, 0.6 rad/s)", 0.0, 2.0),
    Variable("pitch_loop_damping", "parameter", "Real", "", 0.7,
             "closed-loop damping ratio zeta_pc of the blade-pitch loop (with "
             "pitch_loop_frequency > 0)", 0.05, 5.0),
    Variable("rotor_state", "parameter", "Integer", "", 0,
             "0 operating (ROSCO), 1 parked (feathered to 90 deg, held at zero speed), "
             "2 idling (feathered, free to spin, no generator torque); feathered: no "
             "aerodynamic load (module docstring), ROSCO not called", 0, 2),
    Variable("floating_filter_frequency", "parameter", "Real", "rad/s", 2.0 * math.pi / 26.8,
             "ROSCO F_FlCornerFreq with damping 1 (toolbox: the platform pitch frequency; "
             "default OC4, 26.8 s)", 0.01, 10.0),
    Variable("thrust", "output", "Real", "N", 0.0,
             "rotor thrust on the hub along +x (downwind)"),
    Variable("rotor_speed", "output", "Real", "rpm", 0.0, "rotor (low-speed shaft) speed"),
    Variable("blade_pitch", "output", "Real", "deg", 0.0, "collective blade pitch"),
    Variable("generator_torque", "output", "Real", "N.m", 0.0,
             "generator torque (high-speed shaft) demanded by ROSCO"),
    Variable("generator_power", "output", "Real", "W", 0.0,
             "electrical power, efficiency 94.4 %"),
    Variable("aero_power", "output", "Real", "W", 0.0, "aerodynamic (rotor shaft) power"),
)

#: Longest communication step of Rotor5MW, s: at most 10,000 ROSCO calls (about 1.3 s here)
#: at the shortest controller_dt, 800 at the default; longer steps are refused at once.
MAX_STEP = 10.0

#: rotor_state values, and the blade pitch of a feathered rotor (rad)
OPERATING, PARKED, IDLING = 0, 1, 2
ROTOR_STATES = ("operating", "parked", "idling")   # index = rotor_state
FEATHERED = math.pi / 2

#: Cut-in and cut-out of the NREL 5 MW (Jonkman et al. 2009 Table 1-1): the FMU runs outside
#: them too (no start-up or shut-down logic), but the tables are only meaningful within.
CUT_IN, CUT_OUT = 3.0, 25.0


class RotorStepper:
    """The Rotor5MW co-simulation engine behind the FMU (and usable without one).

    ``files`` are the ROSCO files (installed wheel by default). Usage: ``set`` parameters and
    inputs, ``initialize(t0)``, then ``step(t, h)`` repeatedly, ``close()`` at the end. Methods
    return an error message (str) or None; they never raise for bad values.
    """

    def __init__(self, files: RoscoFiles | None = None):
        self.files = files
        self.store = VariableStore(ROTOR_VARIABLES)
        self.outputs = {v.name: 0.0 for v in ROTOR_VARIABLES if v.causality == "output"}
        self.controller: DisconController | None = None
        self.time = 0.0
        self.state = OPERATING
        self._ready = False

    # ---------------------------------------------------------------- variables
    def set(self, name: str, value) -> str | None:
        var = self.store.variables.get(name)
        if var is not None and var.causality == "parameter" and self._ready:
            return f"{name} is a fixed parameter: set it before initialisation"
        if var is not None and var.causality == "output":
            return f"{name} is an output"
        return self.store.set(name, value)

    def get(self, name: str):
        if name in self.outputs:
            return self.outputs[name]
        return self.store.values[name]

    # ---------------------------------------------------------------- model
    def initialize(self, start_time: float = 0.0) -> str | None:
        """Load ROSCO, put the rotor at its initial operating point, first controller call."""
        msg = self.store.first_error()
        if msg is not None:
            return msg
        self.close()
        val = self.store.values
        self.state = int(val["rotor_state"])
        try:
            from .tuning import controller_discon  # tuning imports this module

            files = self.files or installed_rosco_files()
            self.settings = ControllerSettings.from_discon(DisconFile.read(files.discon))
            self.rotor = Rotor(PerformanceTables.read(files.performance))
            self.discon = controller_discon(
                self.rotor, DisconFile.read(files.discon),
                pitch_loop_frequency=float(val["pitch_loop_frequency"]),
                pitch_loop_damping=float(val["pitch_loop_damping"]),
                floating_feedback_gain=float(val["floating_feedback_gain"]),
                floating_filter_frequency=float(val["floating_filter_frequency"]),
                peak_shaving=bool(val["peak_shaving"]))
            self.dt = float(val["controller_dt"])
            if self.state == OPERATING:  # a feathered rotor has no controller to call
                # a copy: the controller rewrites its own (logging off, file paths)
                self.controller = DisconController(files, DisconFile(self.discon.text()),
                                                   self.dt)
        except (OSError, ValueError, KeyError, FloatdampInputError) as exc:
            self.close()
            return f"Rotor5MW could not load ROSCO: {exc}"
        self.time = self.t0 = float(start_time)
        v_rel = val["wind_speed"] - val["hub_velocity"]
        if self.state != OPERATING:
            # feathered, no generator torque; parked: held at zero speed, idling: free at the
            # initial speed (no aerodynamic torque on feathered blades, module docstring)
            self.omega = 0.0 if self.state == PARKED else val["initial_rotor_speed"] / RPM
            self.pitch, self.q_gen, self.azimuth, self.k = FEATHERED, 0.0, 0.0, 0
            self._v_prev, self._acc = val["hub_velocity"], 0.0
            self._ready = True
            self._outputs()
            return None
        omega, pitch, q_gen = operating_point(self.rotor, self.settings, v_rel,
                                              bool(val["peak_shaving"]))
        if val["initial_rotor_speed"] > 0.0:
            omega = val["initial_rotor_speed"] / RPM
            q_gen = min(max(self.rotor.torque(omega, pitch, v_rel) / GEARBOX_RATIO, 0.0),
                        self.settings.rated_torque)
        self.omega, self.pitch, self.q_gen = omega, pitch, q_gen
        self.azimuth = 0.0
        self._v_prev = val["hub_velocity"]
        self._acc = 0.0
        self.k = 0
        try:
            self._control(0)
        except RuntimeError as exc:
            self.close()
            return str(exc)
        self._ready = True
        self._outputs()
        return None

    def _control(self, status: int) -> None:
        v_rel = self.store.values["wind_speed"] - self.store.values["hub_velocity"]
        n = GEARBOX_RATIO
        p_mech = self.q_gen * n * self.omega
        pitch, q_gen = self.controller.call(
            status, self.t0 + self.k * self.dt, gen_speed=n * self.omega,
            rotor_speed=self.omega, pitch=self.pitch, gen_torque=self.q_gen,
            elec_power=GENERATOR_EFFICIENCY * p_mech, shaft_power=p_mech, wind=v_rel,
            fa_acc=self._acc, azimuth=self.azimuth)
        if not (math.isfinite(pitch) and math.isfinite(q_gen)):
            raise RuntimeError(f"ROSCO returned a non-finite command at t = {self.time:g} s")
        self.pitch, self.q_gen = pitch, q_gen
        self.k += 1

    def _integrate(self, h: float, v_rel: float) -> None:
        """RK4 of J dOmega/dt = Q(Omega) - N Q_gen over h with pitch, torque and wind held."""
        rotor, beta, load, j = self.rotor, self.pitch, GEARBOX_RATIO * self.q_gen, J_DRIVETRAIN
        om = self.omega
        k1 = (rotor.torque(om, beta, v_rel) - load) / j
        k2 = (rotor.torque(om + 0.5 * h * k1, beta, v_rel) - load) / j
        k3 = (rotor.torque(om + 0.5 * h * k2, beta, v_rel) - load) / j
        k4 = (rotor.torque(om + h * k3, beta, v_rel) - load) / j
        self.omega = om + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        self.azimuth = (self.azimuth + h * 0.5 * (om + self.omega)) % (2.0 * math.pi)

    def step(self, current_time: float, step_size: float) -> str | None:
        """Advance from ``current_time`` by ``step_size`` (s) with the inputs held."""
        if not self._ready:
            return "Rotor5MW is not initialised (or failed to initialise)"
        msg = self.store.first_error()
        if msg is not None:
            return msg
        if not (0.0 < step_size <= MAX_STEP):
            return (f"communication step size = {step_size!r} s is not allowed: expected > 0 "
                    f"and at most {MAX_STEP:g} s")
        val = self.store.values
        v_rel = val["wind_speed"] - val["hub_velocity"]
        self._acc = (val["hub_velocity"] - self._v_prev) / step_size
        self._v_prev = val["hub_velocity"]
        if self.state != OPERATING:  # no load on the feathered rotor: its speed is constant
            self.azimuth = (self.azimuth + step_size * self.omega) % (2.0 * math.pi)
            self.time = float(current_time) + step_size
            self._outputs()
            return None
        state = (self.omega, self.pitch, self.q_gen, self.azimuth, self.k)
        t, t_end = float(current_time), float(current_time) + step_size
        eps = 1e-9 * max(1.0, abs(t_end))
        try:
            while t < t_end - eps:
                t_sample = self.t0 + self.k * self.dt
                if t >= t_sample - eps:
                    self._control(1)
                    t_sample = self.t0 + self.k * self.dt
                t_next = min(t_end, t_sample)
                self._integrate(t_next - t, v_rel)
                t = t_next
        except RuntimeError as exc:
            self.omega, self.pitch, self.q_gen, self.azimuth, self.k = state
            return f"{exc} (t = {t:g} s); step rejected"
        if not math.isfinite(self.omega):
            self.omega, self.pitch, self.q_gen, self.azimuth, self.k = state
            return f"the rotor speed became non-finite at t = {current_time:g} s; step rejected"
        self.time = t_end
        self._outputs()
        return None

    def _outputs(self) -> None:
        val = self.store.values
        if self.state == OPERATING:
            thrust, _, p_aero, _ = self.rotor.loads(self.omega, self.pitch,
                                                    val["wind_speed"] - val["hub_velocity"])
        else:  # feathered: beyond the tables, loads not modelled (module docstring)
            thrust, p_aero = 0.0, 0.0
        out = self.outputs
        out["thrust"] = thrust
        out["rotor_speed"] = self.omega * RPM
        out["blade_pitch"] = math.degrees(self.pitch)
        out["generator_torque"] = self.q_gen
        out["generator_power"] = GENERATOR_EFFICIENCY * self.q_gen * GEARBOX_RATIO * self.omega
        out["aero_power"] = p_aero

    def messages(self) -> list[tuple[bool, str]]:
        """What ROSCO printed since the last call, as (warning?, text) (see rosco_notices);
        cleared on reading."""
        if self.controller is None:
            out, self._closing_messages = self._closing_messages, []
            return out
        out = self.controller.messages[:]
        self.controller.messages.clear()
        return out

    _closing_messages: list = []

    def close(self) -> None:
        """Final controller call and unload; safe to call more than once."""
        self._ready = False
        if self.controller is not None:
            self.controller.close()
            self._closing_messages = self.controller.messages[:]
            self.controller = None

