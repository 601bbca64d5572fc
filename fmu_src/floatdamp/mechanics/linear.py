"""Linear second-order systems ``M q'' + C q' + K q = F u`` as first-class objects.

State ``x = (q, q')`` (2n,), input ``u`` (m,). Discretisation is exact for inputs held
constant over a step (zero-order hold): ``x[k+1] = Ad x[k] + Bd u[k]``.

An optional linear memory (e.g. Cummins' radiation convolution realised as a state-space
system) acts on the first ``p`` coordinates: ``M q'' + C q' + K q + P^T Cm xm = F u`` with
``xm' = Am xm + Bm P q'``, and the state grows to ``x = (q, q', xm)``.
"""
from __future__ import annotations

import warnings
from dataclasses import dataclass, field

import numpy as np
from scipy.linalg import LinAlgWarning, expm, solve


@dataclass
class LinearSystem:
    """``M q'' + C q' + K q = F u``.

    Attributes:
        M, C, K: (n, n) mass, damping and stiffness.
        F: (n, m) input matrix (generalised force per unit input).
        names: n coordinate names.
        memory: None, or ``(Am (r, r), Bm (r, p), Cm (p, r))`` of a memory on the first p
            coordinates (see the module docstring).
    """

    M: np.ndarray
    C: np.ndarray
    K: np.ndarray
    F: np.ndarray
    names: tuple = ()
    memory: tuple | None = None
    _disc: dict = field(default_factory=dict, repr=False)

    @property
    def n(self) -> int:
        return self.M.shape[0]

    @property
    def n_memory(self) -> int:
        return 0 if self.memory is None else self.memory[0].shape[0]

    def state_space(self):
        """Continuous ``(A, B)`` with ``x' = A x + B u``; A (2n+r, 2n+r), B (2n+r, m)."""
        n, r, m = self.n, self.n_memory, self.F.shape[1]
        rhs = [self.K, self.C, self.F]
        if r:
            Am, Bm, Cm = self.memory
            PtC = np.zeros((n, r))
            PtC[:Cm.shape[0]] = Cm
            rhs.append(PtC)
        with warnings.catch_warnings():
            # A near-massless node (an inerter b -> 0) makes M ill-conditioned by its scale
            # separation alone; M is symmetric positive definite and the solve stays
            # accurate. The fast modes this creates are split off by the callers that need
            # them (floatdamp.dynamics.exact), so the warning would only be noise.
            warnings.simplefilter("ignore", LinAlgWarning)
            X = solve(self.M, np.hstack(rhs))
        A = np.zeros((2 * n + r, 2 * n + r))
        A[:n, n:2 * n] = np.eye(n)
        A[n:2 * n, :n] = -X[:, :n]
        A[n:2 * n, n:2 * n] = -X[:, n:2 * n]
        if r:
            A[n:2 * n, 2 * n:] = -X[:, 2 * n + m:]
            A[2 * n:, n:n + Cm.shape[0]] = Bm
            A[2 * n:, 2 * n:] = Am
        B = np.zeros((2 * n + r, m))
        B[n:2 * n] = X[:, 2 * n:2 * n + m]
        return A, B

    def frequency_response(self, omega) -> np.ndarray:
        """Steady-state complex response ``x = (i omega I - A)^-1 B u`` of the state to
        ``u exp(i omega t)``: (len(omega), 2n+r, m) for ``omega`` (rad/s)."""
        A, B = self.state_space()
        eye = np.eye(A.shape[0])
        w = np.atleast_1d(np.asarray(omega, float))
        return np.array([np.linalg.solve(1j * wi * eye - A, B) for wi in w])

    def memory_transfer(self, omega) -> np.ndarray:
        """``Cm (i omega I - Am)^-1 Bm``: (len(omega), p, p), the memory's frequency-domain
        kernel; the memory force on the first p coordinates is ``i omega`` times it times
        their amplitudes. Cached per memory and frequency grid (it depends on neither)."""
        w = np.atleast_1d(np.asarray(omega, float))
        Am, Bm, Cm = self.memory
        key = (hash(Am.tobytes()), hash(Bm.tobytes()), hash(Cm.tobytes()), hash(w.tobytes()))
        hit = _MEMORY_TRANSFER.get(key)
        if hit is None:
            r = Am.shape[0]
            X = np.linalg.solve(1j * w[:, None, None] * np.eye(r) - Am, Bm.astype(complex))
            hit = Cm @ X
            hit.setflags(write=False)
            if len(_MEMORY_TRANSFER) >= 16:
                _MEMORY_TRANSFER.pop(next(iter(_MEMORY_TRANSFER)))
            _MEMORY_TRANSFER[key] = hit
        return hit

    def receptance(self, omega, load) -> np.ndarray:
        """Steady-state coordinate amplitudes ``q`` (len(omega), n) for the input amplitudes
        ``load`` (len(omega), m) at ``omega`` (rad/s): ``Z(omega) q = F load`` with the
        dynamic stiffness ``Z = K - omega^2 M + i omega (C + P^T H(omega) P)`` (H the
        memory kernel). The same response as :meth:`frequency_response` without the
        eigen-decomposition: coordinates beyond the first three that couple only in blocks
        of one or two among themselves (damper coordinates) are eliminated per block in
        closed form, leaving a 3 x 3 system per frequency (Schur complement, Cramer's rule).
        Other structures take a batched dense solve."""
        w = np.atleast_1d(np.asarray(omega, float))
        u = np.asarray(load, complex).reshape(len(w), -1)
        n = self.n
        # frequency on the last axis: the per-frequency algebra is elementwise there
        Z = self.K[..., None] - self.M[..., None] * w ** 2 + 1j * self.C[..., None] * w
        if self.memory is not None:
            p = self.memory[2].shape[0]
            Z[:p, :p] += 1j * w * np.moveaxis(self.memory_transfer(w), 0, -1)
        f = self.F @ u.T  # (n, len)

        def dense():
            return np.linalg.solve(np.moveaxis(Z, -1, 0), f.T[..., None])[..., 0]
        if n == 3:
            inv3 = _inverse_small(Z)
            return dense() if inv3 is None else (inv3 * f[None]).sum(axis=1).T
        idx = _damper_blocks(self.M, self.C, self.K) if n > 3 else None
        if idx is None:
            return dense()
        # eliminate the damper blocks b (all at once): Zbb q_b = f_b - Zbp q_p
        ix = idx.T  # (k, nb)
        inv = _inverse_small(Z[ix[:, None], ix[None, :]])  # (k, k, nb, len)
        if inv is None:
            return dense()
        Zpd = Z[:3][:, ix]  # (3, k, nb, len)
        Zdp = np.moveaxis(Z[ix][:, :, :3], 2, 1)  # (k, 3, nb, len)
        fd = f[ix]  # (k, nb, len)
        T = (Zpd[:, :, None] * inv[None]).sum(axis=1)  # Zpd Zdd^-1: (3, k, nb, len)
        S = Z[:3, :3] - (T[:, :, None] * Zdp[None]).sum(axis=(1, 3))
        g = f[:3] - (T * fd[None]).sum(axis=(1, 2))
        inv3 = _inverse_small(S)
        if inv3 is None:
            return dense()
        q = np.empty((n, len(w)), complex)
        qp = (inv3 * g[None]).sum(axis=1)
        q[:3] = qp
        q[ix] = (inv * (fd - (Zdp * qp[None, :, None]).sum(axis=1))[None]).sum(axis=1)
        return q.T

    def discretize(self, dt: float):
        """Exact zero-order-hold ``(Ad, Bd)`` for step ``dt`` (s); cached per step size (the
        last 32: a co-simulation with varying steps does not grow it without bound)."""
        key = float(dt)
        if key not in self._disc:
            if len(self._disc) >= 32:
                self._disc.clear()
            A, B = self.state_space()
            ns, m = B.shape
            aug = np.zeros((ns + m, ns + m))
            aug[:ns, :ns] = A * dt
            aug[:ns, ns:] = B * dt
            E = expm(aug)
            self._disc[key] = (E[:ns, :ns], E[:ns, ns:])
        return self._disc[key]

    def modes(self):
        """Oscillatory modes sorted by ascending natural period.

        Returns (periods_s, damping_ratios, eigenvectors) where the period is
        ``2 pi / |lambda|`` (undamped natural period) and the damping ratio
        ``-Re(lambda) / |lambda|``; eigenvectors are the q-part (n, n_modes).
        Over-damped (real) eigenvalues and rigid-body zeros are not modes and are left out.
        """
        A, _ = self.state_space()
        lam, vec = np.linalg.eig(A)
        keep = lam.imag > 1e-9 * np.maximum(1.0, np.abs(lam))
        lam, vec = lam[keep], vec[:self.n, keep]
        wn = np.abs(lam)
        order = np.argsort(-wn)  # ascending period
        return 2 * np.pi / wn[order], -lam.real[order] / wn[order], vec[:, order]


_MEMORY_TRANSFER: dict = {}


def _damper_blocks(M, C, K):
    """The coordinates beyond the first three grouped into the blocks that couple among
    themselves (connected components of the nonzero pattern of M, C, K): an index array
    (n_blocks, k), or None unless all blocks have the same size k <= 2."""
    n = M.shape[0]
    link = (np.abs(M) + np.abs(C) + np.abs(K))[3:, 3:] > 0
    seen, blocks = set(), []
    for i in range(n - 3):
        if i in seen:
            continue
        comp, stack = [], [i]
        while stack:
            j = stack.pop()
            if j in seen:
                continue
            seen.add(j)
            comp.append(j)
            stack.extend(int(k) for k in np.flatnonzero(link[j]) if k not in seen)
        if len(comp) > 2:
            return None
        blocks.append([3 + j for j in sorted(comp)])
    if len({len(b) for b in blocks}) != 1:
        return None
    return np.array(blocks)


def _inverse_small(Z):
    """Inverses of 1 x 1, 2 x 2 or 3 x 3 complex matrices stacked on the trailing axes of
    ``Z`` (k, k, ...) by the adjugate; None when a determinant is zero or not finite (the
    caller then solves)."""
    k = Z.shape[0]
    adj = np.empty_like(Z)
    if k == 1:
        det = Z[0, 0]
        adj[0, 0] = 1.0
    elif k == 2:
        det = Z[0, 0] * Z[1, 1] - Z[0, 1] * Z[1, 0]
        adj[0, 0], adj[0, 1], adj[1, 0], adj[1, 1] = Z[1, 1], -Z[0, 1], -Z[1, 0], Z[0, 0]
    else:
        for i in range(3):
            for j in range(3):
                r0, r1 = [x for x in range(3) if x != j]
                c0, c1 = [x for x in range(3) if x != i]
                adj[i, j] = (-1) ** (i + j) * (Z[r0, c0] * Z[r1, c1] - Z[r0, c1] * Z[r1, c0])
        det = Z[0, 0] * adj[0, 0] + Z[0, 1] * adj[1, 0] + Z[0, 2] * adj[2, 0]
    scale = np.max(np.abs(Z), axis=(0, 1))
    tiny = 1e-300 * np.maximum(scale, 1e-300) ** k
    if not np.all(np.isfinite(det)) or np.any(np.abs(det) <= tiny):
        return None
    return adj / det
