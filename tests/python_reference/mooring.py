"""The Python reference of the time-domain moorings: the quasi-static catenary and the
MoorDyn lines coupled at the fairleads, one communication step at a time (the native FMUs'
``semisub_mooring.c`` and ``moordyn_runtime.c`` are checked against these). The line data,
the catenary's closed forms and Newton solve, the fairlead kinematics and the MoorDyn input
are :mod:`floatdamp.hydrodynamics.mooring`'s.
"""
from __future__ import annotations

import contextlib
import ctypes
import functools
import math
import shutil
import tempfile
import weakref
from pathlib import Path

import numpy as np

from floatdamp.errors import FloatdampInputError, check_range
from floatdamp.hydrodynamics.mooring import (
    MAX_FAIRLEAD_SPEED, MOORDYN_GRID_TOL, OC4_MOORING, MooringLines, _body_offsets,
    CATENARY_MAX_ITER, CATENARY_TOL, _check_q, _check_q_list, _quiet_stdio, _wet_weight,
    default_moordyn_dt, fairlead_kinematics,
    generalised_load, rest_tensions, write_moordyn_input, _check_segments)
from floatdamp.platform import OC4, Platform
from python_reference.kernels import catenary_spread, moment_sum, pose_points


def check_mooring_domain(r, v, dt: float, anchors, max_reach: float) -> str | None:
    """Why fairleads at ``r`` (flat, 3 n) moving at ``v`` over ``dt`` are outside the
    coupling's domain, or None."""
    if not all(math.isfinite(a) for a in (*r, *v)):
        return "a fairlead position or velocity is not finite"
    for i, anchor in enumerate(anchors):
        p = r[3 * i:3 * i + 3]
        u = v[3 * i:3 * i + 3]
        d0 = math.dist(p, anchor)
        d1 = math.dist([a + b * dt for a, b in zip(p, u)], anchor)
        if not (d0 <= max_reach and d1 <= max_reach):
            return "a fairlead would be farther from its anchor than twice the line length"
        if not math.hypot(*u) <= MAX_FAIRLEAD_SPEED:
            return "a fairlead would move faster than the mooring model allows"
    return None


class CatenaryMooring:
    """The quasi-static catenary as the time-domain mooring (``mooring="catenary"``, FMU
    ``mooring_model = 3``), with the coupling interface of :class:`MoorDynMooring`.

    Per communication step the three lines' load at the pose at the step start, less the
    static load at rest, is held over the step (the drag's coupling). The lines have no
    dynamics: no line inertia, drag or damping, and their load follows the fairleads
    at once; this is MAP++'s model, OpenFAST's quasi-static mooring. Each line
    is solved by :func:`catenary_solve` from its tensions at rest, so the load is a
    function of the pose alone (no state to save; the native FMU does the same). A fairlead
    farther from its anchor than twice the unstretched line (:func:`check_mooring_domain`)
    or one no catenary reaches is refused with ``RuntimeError``.

    Args:
        platform: CG height, water density and gravity.
        lines: line data (default OC4).
    """

    def __init__(self, platform: Platform = OC4, lines: MooringLines = OC4_MOORING):
        self.platform = platform
        self.lines = lines
        self.w = _wet_weight(lines, platform)
        self._offsets_list = _body_offsets(lines, platform).tolist()
        self._anchors = [list(map(float, a)) for a in lines.anchors()]
        #: each line's (H, V) at rest (N), Newton's start at every pose
        self.rest_tensions = rest_tensions(platform, lines)
        self._static = np.array(self._total(0.0, [0.0, 0.0, 0.0]))

    def _total(self, t, q) -> tuple[float, float, float]:
        """Load of the lines about the CG at pose ``q`` (not less the static load)."""
        f, lev, _ = self._lines(t, q)
        return moment_sum(lev, f)

    def fairlead_tensions(self, q, t: float = 0.0) -> list[float]:
        """Each line's tension at its fairlead, ``sqrt(H^2 + V^2)`` (N), at pose ``q``
        (lines numbered as :attr:`MooringLines.headings_deg`); ``RuntimeError`` where no
        catenary reaches (as :meth:`step`)."""
        return self._lines(t, _check_q_list("q", q))[2]

    def _lines(self, t, q):
        """The lines at pose ``q``: forces on the fairleads (flat, 3 n), levers, tensions."""
        r, _, lev = pose_points(q, (0.0, 0.0, 0.0), self._offsets_list, self.platform.zG)
        L = self.lines.unstretched_length
        for i, (ax, ay, az) in enumerate(self._anchors):
            dx, dy, zf = r[3 * i] - ax, r[3 * i + 1] - ay, r[3 * i + 2] - az
            if not math.sqrt(dx * dx + dy * dy + zf * zf) <= 2.0 * L:  # the domain's reach
                raise RuntimeError(f"mooring domain at t = {t} s: a fairlead would be farther "
                                   "from its anchor than twice the line length")
        lines = catenary_spread(self._anchors, np.reshape(r, (-1, 3)), self.rest_tensions, L,
                                self.w, self.lines.EA, CATENARY_TOL, CATENARY_MAX_ITER)
        if isinstance(lines, int):
            raise RuntimeError(f"mooring at t = {t} s: no catenary of line {lines} reaches "
                               "its fairlead")
        return lines[0].ravel().tolist(), lev, lines[1].tolist()

    def static_load(self) -> np.ndarray:
        """(3,) load of the lines about the CG at the undisplaced pose (N, N, N m), the value
        :meth:`step` and :meth:`initialize` subtract."""
        return self._static.copy()

    def initialize(self, q, qd) -> np.ndarray:
        """The load at the initial pose ``q`` minus the static load (3,) (``qd`` unused)."""
        return self.step(q, qd, 0.0, 0.0)

    def step(self, q, qd, t: float, dt: float) -> np.ndarray:
        """The lines' load about the CG at pose ``q`` minus :meth:`static_load` (3,)
        (N, N, N m), to hold over ``[t, t + dt]``; ``qd``, ``t`` and ``dt`` are checked only
        (the catenary has no rate dependence)."""
        q = _check_q_list("q", q)
        _check_q_list("qd", qd)
        check_range("dt", dt, 0.0)
        t = check_range("t", t)
        Fx, Fz, My = self._total(t, q)
        s0 = self._static
        return np.array([Fx - s0[0], Fz - s0[1], My - s0[2]])

    def get_state(self) -> bytes:
        """No state: the load is a function of the pose (``b""``)."""
        return b""

    def mark(self):
        """No state to take back (the interface of :meth:`MoorDynMooring.mark`)."""
        return None

    def rollback(self, mark) -> None:
        """Nothing to take back."""

    def set_state(self, state: bytes) -> None:
        if state not in (b"", bytearray()):
            raise FloatdampInputError("state", type(state).__name__, "b'' from get_state()")

    def close(self) -> None:
        """Nothing to release (the interface of :class:`MoorDynMooring`)."""

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def _internal_steps(dt: float, dtm: float, most: int) -> int:
    """MoorDyn's internal steps for a step ``dt``: steps of ``min(dtM, what is left)`` until
    nothing is left (``MoorDyn::Step``, source/MoorDyn2.cpp of v2.7); counted to most + 1."""
    n = 0
    while dt > 0.0 and n <= most:
        dt -= dtm if dtm < dt else dt
        n += 1
    return n


@functools.lru_cache(maxsize=64)
def _grid_multiple(k: int, dtm: float) -> float:
    """The largest double <= ``k dtm`` that MoorDyn splits into exactly ``k`` steps: the
    rounding of k - 1 subtractions can leave a little more than ``dtm`` for the last one.
    Bisection between ``k dtm (1 - 1e-12)`` (k steps: the last one is about ``dtm``) and
    ``k dtm`` (MoorDyn's count grows with the step)."""
    hi = k * dtm
    if _internal_steps(hi, dtm, k) <= k:
        return hi
    lo = hi * (1.0 - 1e-12)
    while math.nextafter(lo, hi) < hi:
        mid = lo + 0.5 * (hi - lo)
        if not lo < mid < hi:
            mid = math.nextafter(lo, hi)
        if _internal_steps(mid, dtm, k) <= k:
            lo = mid
        else:
            hi = mid
    return lo


def moordyn_grid_step(dt: float, dtm: float) -> float:
    """The step to hand MoorDyn for a coupling step ``dt`` with internal step ``dtm``.

    A ``dt`` one rounding unit above ``k dtm`` makes MoorDyn take ``k`` steps and one more
    of about 1e-18 s, which moves the lines differently (measured: heave 1e-4 m apart
    within 50 s between 0.01 s and the next double above it, so OMSimulator and fmpy
    differed). A ``dt`` within :data:`MOORDYN_GRID_TOL` (relative) of ``k dtm`` is handed
    over as exactly ``k`` internal steps; any other ``dt`` as it is. The native FMUs do the
    same (moordyn_runtime.c, grid_step)."""
    if not dtm > 0.0:
        return dt
    k = math.floor(dt / dtm + 0.5)
    if k < 1 or k > 10_000_000 or not abs(dt - k * dtm) <= MOORDYN_GRID_TOL * dt:
        return dt
    return _grid_multiple(int(k), float(dtm))


def _restore_none_ref():
    """cmoordyn 2.7's ``deserialize`` returns ``Py_None`` without a new reference, so every
    call steals one reference from None (a crash after enough calls on Python < 3.12).
    Give it back; on a fixed wrapper (or immortal None) this only leaks a reference to None."""
    ctypes.pythonapi.Py_IncRef(ctypes.py_object(None))


def _close_system(system):
    import moordyn

    with contextlib.suppress(Exception):
        moordyn.Close(system)


def _point_tensions(f) -> list[float]:
    """Magnitudes of the point forces ``f`` (flat, 3 per point) (N)."""
    return [math.sqrt(f[i] ** 2 + f[i + 1] ** 2 + f[i + 2] ** 2) for i in range(0, len(f), 3)]


class MoorDynMooring:
    """One MoorDyn system of the mooring, coupled to the planar platform at its fairleads.

    Usage: ``m = MoorDynMooring(); m.initialize(q0, qd0)``, then per communication step
    ``F = m.step(q, qd, t, dt)``; ``m.close()`` at the end (also done on garbage collection).

    Args:
        platform: CG height, water density and gravity.
        segments: segments per line (integer >= 2).
        dt: MoorDyn internal step dtM (s, > 0); None: :func:`default_moordyn_dt`.
        workdir: parent directory of the private temporary directory holding the input
            file (and the header-only ``.out`` MoorDyn insists on); None: system temp.
        lines: line data (default OC4).

    The constructor builds the system at the undisplaced pose and records
    :meth:`static_load`; :meth:`initialize` rebuilds it at the initial pose.
    """

    def __init__(self, platform: Platform = OC4, *, segments: int = 20, dt=None,
                 workdir=None, lines: MooringLines = OC4_MOORING):
        import moordyn  # noqa: F401  (lazy: the core imports with numpy/scipy only)

        self.platform = platform
        self.lines = lines
        self.segments = _check_segments(segments)
        self.dt_internal = (default_moordyn_dt(lines, self.segments) if dt is None else
                            check_range("dt", dt, 0.0, 1.0, lo_open=True))
        self._offsets = _body_offsets(lines, platform)
        self._offsets_list = self._offsets.tolist()
        self._anchors = [list(map(float, a)) for a in lines.anchors()]
        self._dir = Path(tempfile.mkdtemp(prefix="floatdamp-moordyn-", dir=workdir))
        self._finalizer_dir = weakref.finalize(self, shutil.rmtree, str(self._dir), True)
        self._input = write_moordyn_input(self._dir / "oc4.txt", platform, lines,
                                          segments=self.segments, dt=self.dt_internal)
        self._system = None
        self._finalizer = None
        self._checkpoint = None  # see mark(): serialised lines, and the steps taken since
        self._replay = []
        #: each line's tension at its fairlead (N), lines numbered as
        #: :attr:`MooringLines.headings_deg`: the magnitude of the force MoorDyn's line
        #: puts on its coupled fairlead point (its end segment's tension plus the end node's
        #: half-segment weight and drag: 1.2 % above MoorDyn's GetLineFairTen at rest), at
        #: the time of the last step (or build, restore)
        self.tensions = [0.0] * lines.n_lines
        self._static = self._build(np.zeros(3), np.zeros(3))
        self._tensions0 = list(self.tensions)
        self._checkpoint_tensions = list(self.tensions)
        self._state0 = self.get_state()
        self._state_size = len(self._state0)

    # -- system life cycle
    def _build(self, q, qd) -> np.ndarray:
        """(Re)create and initialise the MoorDyn system at pose q; return the total load."""
        import moordyn

        self._release()
        self._checkpoint = None
        r, v, lever = fairlead_kinematics(q, qd, self._offsets, self.platform.zG)
        system, err = None, None
        with _quiet_stdio() as captured:  # the banner: MoorDyn_Create only
            try:
                system = moordyn.Create(str(self._input))
                moordyn.SetVerbosity(system, moordyn.LEVEL_NONE)
                moordyn.SetLogLevel(system, moordyn.LEVEL_NONE)
            except RuntimeError as exc:
                err = exc
        text = captured()
        if system is not None and err is None:
            # Init's warnings and errors into MoorDyn's log file, off the console
            log = self._dir / "moordyn.log"
            try:
                moordyn.SetLogFile(system, str(log))
                moordyn.SetLogLevel(system, moordyn.LEVEL_WRN)
                err = moordyn.Init(system, r.ravel().tolist(), v.ravel().tolist())
            except RuntimeError as exc:
                err = exc
            with contextlib.suppress(Exception):
                moordyn.SetLogLevel(system, moordyn.LEVEL_NONE)
            with contextlib.suppress(OSError):
                text += log.read_text(errors="replace")
                log.unlink()  # MoorDyn's stream to it stays open, silent from now on
        elif err is None:
            err = "MoorDyn_Create failed"
        #: what MoorDyn printed while building the lines (banner, Init's warnings)
        self.messages = " ".join(text.split())
        if err != 0:  # MoorDyn's own messages explain why
            if system is not None:
                _close_system(system)
            raise RuntimeError(f"MoorDyn could not build the mooring ({err}): {self.messages}")
        self._system = system
        self._finalizer = weakref.finalize(self, _close_system, system)
        f = np.asarray(moordyn.Step(system, r.ravel().tolist(), v.ravel().tolist(), 0.0, 0.0),
                       float).reshape(-1, 3)
        self.tensions = _point_tensions(f.ravel().tolist())
        return generalised_load(lever, f)

    def _release(self):
        if self._finalizer is not None:
            self._finalizer()  # closes the system once
            self._finalizer = None
        self._system = None

    def close(self) -> None:
        """Release the MoorDyn system and remove the private directory (idempotent)."""
        self._release()
        self._finalizer_dir()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def _live(self):
        if self._system is None:
            raise RuntimeError("MoorDynMooring is closed")
        return self._system

    # -- coupling
    def static_load(self) -> np.ndarray:
        """(3,) MoorDyn load about the CG at the undisplaced pose (N, N, N m), the value
        :meth:`step` and :meth:`initialize` subtract."""
        return self._static.copy()

    def initialize(self, q, qd) -> np.ndarray:
        """Rebuild the lines in static equilibrium at pose ``q`` (fairleads held; ``qd`` is
        the platform's velocity at t = 0) and return the load there minus the static load."""
        q = _check_q("q", q)
        qd = _check_q("qd", qd)
        if self._system is not None and not (np.any(q) or np.any(qd)):
            self.set_state(self._state0)  # the equilibrium at rest, as built (no re-solve)
            self.tensions = list(self._tensions0)
            return np.zeros(3)
        return self._build(q, qd) - self._static

    def step(self, q, qd, t: float, dt: float) -> np.ndarray:
        """Advance the lines over ``[t, t + dt]``, the fairleads moving from the pose ``q``
        with the velocities of the rates ``qd``; return the load about the CG at ``t + dt``
        minus :meth:`static_load` (3,) (N, N, N m).

        ``t`` is informational (the lines are autonomous without waves); MoorDyn keeps its
        own clock and sub-steps ``dt`` with :attr:`dt_internal`, ``dt`` put on that grid
        first (:func:`moordyn_grid_step`).
        """
        import moordyn

        system = self._live()
        q = _check_q_list("q", q)
        qd = _check_q_list("qd", qd)
        dt = check_range("dt", dt, 0.0, 10.0, lo_open=True)
        t = check_range("t", t)
        r, v, lev = pose_points(q, qd, self._offsets_list, self.platform.zG)
        why = check_mooring_domain(r, v, dt, self._anchors, 2.0 * self.lines.unstretched_length)
        if why is not None:  # MoorDyn could hang or return garbage there
            raise RuntimeError(f"mooring domain at t = {t} s: {why}")
        # MoorDyn's internal step is the input's dtM (repr, read back exactly: MoorDyn's
        # GetDt in the moordyn 2.7 Python wrapper returns None)
        dt_md = moordyn_grid_step(dt, self.dt_internal)
        try:
            f = moordyn.Step(system, r, v, t, dt_md)
        except RuntimeError as exc:
            raise RuntimeError(f"MoorDyn_Step failed at t = {t} s: {exc}") from exc
        if self._checkpoint is not None:
            self._replay.append((r, v, t, dt_md))
        self.tensions = _point_tensions(f)
        # The forces at t + dt act where MoorDyn moved the fairleads, r + v dt; the CG moved
        # by v_G dt, so each lever grew by (omega x lever) dt = (thd lz, -thd lx) dt.
        w = qd[2] * dt
        lev = [(lx + w * lz, lz - w * lx) for lx, lz in lev]
        Fx, Fz, My = moment_sum(lev, f)
        s0 = self._static
        return np.array([Fx - s0[0], Fz - s0[1], My - s0[2]])

    # -- taking a step back
    #: MoorDyn steps between two checkpoints of :meth:`mark`
    CHECKPOINT_STEPS = 32

    def mark(self):
        """A point to come back to with :meth:`rollback` (the lines as they are now).

        Serialising MoorDyn's lines costs 0.3-0.4 ms, more than a step of them: a mark is
        a checkpoint of the lines, renewed once :attr:`CHECKPOINT_STEPS` steps have been
        taken since it, plus the number of steps since. MoorDyn is deterministic, so replaying those steps with the
        same fairlead motion rebuilds the marked state exactly."""
        self._live()
        if self._checkpoint is None or len(self._replay) >= self.CHECKPOINT_STEPS:
            self._checkpoint = self.get_state()
            self._checkpoint_tensions = list(self.tensions)
            self._replay = []
        return len(self._replay)

    def rollback(self, mark) -> None:
        """Bring the lines back to where they were at :meth:`mark` ``mark`` (the last mark,
        or one after the last checkpoint)."""
        import moordyn

        if self._checkpoint is None or not 0 <= mark <= len(self._replay):
            raise RuntimeError("MoorDynMooring.rollback: no such mark")
        steps, checkpoint = self._replay[:mark], self._checkpoint
        tensions = self._checkpoint_tensions
        self.set_state(checkpoint)
        system = self._live()
        for r, v, t, dt in steps:
            tensions = _point_tensions(moordyn.Step(system, r, v, t, dt))
        self._checkpoint, self._replay = checkpoint, steps
        self.tensions = tensions

    # -- state
    def get_state(self) -> bytes:
        """The full MoorDyn state (node positions and velocities, integrator) as bytes."""
        import moordyn

        return bytes(moordyn.Serialize(self._live()))

    def set_state(self, state: bytes) -> None:
        """Restore a state from :meth:`get_state` of a system with the same input."""
        import moordyn

        system = self._live()
        if not isinstance(state, (bytes, bytearray)) or len(state) != self._state_size:
            raise FloatdampInputError("state", type(state).__name__,
                                      f"bytes of length {self._state_size} from get_state()")
        moordyn.Deserialize(system, bytes(state))
        _restore_none_ref()
        self._checkpoint, self._replay = None, []  # (tensions: the caller's, see cosim)

    @property
    def n_coupled_dof(self) -> int:
        import moordyn

        return int(moordyn.NCoupledDOF(self._live()))
