"""Response of the linearised platform to a JONSWAP sea, in the frequency domain.

The linear model (:meth:`SemisubModel.linear`, Cummins memory included, MoorDyn by its
catenary stiffness) is driven by the wave excitation ``X(omega)`` of the hydrodynamic data
(:meth:`HydroTable.excitation`, heading 0). The state response to a unit wave is
``x(omega) = (i omega I - A)^-1 B u(omega)``, evaluated as the coordinates' dynamic
stiffness solve :meth:`LinearSystem.receptance` (the damper coordinates eliminated in closed
form; :class:`LinearResponse`, through the eigen-decomposition of ``A``, is the independent
check); a signal ``y = c x`` has the variance ``int |c x(omega)|^2 S(omega) d omega``
(trapezoid rule over the JONSWAP band of :mod:`floatdamp.hydrodynamics.waves` on the grid of
:func:`frequency_grid`: an equal grid, the data's frequencies, and around every pole of the
model points equally spaced in ``u = asinh((omega - omega_d) / sigma)``: spacings of a fixed
fraction of the distance to the pole (never more than ``sigma`` near it), so the trapezoid
rule is as accurate on a peak of half-width ``sigma`` as on a broad one; an equal grid alone
needs spacings below ``sigma``, 2.4e-7 rad/s for the paper model's pitch. The grid is doubled
until every standard deviation changes by less than ``grid_tol``).

Viscous drag enters by stochastic equivalent linearisation, strip by strip and direction by
direction (:meth:`MorisonDrag.rest_elements`, as RAFT and other frequency-domain
floating-wind tools do): the quadratic drag ``k |u| u`` of a flow component ``u`` with a
Gaussian distribution of standard deviation ``sigma`` is replaced by ``sqrt(8/pi) sigma k u``,
with ``u = d . (u_wave - v_body)`` the relative velocity along the direction at the element's
still-water position. The linear coefficients give a damping matrix about the CG and a drag
excitation from the wave particle velocity; ``sigma`` is iterated to a relative change below
``drag_tol``. Without drag the result is the exact linear one.
"""
from __future__ import annotations

import functools
import math

import numpy as np

from ..errors import FloatdampInputError
from ..hydrodynamics.hydro import as_table
from ..mechanics.linear import LinearSystem
from ..hydrodynamics.waves import JONSWAP_GAMMA, Sea, jonswap, jonswap_band, wavenumber
from ..platform import OC4, Platform
from .exact import check_kd
from .model import SemisubModel

SQRT_8_PI = math.sqrt(8.0 / math.pi)
STD_KEYS = ("surge_m", "surge_swl_m", "heave_m", "pitch_deg", "nacelle_acceleration_m_s2")
#: Where each motion output is taken: surge differs between the CG and the still-water
#: reference point (x = 0, z = 0) by the pitch times their height apart, -zG.
OUTPUT_POINTS = {"surge_m": "CG", "surge_swl_m": "still-water reference point (0, 0)",
                 "heave_m": "CG (the same at the still-water point on the centreline)",
                 "pitch_deg": "rigid body"}


class LinearResponse:
    """Frequency responses of one linear model: ``response(omega, u)`` -> state (n, ns)."""

    def __init__(self, model: SemisubModel):
        lin = model.linear()
        A, B = lin.state_space()
        lam, V = np.linalg.eig(A)
        self.lam = lam
        self.V = V
        self.W = np.linalg.solve(V, B.astype(complex))  # V^-1 B (ns, 3)
        self.na = lin.n
        self.A, self.B = A, B

    def response(self, omega: np.ndarray, u: np.ndarray) -> np.ndarray:
        """State amplitudes (n, ns) for load amplitudes ``u`` (n, 3) at ``omega`` (n,)."""
        modal = (u @ self.W.T) / (1j * omega[:, None] - self.lam[None, :])
        return modal @ self.V.T


def _outputs(model: SemisubModel):
    """Rows of the output map over the active coordinates: (names, C (k, na), kind)."""
    n_act = len(model.active)
    names, rows = [], []
    e = np.eye(n_act)
    names += ["surge_m", "surge_swl_m", "heave_m", "pitch_deg"]
    # the still-water point sits -zG above the CG: x = x_CG + (0 - zG) theta
    rows += [e[0], e[0] - model.platform.zG * e[2], e[1], e[2] * 180.0 / math.pi]
    lever = model.platform.hub_lever
    names.append("nacelle_acceleration_m_s2")  # -omega^2 applied by the caller
    rows.append(e[0] + lever * e[2])
    if model.config != "baseline" and n_act > 3:
        for i, col in zip((2, 3, 4), _stroke_rows(model.eom, model.n, tuple(model.active))):
            names.append(f"stroke_{i}_m")
            rows.append(col)
    return names, np.array(rows)


@functools.lru_cache(maxsize=32)
def _stroke_rows(eom, n: int, active: tuple) -> np.ndarray:
    """(3, n_act) linearisation at rest of the generated stroke function (central
    differences) over the active coordinates: geometry only, so computed once per equation
    set (``eom`` is the generated module)."""
    full = np.zeros(n)
    h = 1e-6
    J = []
    for a in active:
        qp, qm = full.copy(), full.copy()
        qp[a], qm[a] = h, -h
        J.append((np.asarray(eom.strokes(qp), float) - np.asarray(eom.strokes(qm), float))
                 / (2 * h))
    J = np.array(J).T
    J.setflags(write=False)
    return J


class DragElements:
    """The drag elements at rest in a sea's frequencies: ``g`` (m, 3) maps the DOF rates to
    each element's flow component, ``u_wave`` (n, m) the unit-wave water velocity along it,
    ``k`` (m,) the quadratic coefficient (:meth:`MorisonDrag.rest_elements`)."""

    def __init__(self, omega, platform: Platform = OC4):
        xz, d, self.k = _rest_elements(platform)
        self.g = np.column_stack([d[:, 0], d[:, 1], d[:, 0] * xz[:, 1] - d[:, 1] * xz[:, 0]])
        kw = wavenumber(omega, platform.water_depth, platform.g)
        # the velocities per distinct wet centre (oc4: 161 of 419 rows), then per row
        pts, row = np.unique(xz, axis=0, return_inverse=True)
        U, W = _wave_velocity(omega, kw, platform.water_depth, pts[:, 0],
                              platform.zG + pts[:, 1])
        row = row.reshape(-1)
        self.u_wave = d[:, 0][None, :] * U[:, row] + d[:, 1][None, :] * W[:, row]

    def linear(self, c):
        """Damping matrix (3, 3) about the CG and drag excitation (n, 3) per unit wave of the
        element coefficients ``c`` (m,) (N s/m)."""
        return (self.g * c[:, None]).T @ self.g, (self.u_wave * c[None, :]) @ self.g


#: Largest condition number of the memory's eigenvectors for the modal kernel
#: (:class:`ModalMemorySystem`); beyond it the kernel is solved per frequency.
MODAL_MEMORY_COND = 1e6


@functools.lru_cache(maxsize=16)
def _memory_modes(Am_bytes, Bm_bytes, Cm_bytes, r: int, p: int):
    """``(Cm V, lambda, V^-1 Bm)`` of a memory (its bytes as the cache key) or None when its
    eigenvectors are too ill-conditioned (:data:`MODAL_MEMORY_COND`)."""
    Am = np.frombuffer(Am_bytes).reshape(r, r)
    Bm = np.frombuffer(Bm_bytes).reshape(r, p)
    Cm = np.frombuffer(Cm_bytes).reshape(p, r)
    lam, V = np.linalg.eig(Am)
    if not np.linalg.cond(V) <= MODAL_MEMORY_COND:
        return None
    return Cm @ V, lam, np.linalg.solve(V, Bm.astype(complex))


class ModalMemorySystem(LinearSystem):
    """A :class:`LinearSystem` whose memory kernel ``Cm (i omega I - Am)^-1 Bm`` comes from
    the eigen-decomposition of ``Am`` (once per memory): ``(Cm V) diag(1 / (i omega -
    lambda)) (V^-1 Bm)``, a product per frequency instead of an r x r solve (the Cummins
    memory of oc4 has r = 40: 45 times faster, equal to 2e-15 relative; its eigenvectors are
    orthonormal). The sea searches evaluate it on a new set of frequencies every time (each
    damper's own poles), where the solved kernel's cache never hits."""

    @classmethod
    def of(cls, lin: LinearSystem) -> LinearSystem:
        if lin.memory is None or isinstance(lin, cls):
            return lin
        return cls(lin.M, lin.C, lin.K, lin.F, lin.names, lin.memory)

    def memory_transfer(self, omega) -> np.ndarray:
        w = np.atleast_1d(np.asarray(omega, float))
        Am, Bm, Cm = (np.ascontiguousarray(X, float).tobytes() for X in self.memory)
        key = hash((Am, Bm, Cm, w.tobytes()))  # a search's shared grid: computed once
        hit = _MODAL_KERNELS.get(key)
        if hit is not None:
            return hit
        modes = _memory_modes(Am, Bm, Cm, *self.memory[1].shape)
        if modes is None:
            return super().memory_transfer(w)
        L, lam, R = modes
        g = 1.0 / (1j * w[:, None] - lam[None, :])  # (n, r)
        hit = (L[None, :, :] * g[:, None, :]) @ R
        hit.setflags(write=False)
        if len(_MODAL_KERNELS) >= 16:
            _MODAL_KERNELS.pop(next(iter(_MODAL_KERNELS)))
        _MODAL_KERNELS[key] = hit
        return hit


_MODAL_KERNELS: dict = {}


def receptance(model: SemisubModel, omega, load) -> np.ndarray:
    """``model.linear().receptance(omega, load)`` with the modal memory kernel
    (:class:`ModalMemorySystem`)."""
    return ModalMemorySystem.of(model.linear()).receptance(omega, load)


@functools.lru_cache(maxsize=8)
def _rest_elements(platform: Platform):
    """``(xz, direction, k)`` of :meth:`MorisonDrag.rest_elements` (geometry only: once per
    platform), read-only."""
    from ..hydrodynamics.drag import MorisonDrag

    el = MorisonDrag(platform).rest_elements()
    out = tuple(np.array(el[key], float) for key in ("xz", "direction", "k"))
    for a in out:
        a.setflags(write=False)
    return out


def response_power(model: SemisubModel, omega, load):
    """(output names, |y(omega)|^2 (n, k)) of the outputs of :func:`_outputs` for the load
    amplitudes ``load`` (n, 3); the nacelle acceleration is ``-omega^2`` times its motion."""
    names, C = _outputs(model)
    y = receptance(model, omega, load) @ C.T
    y[:, names.index("nacelle_acceleration_m_s2")] *= -omega ** 2
    return names, y.real ** 2 + y.imag ** 2


def _wave_velocity(sea_omega, k, depth, x, z):
    """Unit-amplitude (u, w) per element (m,) and frequency (n,): two (n, m) arrays,
    heading 0, phase of the elevation cos(omega t) at x = 0 (the conventions of
    :mod:`floatdamp.hydrodynamics.waves`)."""
    zc = np.minimum(z, 0.0)[None, :]
    kk = k[:, None]
    if math.isfinite(depth):
        e2 = np.exp(-2.0 * kk * depth)
        ez, ezh = np.exp(kk * zc), np.exp(-kk * (zc + 2.0 * depth))
        ch, sh = (ez + ezh) / (1.0 - e2), (ez - ezh) / (1.0 - e2)
    else:
        ch = sh = np.exp(kk * zc)
    ph = np.exp(-1j * kk * x[None, :]) * sea_omega[:, None]
    return ch * ph, 1j * sh * ph


#: The frequency grid (:func:`frequency_grid`) at level 1: equal points over the band, and
#: points per unit of ``u`` around each pole (spacing 1/16 of the distance to it). Levels
#: double both until the standard deviations converge.
GRID_POINTS = 200
POLE_POINTS = 16
#: The finest level tried (level 1 doubled 8 times): about 51,000 equal points, far beyond
#: what any damped pole needs, so a sea state refused there has an undamped resonance.
MAX_GRID_LEVEL = 256


#: The eigenvalues' round-off (machine epsilon times the largest, times this safety) must
#: stay below ``POLE_FLOOR`` times the band's lowest frequency: a very stiff, heavily damped
#: or nearly massless damper puts a fast mode beside the platform's slow ones, whose
#: half-widths (2.4e-7 rad/s for the paper model's pitch) would be lost to round-off.
POLE_RESOLUTION = 1e3
POLE_FLOOR = 1e-6


def model_poles(model: SemisubModel, band=None) -> np.ndarray:
    """Eigenvalues (1/s) of the linear model's state matrix (Cummins memory included).
    With ``band``: refused (FloatdampInputError, field ``"damper values"``) when one is not
    finite or the fastest one's round-off would blur the band (:data:`POLE_FLOOR`)."""
    A = model.linear().state_space()[0]
    lam = np.linalg.eigvals(A) if np.all(np.isfinite(A)) else np.array([np.nan])
    if band is not None:
        fast = float(np.max(np.abs(lam)))
        floor = POLE_RESOLUTION * np.finfo(float).eps * fast
        if not math.isfinite(fast) or floor > POLE_FLOOR * band[0]:
            raise FloatdampInputError(
                "damper values", dict(model.damper), "values whose fastest mode "
                f"({fast:.3g} rad/s) leaves the platform's resonances in the sea band "
                "resolvable in double precision (a stiffer or more damped damper is rigid: "
                "its limit is reached well before)")
    return lam


def frequency_grid(band, poles=(), nodes=(), level: int = 1):
    """Frequencies (n,) rad/s and their trapezoid weights (n,) over ``band`` = (lo, hi).

    The union of :data:`GRID_POINTS` ``* level`` equal intervals, the ``nodes`` inside the
    band (the data's frequencies, where the interpolated excitation has its kinks) and, for
    every pole ``-sigma + i omega_d`` (``omega_d >= 0``, ``sigma > 0``), the points
    ``omega_d + sigma sinh(u)`` equally spaced in ``u`` over the band, :data:`POLE_POINTS`
    ``* level`` per unit (:func:`pole_nodes`): a peak of half-width ``sigma`` is resolved
    whatever ``sigma``, a heavily damped or far pole adds only a few points. A fractional
    ``level`` (0.5, 0.25: the sea searches' coarse grids) scales both alike."""
    lo, hi = float(band[0]), float(band[1])
    nodes = np.asarray(nodes, float)
    w = merge_nodes(np.linspace(lo, hi, int(round(GRID_POINTS * level)) + 1),
                    nodes[(nodes > lo) & (nodes < hi)], pole_nodes(band, poles, level))
    return w, trapezoid_weights(w)


def pole_nodes(band, poles, level: int = 1) -> np.ndarray:
    """The points :func:`frequency_grid` places around ``poles`` (unsorted)."""
    lo, hi = float(band[0]), float(band[1])
    parts = [np.zeros(0)]
    for lam in np.asarray(poles, complex):
        sigma, wd = -lam.real, lam.imag
        if wd < 0 or not (sigma > 0 and math.isfinite(sigma) and math.isfinite(wd)):
            continue  # the conjugate, a rigid-body zero
        if sigma >= POLE_POINTS * (hi - lo) / GRID_POINTS:
            continue  # the equal grid is already as fine as this pole's finest spacing
        sigma = max(sigma, 1e-13 * hi)  # below it, more points would only resolve round-off
        a, b = math.asinh((lo - wd) / sigma), math.asinh((hi - wd) / sigma)
        m = int(math.ceil(POLE_POINTS * level * (b - a)))
        if m >= 2:
            parts.append(np.clip(wd + sigma * np.sinh(np.linspace(a, b, m + 1)), lo, hi))
    return np.concatenate(parts)


def merge_nodes(*parts) -> np.ndarray:
    """Sorted union of frequency arrays, points closer than 1e-13 relative merged."""
    w = np.unique(np.concatenate(parts))
    return w[np.concatenate([[True], np.diff(w) > 1e-13 * w[1:]])] if w.size else w


def trapezoid_weights(w) -> np.ndarray:
    """Trapezoid-rule weights of the sorted nodes ``w``."""
    dw = np.diff(w)
    quad = np.zeros(len(w))
    quad[:-1] += 0.5 * dw
    quad[1:] += 0.5 * dw
    return quad


def sea_band(tp: float, table) -> tuple[float, float]:
    """The components' band of a JONSWAP sea on the data (rad/s)."""
    return jonswap_band(tp, table.frequency_range)


class GridNotConverged(FloatdampInputError):
    """The response of a sea state does not converge on the finest frequency grid."""


def sea_response(config: str = "baseline", *, hs: float, tp: float,
                 gamma: float = JONSWAP_GAMMA, hydro=None, platform: Platform = OC4,
                 grid_tol: float = 1e-3, drag_tol: float = 1e-4, max_iter: int = 100,
                 level: int = 1, **options) -> dict:
    """Standard deviations of the platform in a JONSWAP sea (linearised model).

    Args:
        config: ``"baseline"``, ``"tmd"`` or ``"tid"``.
        hs, tp, gamma: the sea (m, s, -), checked as the FMUs check it.
        level: the first grid level (:func:`frequency_grid`), doubled until converged.
        options: :class:`SemisubModel` options (mass_ratio, k, c, b, kd, radiation, drag,
            mooring, ballast_compensation, omega); MoorDyn enters by its catenary stiffness.
    Returns:
        dict: ``std`` (``surge_m`` at the CG, ``heave_m``, ``pitch_deg``,
        ``nacelle_acceleration_m_s2``, ``stroke_2_m`` .. with dampers), ``band_rad_s``,
        ``grid_points``, ``grid_level``, ``drag_iterations`` (0 without drag),
        ``equivalent_damping`` (3, 3) about the CG (N s/m ...), ``element_coefficients``
        the linear coefficient of every drag element (``MorisonDrag.rest_elements`` rows,
        N s/m).
    Raises:
        GridNotConverged (a FloatdampInputError naming the sea state) when the grid of
        :data:`MAX_GRID_LEVEL` does not converge (an undamped resonance in the band).
    """
    table = as_table(hydro)
    lo, hi = table.frequency_range
    Sea(2, hs, tp, gamma, omega_range=(lo, hi), depth=platform.water_depth, g=platform.g)
    band = sea_band(tp, table)
    drag = bool(options.pop("drag", False))
    options.pop("linearized", None)
    last = None
    while True:
        res = _solve(config, hs, tp, gamma, table, platform, band, level, drag, drag_tol,
                     max_iter, options)
        std = res["std"]
        if last is not None and all(abs(std[k] - last[k]) <= grid_tol * abs(std[k])
                                    for k in std):
            return res
        if not all(math.isfinite(v) for v in std.values()) or 2 * level > MAX_GRID_LEVEL:
            raise GridNotConverged(
                "sea state", f"Hs {hs:g} m, Tp {tp:g} s, gamma {gamma:g}",
                f"a sea whose response converges on {res['grid_points']} frequencies (a "
                "resonance in its band without damping: add damping or move Tp)")
        last = std
        level *= 2


def _solve(config, hs, tp, gamma, table, platform, band, level, drag, drag_tol, max_iter,
           options):
    """The response on the grid of ``level`` (with drag: on the grid of the model without
    drag to a fixed point, then on the grid of both models' poles to a fixed point)."""
    model = SemisubModel(config, linearized=True, hydro=table, platform=platform, **options)
    check_kd(model)  # the decay's bound: a stiffer series spring is lost to round-off
    poles = model_poles(model, band)
    w, quad = frequency_grid(band, poles, table.omega, level)
    B_eq = np.zeros((3, 3))
    F_drag = np.zeros((len(w), 3), complex)
    iterations = 0
    c = np.zeros(0)
    if drag:
        sigma = None
        for grid_pass in range(2):
            el = DragElements(w, platform)
            X = table.excitation(w, platform)
            weight = (jonswap(w, hs, tp, gamma) * quad)[:, None]
            if sigma is None:  # the water's own velocity: the body at rest
                sigma = np.sqrt((np.abs(el.u_wave) ** 2 * weight).sum(axis=0))
            for it in range(1, max_iter + 1):
                iterations += 1
                B_eq, F_drag = el.linear(SQRT_8_PI * sigma * el.k)
                model = SemisubModel(config, linearized=True, hydro=table, platform=platform,
                                     extra_damping=B_eq, **options)
                q = receptance(model, w, X + F_drag)
                rel = el.u_wave - (1j * w[:, None] * q[:, :3]) @ el.g.T
                new = np.sqrt((np.abs(rel) ** 2 * weight).sum(axis=0))
                # a calm sea (hs = 0): no flow, no drag, converged at once
                scale = np.maximum(new, 1e-12 * new.max()) if new.max() > 0 else 1.0
                change = np.max(np.abs(new - sigma) / scale)
                sigma = new
                if change < drag_tol:
                    break
            else:
                raise FloatdampInputError(
                    "sea state", f"Hs {hs:g} m, Tp {tp:g} s, gamma {gamma:g}",
                    f"a sea whose equivalent drag linearisation converges within {max_iter} "
                    f"iterations (relative change {change:.2g} > {drag_tol:g})")
            if grid_pass == 0:
                w, quad = frequency_grid(band, np.concatenate([poles, model_poles(model)]),
                                         table.omega, level)
        c = SQRT_8_PI * sigma * el.k
        B_eq, F_drag = el.linear(c)
        model = SemisubModel(config, linearized=True, hydro=table, platform=platform,
                             extra_damping=B_eq, **options)
    X = table.excitation(w, platform)
    S = jonswap(w, hs, tp, gamma)
    names, power = response_power(model, w, X + F_drag)
    var = power.T @ (S * quad)
    return {"config": config, "hs_m": hs, "tp_s": tp, "gamma": gamma,
            "std": {nm: float(math.sqrt(v)) for nm, v in zip(names, var)},
            "band_rad_s": [float(band[0]), float(band[1])], "grid_points": int(len(w)),
            "grid_level": int(level), "drag_iterations": int(iterations),
            "equivalent_damping": B_eq.tolist(),
            "element_coefficients": c.tolist()}


def sea_record(config: str = "baseline", *, hs: float, tp: float, seed: int, times,
               gamma: float = JONSWAP_GAMMA, hydro=None, platform: Platform = OC4,
               **options) -> np.ndarray:
    """(len(times), 3) surge (m), heave (m) and pitch (rad) of the CG: the steady-state
    response of the linearised model to the realised JONSWAP sea of ``seed`` (the record the
    FMUs draw, :class:`~floatdamp.hydrodynamics.waves.Sea`), the drag linearised for the
    sea's spectrum as in :func:`sea_response`. No start transient by construction: the
    reference of a time-domain record in the same sea. ``options`` as for
    :func:`sea_response`."""
    table = as_table(hydro)
    options = dict(options)
    drag = bool(options.pop("drag", False))
    options.pop("linearized", None)
    sea = Sea(2, hs, tp, gamma, seed, omega_range=table.frequency_range,
              depth=platform.water_depth, g=platform.g)
    w = sea.omega
    load = table.excitation(w, platform)
    extra = None
    if drag:
        res = sea_response(config, hs=hs, tp=tp, gamma=gamma, hydro=table, platform=platform,
                           drag=True, **options)
        extra, f_drag = DragElements(w, platform).linear(np.asarray(res["element_coefficients"]))
        load = load + f_drag
    model = SemisubModel(config, linearized=True, hydro=table, platform=platform,
                         extra_damping=extra, **options)
    q = receptance(model, w, load)[:, :3] * (sea.amplitude * np.exp(1j * sea.phase))[:, None]
    t = np.atleast_1d(np.asarray(times, float))
    return (np.exp(1j * np.outer(t, w)) @ q).real


#: Columns of :func:`response_amplitude_operators` per point: (name, unit, row of q).
RAO_POINTS = ("cg", "swl")


def response_amplitude_operators(config: str, res: dict, *, hydro=None,
                                 platform: Platform = OC4, **options) -> dict:
    """Response amplitude operators of the model of a :func:`sea_response` result ``res``
    (with drag: at its equivalent linearisation, damping and drag excitation), per metre of
    wave amplitude over the data's frequencies (the level-1 :func:`frequency_grid` of the
    model's poles): ``{column: array}`` with the frequency (rad/s) and the period (s), then
    for the CG (``cg``) and the still-water reference point (``swl``) the surge, heave (m/m)
    and pitch (deg/m) magnitudes and phases (deg, lead over the elevation ``cos(omega t)``
    at x = 0)."""
    table = as_table(hydro)
    drag = bool(options.pop("drag", False))
    options.pop("linearized", None)
    B_eq = np.array(res["equivalent_damping"]) if drag else None
    model = SemisubModel(config, linearized=True, hydro=table, platform=platform,
                         extra_damping=B_eq, **options)
    band = table.frequency_range
    w, _ = frequency_grid(band, model_poles(model, band), table.omega, 1)
    load = table.excitation(w, platform)
    c = np.asarray(res["element_coefficients"], float)
    if drag and c.size:
        load = load + DragElements(w, platform).linear(c)[1]
    q = receptance(model, w, load)[:, :3]
    out = {"omega_rad_s": w, "period_s": 2.0 * math.pi / w}
    for point in RAO_POINTS:
        surge = q[:, 0] - (platform.zG * q[:, 2] if point == "swl" else 0.0)
        for name, unit, z in (("surge", "m_per_m", surge), ("heave", "m_per_m", q[:, 1]),
                              ("pitch", "deg_per_m", q[:, 2] * (180.0 / math.pi))):
            out[f"{name}_{point}_{unit}"] = np.abs(z)
            out[f"{name}_{point}_phase_deg"] = np.degrees(np.angle(z))
    return out
