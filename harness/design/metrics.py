"""What a designer checks of an optimum besides its RMS: strokes, forces, the tuned mode,
robustness to mistuning, and whether the damper fits in its column.

* Stroke and force: from the free decay of the optimum as the objective's backend runs it
  (the FMU's outputs, or the physics core's simulation for the exact and core backends; the
  model the optimum was found for, nonlinear loads included): the largest and the RMS
  stroke over the three columns, the largest axial force of a damper on its column top.
* Tuned mode: of the damped system's modes (coefficients at the cell's frequency), the one
  with the largest share of kinetic energy in the damper coordinates that also moves the
  tested DOF (:func:`floatdamp.dynamics.modes.mode_shares`), with its period and damping ratio.
* Mistuning: the RMS with the tuning spring (``k``; in a network file the spring from the
  column top to the mass, :func:`~floatdamp.mechanics.networks.main_spring`) 10 % softer
  and 10 % stiffer, as a change of the reduction in percentage points (the robustness
  users ask about first).
* Column fit: the stroke room of the OC4 upper column. The damper hangs from the column top
  (z = +12 m) in the upper column, whose inside runs down to the base column's top at
  z = -14 m (Robertson et al. 2014): 26 m. The mass at rest sits ``L_mass0`` below the top, so
  it may travel ``L_mass0`` up and ``26 m - L_mass0`` down before it meets the column's ends;
  the report states the smaller of the two as the free stroke and flags an optimum whose
  largest decay stroke exceeds it.
"""
from __future__ import annotations

import math

import numpy as np

from floatdamp.dynamics.model import SemisubModel
from floatdamp.mechanics.networks import main_spring
from floatdamp.platform import OC4

UPPER_COLUMN_TOP_Z = 12.0
BASE_COLUMN_TOP_Z = -14.0
MISTUNING = 0.10


def free_stroke(platform=OC4) -> float:
    """The smaller of the room above and below the damper mass at rest (m)."""
    length = UPPER_COLUMN_TOP_Z - BASE_COLUMN_TOP_Z
    return float(min(platform.L_mass0, length - platform.L_mass0))


def optimum_metrics(config: str, test: str, mass_ratio: float, omega: float, params: dict,
                    *, options=None, hydro=None, rms=None, backend=None) -> dict:
    """The designer's numbers of one optimum (module docstring); ``rms(params)`` is the
    objective the optimum minimises (SI), used for the mistuning; ``backend`` runs the decay
    (default: the physics core)."""
    from floatdamp.harness.evaluation.backends import CoreBackend
    from floatdamp.dynamics.modes import mode_shares

    if backend is None:
        backend = CoreBackend(hydro, options)
    sig = backend.damper_signals(config, test, mass_ratio, omega, params)
    strokes, forces = sig["strokes"], sig["damper_forces"]
    lin = SemisubModel(config, mass_ratio=mass_ratio, omega=omega, hydro=hydro,
                       linearized=True, **{k: v for k, v in (options or {}).items()
                                           if k != "drag"}, params=params).linear()
    periods, zetas, V = lin.modes()
    dof = 1 if test == "heave" else 2
    best, best_score = 0, -1.0
    for j in range(len(periods)):
        s = mode_shares(lin, V[:, j])
        platform_share = s["heave"] if dof == 1 else s["pitch"]
        score = min(s["damper"], platform_share)
        if score > best_score:
            best, best_score = j, score
    tuned = {"period_s": float(periods[best]), "damping_ratio": float(zetas[best]),
             "omega_rad_s": float(2 * math.pi / periods[best])}
    out = {"stroke_max_m": float(np.max(np.abs(strokes))),
           "stroke_rms_m": float(np.sqrt(np.mean(strokes ** 2, axis=0)).max()),
           "damper_force_max_N": float(np.max(np.abs(forces))),
           "tuned_mode": tuned, "free_stroke_m": free_stroke(OC4)}
    out["exceeds_free_stroke"] = out["stroke_max_m"] > out["free_stroke_m"]
    spring = main_spring(config)
    if rms is not None and spring is not None:
        base = rms(params)
        out["mistuning_rms_change_pct"] = {}
        for sign, f in (("-", 1 - MISTUNING), ("+", 1 + MISTUNING)):
            out["mistuning_rms_change_pct"][f"{spring}{sign}10%"] = float(
                100.0 * (rms(dict(params, **{spring: params[spring] * f})) - base) / base)
    return out
