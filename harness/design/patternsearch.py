"""Generalised pattern search, as MATLAB's ``patternsearch`` does it (GPS positive basis 2N).

At each iteration an optional search step tries the Hooke-Jeeves pattern move (the last
successful displacement, continued); then the 2n points ``x +- delta e_i`` are polled, the
last successful direction first (MATLAB's ``PollOrderAlgorithm = "Success"``), and the first
point that improves the objective is accepted (opportunistic poll): the mesh expands by 2.
If none improves, the mesh contracts by 1/2. The search step only proposes points, so the
convergence properties of GPS are kept, while long curved valleys (the TID's inerter-spring
trade-off) are followed in few evaluations. The search stops when the mesh size falls below
``mesh_tol`` or after ``max_evals`` evaluations. Points outside the bounds are not
evaluated (bound constraints by rejection, which keeps every iterate feasible). Repeated
points are answered from a cache.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass
class SearchResult:
    """Outcome of a search.

    Attributes:
        x: best point (n,); fun: its objective; evaluations: objective calls made (cache hits
        excluded); iterations: polls; mesh_size: final mesh; history: (evaluation, best fun).
    """

    x: np.ndarray
    fun: float
    evaluations: int
    iterations: int
    mesh_size: float
    converged: bool
    history: list = field(default_factory=list)


def pattern_search(fun, x0, lower, upper, *, mesh_size: float = 1.0, mesh_tol: float = 1e-6,
                   expansion: float = 2.0, contraction: float = 0.5, max_evals: int = 20000,
                   complete_poll: bool = False, pattern_move: bool = True) -> SearchResult:
    """Minimise ``fun`` over the box ``[lower, upper]`` from ``x0``.

    Args:
        fun: objective, (n,) -> float.
        x0: start (n,), inside the bounds.
        lower, upper: bounds (n,).
        mesh_size: initial mesh size (MATLAB's InitialMeshSize, default 1).
        mesh_tol: stop when the mesh is smaller (MATLAB's MeshTolerance).
        complete_poll: poll all 2n points and move to the best (MATLAB's UseCompletePoll).
        pattern_move: use the Hooke-Jeeves search step and success-first poll order.
    """
    x = np.asarray(x0, float).copy()
    lo, hi = np.asarray(lower, float), np.asarray(upper, float)
    if np.any(x < lo) or np.any(x > hi):
        raise ValueError(f"start point {x} outside the bounds [{lo}, {hi}]")
    n = x.size
    cache: dict[tuple, float] = {}
    count = 0

    def f(p):
        nonlocal count
        key = tuple(np.round(p, 12))
        if key not in cache:
            cache[key] = float(fun(p))
            count += 1
        return cache[key]

    fx = f(x)
    history = [(count, fx)]
    directions = [d for d in np.vstack([np.eye(n), -np.eye(n)])]
    delta, it = float(mesh_size), 0
    step = None  # last successful displacement
    while delta >= mesh_tol and count < max_evals:
        it += 1
        if pattern_move and step is not None:
            p = x + step
            if np.all(p >= lo) and np.all(p <= hi):
                fp = f(p)
                if fp < fx:
                    x, fx = p, fp
                    step = 2.0 * step  # keep accelerating along the valley
                    history.append((count, fx))
                    continue
            step = None
        best_p, best_f, best_d = None, fx, None
        for i, d in enumerate(directions):
            p = x + delta * d
            if np.any(p < lo) or np.any(p > hi):
                continue
            fp = f(p)
            if fp < best_f:
                best_p, best_f, best_d = p, fp, i
                if not complete_poll:
                    break
            if count >= max_evals:
                break
        if best_p is not None:
            step = best_p - x if pattern_move else None
            x, fx = best_p, best_f
            delta *= expansion
            history.append((count, fx))
            if pattern_move:  # success first: poll the winning direction first next time
                directions.insert(0, directions.pop(best_d))
        else:
            delta *= contraction
    return SearchResult(x, fx, count, it, delta, delta < mesh_tol, history)
