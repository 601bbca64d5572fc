"""Closed-form free-decay RMS of the linear model: no time stepping.

With the exact zero-order-hold discretisation ``x[k+1] = Phi x[k]`` and samples
``y_k = c^T x[k]`` for ``k = 1..N`` (:func:`linear_decay`), the objective is
``sqrt(S / N)`` with ``S = sum_k y_k^2``. Two evaluations of ``S``:

* modal: with ``A = V diag(lam) V^-1``, ``y_k = sum_j a_j exp(lam_j k dt)`` and ``S`` is a
  double geometric series (three small dense operations);
* doubling, when the eigenvectors are too ill-conditioned to trust (near-defective modes,
  e.g. a free damper mass): ``S = x0^T G_N x0``, ``G_N = sum_k Phi^kT c c^T Phi^k``, built
  from ``G_2m = G_m + Phi^mT G_m Phi^m`` in log2(N) steps. Unlike a Stein equation it needs
  no ``(I - Phi (x) Phi)`` inverse, so eigenvalues on the unit circle (a free coordinate) are
  harmless.

The model is kept as the descriptor pencil ``E x' = F x``, ``E = diag(I, M, I)``,
``F = [[0, I, 0], [-K, -C, -P^T Cr], [0, Br P, Ar]]`` (state ``(q, q', xr)``, ``xr`` the
radiation memory of :mod:`floatdamp.dynamics.model`), never as ``M^-1 K``:

Stiff limits (``c -> inf`` locks a damper mass to its column, ``b -> 0`` leaves the TID's
intermediate point massless, ``k, kd -> inf`` make rigid links; all accepted by the model)
have modes whose rate is many decades above the platform's. ``eig(M^-1 [K C])`` then loses
the slow eigenvalues to round-off of the fast ones (relative error eps |lam_fast| /
|Re lam_slow|: a TID with ``b = 1e-12 kg`` gave a heave RMS of 2.7e99 m). When a mode has
``|lam| dt > FAST_RATE`` (1e5 rad/s) those fast modes are split off exactly: the pencil is
equilibrated (rows and columns scaled by powers of two), an ordered QZ decomposition puts
them last, a generalised Sylvester equation (LAPACK tgsyl) decouples the two blocks, and
only the slow block is summed, from the initial state projected along the fast modes. A
decaying fast mode has decayed by ``exp(-1000)`` at the first sample; an oscillating one is
excited from a state at rest only to order ``(lam_slow / lam_fast)^2 < 1e-11``. Below that
rate the modal sum's error estimate hands moderately stiff cases to doubling, whose matrix
exponential resolves them (checked against 30-digit references). So the result is exact to
round-off over the whole accepted range of the damper values and tends to the singular
limits themselves (``b = 0`` and ``c = inf`` are not accepted, but ``b = 5e-324 kg`` and
``c = 1e308 N s/m`` are, and give their limits).

A state that nothing depends on for any damper values (zero column of ``F``) and that is not
the output cannot change the output: it is dropped once (without mooring: the surge
position). With ``k = c = 0`` a free damper mass's coordinates also drift without feedback
(a double zero eigenvalue); doubling sums that exactly.

Columns 2 and 4 sit at the same x, so the antisymmetric motion of their dampers is decoupled
from the platform and never excited by a free decay: the sum is taken on the symmetric
subspace (``L2 = L4`` for every node), which is invariant, so nothing is lost.
"""
from __future__ import annotations

import numpy as np
from scipy.linalg import expm, ordqz
from scipy.linalg.lapack import dtgsyl as tgsyl

from ..errors import FloatdampInputError
from .model import SemisubModel, active_state
from .protocol import DT, DURATION, Trajectory, decay_initial_offsets

#: A mode with ``|lam| dt`` above this (1e5 rad/s with the protocol's 0.01 s) is a stiff
#: link: a stiff spring, a massless node, a locking dashpot. From a state at rest it is
#: excited to order ``(lam_slow / lam)^2 < 1e-11``.
FAST_RATE = 1e3
#: A series spring (the TID's kd: mass to a massless node) stiffer than KD_RIGID times the
#: damper mass (s^-2; a link frequency above 1000 rad/s, 3000 times the platform's) is a
#: rigid link: the RMS is then within 1e-7 of its kd -> inf limit (a TMD with the inerter b in parallel). Stiffer values are
#: refused: the linear matrices hold ``k + kd`` in one coefficient, so k would be lost to
#: round-off (relative error eps kd / (m_d omega^2), 1e-7 at kd = 1e14 N/m).
KD_RIGID = 1e6
#: Largest estimated relative error of the modal sum (else doubling is used). The estimate
#: is conservative: 3.9e-7 where the error against a 30-digit reference was 3e-9.
MODAL_ERROR = 1e-8
#: Largest modal coefficient, relative to the initial state, trusted by the modal sum.
MODAL_TRUST = 1e6


def series_springs(model: SemisubModel) -> tuple[str, ...]:
    """The springs of ``model``'s network that join the damper mass to a massless node
    (the TID's kd): the ones :data:`KD_RIGID` bounds."""
    net = model.network
    if net is None:
        return ()
    return tuple(dict.fromkeys(
        e.parameter for e in net.elements if e.kind == "spring"
        and {e.a, e.b} & {"mass"} and {e.a, e.b} & set(net.massless_nodes)))


def kd_max(model: SemisubModel) -> float:
    """Largest accepted series spring (N/m) of ``model``, see :data:`KD_RIGID`."""
    if not series_springs(model) or model.mass_ratio == 0:
        return np.inf
    return KD_RIGID * model.p[model.eom.PARAMETERS.index("m_damper")]


def check_kd(model: SemisubModel, params: dict | None = None) -> None:
    """Refuse a series spring (``params``' or the model's) above :func:`kd_max`."""
    for name in series_springs(model):
        kd = (params or {}).get(name, model.damper.get(name))
        if kd is not None and kd > kd_max(model):
            m_d = model.p[model.eom.PARAMETERS.index("m_damper")]
            raise FloatdampInputError(
                f"{name} ({model.config})", kd, f"[0, {kd_max(model):.3g}] N/m with a damper "
                f"mass of {m_d:.4g} kg: a stiffer series spring is a rigid link (its limit is "
                "reached to 1e-7 there) that the linear model cannot resolve")


def linear_decay(model: SemisubModel, test: str, duration: float = DURATION,
                 dt: float = DT) -> Trajectory:
    """The sequence whose sum of squares the closed form is: the linear model's protocol
    decay by its exact zero-order-hold step ``x[k+1] = Phi x[k]``, the full states
    ``(q, q', xr)`` at ``t_k = k dt``, ``k = 1..N`` (for the period, the damping and the
    time series of the ``exact`` backend; a linear model only)."""
    if model.needs_nonlinear:
        raise FloatdampInputError("backend", "exact", "a linear model (no drag, mooring "
                                  "'none' or 'linear') for the closed-form decay")
    n_steps = int(round(duration / dt))
    phi, _ = model.linear().discretize(dt)
    x = active_state(model, model.initial_state(**decay_initial_offsets(test)))
    xa = np.empty((n_steps, x.size))
    for k in range(n_steps):
        x = phi @ x
        xa[k] = x
    a, n, na = model.active, model.n, len(model.active)
    y = np.zeros((n_steps, model.n_state))
    y[:, a] = xa[:, :na]
    y[:, n + a] = xa[:, na:2 * na]
    y[:, 2 * n:] = xa[:, 2 * na:]
    return Trajectory(dt * np.arange(1, n_steps + 1), y, tuple(model.coordinate_names))


class FreeDecayRMS:
    """The protocol's RMS as a fast function of the damper parameters.

    Args:
        config, test: ``"tmd"``/``"tid"`` (or ``"baseline"``), ``"heave"``/``"pitch"``.
        mass_ratio, omega, hydro: fixed model settings.
        duration, dt: protocol (s).
        options: further :class:`~floatdamp.dynamics.model.SemisubModel` arguments
            (``mooring``, ``radiation``, ``ballast_compensation``, ``platform``, ...). Models
            with nonlinear loads (drag, MoorDyn) have no closed form and are refused.

    Calling with a dict of damper values returns the RMS in SI units (m or rad). The
    hydrodynamics and the fixed parameters are prepared once; each call evaluates the
    generated linear matrices and the sum only.
    """

    def __init__(self, config: str, test: str, *, mass_ratio: float | None = None,
                 omega: float, hydro=None, duration: float = DURATION, dt: float = DT,
                 **options):
        self.config, self.test = config, test
        self.template = t = SemisubModel(config, mass_ratio=mass_ratio, omega=omega,
                                         hydro=hydro, **options)
        if t.needs_nonlinear:
            raise FloatdampInputError("backend", "exact", "a linear model (no drag, mooring "
                                      "'none' or 'linear') for the closed-form RMS")
        self._options = options
        self.n_steps = int(round(duration / dt))
        self.dt = dt
        self._R = _symmetric_basis(t)
        na = len(t.active)
        xa = active_state(t, t.initial_state(**decay_initial_offsets(test)))
        Rt = self._R.T  # orthonormal: R^T projects onto the symmetric subspace
        self.x0 = np.concatenate([Rt @ xa[:na], Rt @ xa[na:2 * na], xa[2 * na:]])
        self._out = 1 if test == "heave" else 2
        self._p = list(t.p)
        self._index = {name: t.eom.PARAMETERS.index(name) for name in t.damper}
        self._index_m = t.eom.PARAMETERS.index("m_damper")
        self._active = np.ix_(t.active, t.active)
        self._hyd = (t.A_hyd, t.B_hyd, t.K_hyd + t.K_moor_lin)
        # states nothing depends on for any damper values (without mooring: the surge
        # position): found once with generic values, dropped from every evaluation
        E, F = descriptor_pencil(*self.matrices({n: 1.0 + 0.1 * i for i, n in
                                                 enumerate(t.damper)}), t.memory)
        self._keep = _structural_keep(E, F, self._out)
        self._o = self._keep.index(self._out)
        self._x0 = self.x0[self._keep]
        self._c = np.zeros(len(self._keep))
        self._c[self._o] = 1.0
        self.evaluations = 0

    def model(self, params: dict) -> SemisubModel:
        """The full model at ``params`` (for simulations of an optimum)."""
        t = self.template
        kw = dict(t.damper)
        kw.update(params)
        return SemisubModel(t.config, mass_ratio=t.mass_ratio if t.config != "baseline"
                            else None, omega=t.omega, hydro=t.hydro, params=kw, **self._options)

    def matrices(self, params: dict | None = None):
        """``(M, C, K)`` over the symmetric active coordinates at ``params``."""
        p = self._p.copy()
        for name, value in (params or {}).items():
            p[self._index[name]] = float(value)
        M0, C0, K0 = self.template.eom.linear_matrices(p)  # fresh arrays
        Ah, Bh, Kh = self._hyd
        M0[:3, :3] += Ah
        C0[:3, :3] += Bh
        K0[:3, :3] += Kh
        R = self._R
        return tuple(R.T @ X[self._active] @ R for X in (M0, C0, K0))

    def pencil(self, params: dict | None = None):
        """``(E, F)`` of ``E x' = F x`` over the symmetric active states at ``params``."""
        return descriptor_pencil(*self.matrices(params), self.template.memory)

    def kd_max(self) -> float:
        """Largest accepted series spring (N/m), see :data:`KD_RIGID`."""
        return kd_max(self.template)

    def __call__(self, params: dict | None = None) -> float:
        self.evaluations += 1
        check_kd(self.template, params)
        M, C, K = self.matrices(params)
        ix = np.ix_(self._keep, self._keep)

        def pencil():
            E, F = descriptor_pencil(M, C, K, self.template.memory)
            return E[ix], F[ix]

        A = _state_matrix_of(M, C, K, self.template.memory)
        total = _sum(None if A is None else A[ix], pencil, self._x0, self._c, self.n_steps,
                     self.dt)
        return float(np.sqrt(max(total, 0.0) / self.n_steps))


def _state_matrix_of(M, C, K, memory):
    """``A`` of ``x' = A x`` for the state ``(q, q', xr)``, one solve with M; None when M
    is singular or the result overflows (a massless node)."""
    n = M.shape[0]
    r = 0 if memory is None else memory[0].shape[0]
    rhs = [K, C]
    if r:
        Ar, Br, Cr = memory
        PtC = np.zeros((n, r))
        PtC[:Cr.shape[0]] = Cr
        rhs.append(PtC)
    try:
        with np.errstate(all="ignore"):
            X = np.linalg.solve(M, np.hstack(rhs))
    except np.linalg.LinAlgError:
        return None
    A = np.zeros((2 * n + r, 2 * n + r))
    A[:n, n:2 * n] = np.eye(n)
    A[n:2 * n] = -X  # columns (q, q', xr)
    if r:
        A[2 * n:, n:n + Br.shape[1]] = Br
        A[2 * n:, 2 * n:] = Ar
    return A


def _structural_keep(E, F, out) -> list[int]:
    """States to keep: drop, repeatedly, each state other than ``out`` with a zero column
    of F whose derivative appears in its own equation only (E column = E_jj e_j)."""
    keep = list(range(F.shape[0]))
    while True:
        Fk, Ek = F[np.ix_(keep, keep)], E[np.ix_(keep, keep)]
        drop = [j for jj, j in enumerate(keep) if j != out and not np.any(Fk[:, jj])
                and np.count_nonzero(Ek[:, jj]) == 1 and Ek[jj, jj] != 0]
        if not drop:
            return keep
        keep.remove(drop[0])


def descriptor_pencil(M, C, K, memory=None):
    """``(E, F)`` of ``M q'' + C q' + K q + P^T Cr xr = 0``, ``xr' = Ar xr + Br P q'``
    (``P`` the first ``p`` coordinates) in the state ``(q, q', xr)``."""
    n = M.shape[0]
    r = 0 if memory is None else memory[0].shape[0]
    E = np.zeros((2 * n + r, 2 * n + r))
    F = np.zeros_like(E)
    E[:n, :n] = np.eye(n)
    E[n:2 * n, n:2 * n] = M
    F[:n, n:2 * n] = np.eye(n)
    F[n:2 * n, :n] = -K
    F[n:2 * n, n:2 * n] = -C
    if r:
        Ar, Br, Cr = memory
        p = Cr.shape[0]
        E[2 * n:, 2 * n:] = np.eye(r)
        F[n:n + p, 2 * n:] = -Cr
        F[2 * n:, n:n + p] = Br
        F[2 * n:, 2 * n:] = Ar
    return E, F


def rms_from_linear(lin, x0, out_index: int, n_steps: int, dt: float) -> float:
    """RMS of state ``out_index`` over samples 1..N of a free decay from ``x0`` of a
    :class:`~floatdamp.mechanics.linear.LinearSystem` (state ``(q, q', xr)``)."""
    E, F = descriptor_pencil(lin.M, lin.C, lin.K, lin.memory)
    total = sum_of_squares(E, F, np.asarray(x0, float), out_index, n_steps, dt)
    return float(np.sqrt(max(total, 0.0) / n_steps))


def sum_of_squares(E, F, x0, out: int, n_steps: int, dt: float) -> float:
    """``sum_{k=1}^{N} x_out(k dt)^2`` for ``E x' = F x``, ``x(0) = x0`` (see the module
    docstring). E must be invertible except for massless coordinates (zero rows of the
    velocity block), which are handled as infinitely fast modes."""
    E, F, x0, out = _eliminate_inert(np.array(E, float), np.array(F, float),
                                     np.array(x0, float), out)
    c = np.zeros(len(x0))
    c[out] = 1.0
    with np.errstate(all="ignore"):
        try:
            A = np.linalg.solve(E, F)
        except np.linalg.LinAlgError:
            A = None
    return _sum(A, lambda: (E, F), x0, c, n_steps, dt)


def _sum(A, pencil, x0, c, n_steps, dt):
    """The sum for ``x' = A x`` (A None or with fast modes: from ``pencil() = (E, F)``)."""
    eig = None
    if A is not None and np.isfinite(A).all():
        try:
            lam, V = np.linalg.eig(A)
        except np.linalg.LinAlgError:
            lam = None
        if lam is not None and np.isfinite(lam).all() and \
                np.abs(lam).max() * dt <= FAST_RATE:
            eig = (lam, V)
    if eig is None:  # stiff: sum the slow block only
        E, F = pencil()
        A, x0, c = _slow_block(E, F, x0, c, dt)
        eig = np.linalg.eig(A)
    total = _modal_sum(A, eig, x0, c, n_steps, dt)
    if total is None:
        total = _doubling_sum(A, x0, c, n_steps, dt)
    return total


def _eliminate_inert(E, F, x0, out):
    """Drop states with a zero column of F (nothing depends on them) other than the output,
    by the Schur complement on E, until none is left."""
    while True:
        inert = ~np.any(F != 0.0, axis=0) & (np.diag(E) != 0.0)
        inert[out] = False
        if not inert.any():
            return E, F, x0, out
        j = int(np.argmax(inert))
        keep = [i for i in range(F.shape[0]) if i != j]
        # row j gives x_j' in terms of the others; substitute it into the other rows
        ej = E[keep, j][:, None] / E[j, j]
        E = E[np.ix_(keep, keep)] - ej * E[j, keep][None, :]
        F = F[np.ix_(keep, keep)] - ej * F[j, keep][None, :]
        x0 = x0[keep]
        out -= out > j


def _is_fast(alpha, beta, dt):
    """Generalised eigenvalues ``alpha / beta`` of stiff links (module docstring)."""
    alpha, beta = np.asarray(alpha), np.abs(np.asarray(beta, float))
    with np.errstate(all="ignore"):
        return np.abs(alpha) * dt > FAST_RATE * beta


def _pow2(x):
    """Nearest power of two to 1/x (exact scaling), 1 for zeros."""
    with np.errstate(divide="ignore"):
        e = np.where(x > 0, -np.round(np.log2(np.where(x > 0, x, 1.0))), 0.0)
    return np.exp2(e)


def _slow_block(E, F, x0, c, dt):
    """``(A_s, x0_s, c_s)``: the slow subsystem after the fast modes are split off."""
    # equilibrate rows and columns so that every row and column of [E F] peaks near 1
    dr = np.ones(len(x0))
    dc = np.ones(len(x0))
    for _ in range(2):
        Es, Fs = dr[:, None] * E * dc, dr[:, None] * F * dc
        dr = dr * _pow2(np.maximum(np.abs(Es).max(1), np.abs(Fs).max(1)))
        Es, Fs = dr[:, None] * E * dc, dr[:, None] * F * dc
        dc = dc * _pow2(np.maximum(np.abs(Es).max(0), np.abs(Fs).max(0)))
    Es, Fs = dr[:, None] * E * dc, dr[:, None] * F * dc
    T, S, alpha, beta, Q, Z = ordqz(Fs, Es, output="real",
                                    sort=lambda a, b: ~_is_fast(a, b, dt))
    n1 = int(np.sum(~_is_fast(alpha, beta, dt)))
    n2 = len(x0) - n1
    w0 = Z.T @ (x0 / dc)  # x = diag(dc) Z w
    cz = (c * dc) @ Z
    if n2 == 0:
        return np.linalg.solve(S, T), w0, cz
    S11, S22 = S[:n1, :n1], S[n1:, n1:]
    T11, T22 = T[:n1, :n1], T[n1:, n1:]
    # [I L; 0 I] (s S - T) [I R; 0 I] is block diagonal when
    #   T11 R + L T22 = -T12,  S11 R + L S22 = -S12,
    # a generalised Sylvester equation in Schur form (LAPACK tgsyl, with its L = -L)
    Rm, _, scale, _, info = tgsyl(T11, T22, -T[:n1, n1:], S11, S22, -S[:n1, n1:])
    if info != 0 or not scale > 0:  # the two spectra touch: cannot happen by construction
        raise np.linalg.LinAlgError(f"fast/slow decoupling failed (tgsyl info {info})")
    Rm = Rm / scale
    # w = [I R; 0 I] u: the slow part u1 starts at w1 - R w2 and is seen through Z[:, :n1]
    return np.linalg.solve(S11, T11), w0[:n1] - Rm @ w0[n1:], cz[:n1]


def _modal_sum(A, eig, x0, c, n_steps, dt):
    """Sum of squares by modal geometric series; None when it cannot be trusted (then
    doubling is used).

    ``eig = (lam, V)`` of A. With ``A = V diag(lam) V^-1`` the output is
    ``y_k = sum_j a_j exp(lam_j k dt)`` and ``sum_k y_k^2 = sum_jl a_j a_l g(L_jl)``,
    ``L_jl = (lam_j + lam_l) dt``, ``g(L) = sum_{k=1}^N e^{kL} = e^L (e^{NL} - 1) / (e^L - 1)``.

    Trust: modal coefficients far above the initial state mean cancellation (near-defective
    modes); and an eigenvalue carries an error of about ``eps ||A||``, which changes a mode's
    share ``|a_j|^2 / |Re lam_j|`` of the sum by ``eps ||A|| / |Re lam_j|``. The
    share-weighted estimate must stay below MODAL_ERROR (a lightly damped 500 rad/s inerter
    mode gave 3e-9 by modes, 1e-12 by doubling, against a 30-digit reference).
    """
    lam, V = eig
    try:
        coef = np.linalg.solve(V, x0)
    except np.linalg.LinAlgError:
        return None
    scale = np.abs(x0).max()
    if not np.isfinite(coef).all() or np.abs(coef).max() > MODAL_TRUST * scale:
        return None
    a = (c @ V) * coef
    rate = np.abs(lam.real)
    if not rate.min() > 0:  # an undamped mode: its sum grows with N, no trust in round-off
        return None
    share = np.abs(a) ** 2 / rate
    total_share = share.sum()
    if total_share > 0:
        est = np.finfo(float).eps * np.abs(A).sum(0).max() * (share / rate).sum() / total_share
        if not est < MODAL_ERROR:
            return None
    L = (lam[:, None] + lam[None, :]) * dt
    return _geometric(a, L, n_steps)


def _geometric(a, L, n_steps):
    small = np.abs(L) < 1e-9
    with np.errstate(all="ignore"):
        return _geometric_sum(a, L, small, n_steps)


def _geometric_sum(a, L, small, n_steps):
    Ls = np.where(small, 1.0, L)
    g = np.exp(Ls) * np.expm1(n_steps * Ls) / np.expm1(Ls)
    g = np.where(small, n_steps * (1 + 0.5 * (n_steps + 1) * L), g)
    total = complex(a @ g @ a).real
    return total if np.isfinite(total) else None


def _doubling_sum(A, x0, c, n_steps, dt):
    """``sum_{k=1}^N (c^T Phi^k x0)^2`` by doubling (module docstring)."""
    Phi = expm(A * dt)
    P = Phi  # Phi^m
    h = Phi.T @ c
    H = np.outer(h, h)  # sum_{k=1}^{m} Phi^kT c c^T Phi^k, m = 1
    z = np.array(x0, float)  # Phi^s x0, s the samples summed so far
    total, N = 0.0, int(n_steps)
    while N:
        if N & 1:
            total += float(z @ H @ z)
            z = P @ z
        N >>= 1
        if N:
            H = H + P.T @ H @ P
            P = P @ P
            # decayed modes underflow towards subnormal numbers, which make every later
            # product a hundred times slower: below 1e-200 of the largest entry is zero
            P[np.abs(P) < 1e-200 * np.abs(P).max()] = 0.0
    return total


def _symmetric_basis(model) -> np.ndarray:
    """Orthonormal columns spanning the symmetric subspace (L2 = L4 per node) of the active
    coordinates; the identity when the dampers are inactive or columns 2 and 4 differ in x."""
    a = model.active
    cols = model.platform.columns
    if len(a) == 3 or len(cols) != 3 or cols[0].x_top != cols[2].x_top or \
            cols[0].z_top != cols[2].z_top:
        return np.eye(len(a))
    n_nodes = (len(a) - 3) // 3
    R = np.zeros((len(a), 3 + 2 * n_nodes))
    R[:3, :3] = np.eye(3)
    for j in range(n_nodes):
        i2, i3, i4 = 3 + 3 * j, 4 + 3 * j, 5 + 3 * j
        # L2 = L4 = s / sqrt(2): orthonormal, so R^T X R neither doubles (nor overflows) a
        # damper value
        R[i2, 3 + 2 * j] = R[i4, 3 + 2 * j] = np.sqrt(0.5)
        R[i3, 4 + 2 * j] = 1.0
    return R
