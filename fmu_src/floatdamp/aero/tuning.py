"""Blade-pitch controller tuning of ROSCO for this project's rotor: gain schedule and floating
feedback gain, from the plant's own linearised torque balance.

Method: the ROSCO toolbox's (Abbas et al. 2022, *A reference open-source controller for fixed
and floating offshore wind turbines*, Wind Energ. Sci. 7, 53-73, Sec. 2-3), applied to the
rotor that :mod:`floatdamp.aero.rotor` integrates (its Cq surface, drivetrain inertia and
generator efficiency), so the loop is tuned for the plant it controls:

* Above rated the rotor runs at rated speed ``Omega_r`` and rated generator torque (constant
  power), the pitch ``beta_op(V)`` balancing the torques (:func:`rotor.operating_point`).
* Linearised about it, ``J dOmega/dt = Q(Omega, beta, V) - N Q_gen`` gives
  ``d(delta omega_g)/dt = A delta omega_g + B delta beta`` on the generator speed, with
  ``A = (dQ/dOmega + P_el / (eta Omega_r^2)) / J`` (the second term: constant-power torque
  falls as speed rises) and ``B = N dQ/dbeta / J``. As in the toolbox, A and B are fitted by
  straight lines in V before the gains are computed (it smooths the table's kinks).
* ROSCO's PI acts on the error ``omega_ref - omega_g``; the closed loop
  ``s^2 + 2 zeta_pc omega_pc s + omega_pc^2`` follows from ``Kp = (2 zeta_pc omega_pc + A) / B``,
  ``Ki = omega_pc^2 / B`` (negative: more speed, more pitch), scheduled on ``beta_op``
  (``PC_GS_angles``, ``PC_GS_KP``, ``PC_GS_KI``) at PC_GS_n speeds from rated to cut-out.
* Floating feedback (Fl_Mode 1, nacelle fore-aft velocity): the pitch change that cancels the
  torque change a nacelle velocity makes, ``Fl_Kp = (dQ/dV) / (dQ/dbeta)`` (s), at 1.05 x
  rated wind (the toolbox's default ``U_Fl``).
* Derivatives of the table are central differences one grid step wide (1 deg in pitch, 0.5 in
  tip-speed ratio), the table's own resolution.

Land tuning (ROSCO's shipped NREL 5 MW file): ``omega_pc = 0.6 rad/s, zeta_pc = 0.7``.
Floating detuning (Larsen and Hanson 2007, J. Phys. Conf. Ser. 75 012073; Jonkman 2008, AIAA
2008-1306, for OC3-Hywind): the pitch loop's natural frequency below the platform pitch
frequency, so the loop does not turn the platform pitch mode's aerodynamic damping negative.
The rule used by ``floatdamp.harness.system.ssp`` (``--controller floating``): ``omega_pc = (0.2 / 0.213)
omega_pitch``, ``zeta_pc = 1.0``, the ratio and damping of ROSCO's own semisubmersible tuning
(0.2 rad/s below a 0.213 rad/s platform pitch mode; Jonkman 2008 likewise put 0.2 rad/s below
OC3-Hywind's 0.2137 rad/s), with ``omega_pitch`` this project's own pitch mode
(``floatdamp.dynamics.modes``, 0.247 rad/s for oc4): 0.232 rad/s here; plus the floating
feedback at Fl_Kp filtered at ``omega_pitch`` (:func:`controller_discon`).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .rotor import (GEARBOX_RATIO, J_DRIVETRAIN, ControllerSettings, DisconFile, Rotor,
                    operating_point)

V_RATED = 11.4     # m/s, NREL 5 MW rated wind (Jonkman et al. 2009, Table 1-1)
V_CUT_OUT = 25.0   # m/s, ibid.
LAND = {"omega_pc": 0.6, "zeta_pc": 0.7}        # rad/s, -: ROSCO's NREL 5 MW tuning
FLOATING_FEEDBACK_WIND = 1.05 * V_RATED          # m/s, the toolbox's default U_Fl


@dataclass(frozen=True)
class RotorLinearisation:
    """The rotor's torque sensitivities at its above-rated operating points."""

    wind_speed: np.ndarray   # V (m/s)
    rotor_speed: np.ndarray  # Omega_r (rad/s)
    pitch: np.ndarray        # beta_op (rad)
    dq_domega: np.ndarray    # N m s/rad
    dq_dbeta: np.ndarray     # N m/rad
    dq_dv: np.ndarray        # N m s/m


@dataclass(frozen=True)
class PitchTuning:
    """A pitch-loop gain schedule (ROSCO's PC_GS_* entries) and its floating feedback gain."""

    omega_pc: float          # closed-loop natural frequency (rad/s)
    zeta_pc: float           # closed-loop damping ratio (-)
    angles: np.ndarray       # PC_GS_angles (rad)
    kp: np.ndarray           # PC_GS_KP (s)
    ki: np.ndarray           # PC_GS_KI (-)
    a: np.ndarray            # plant pole, fitted (1/s)
    b: np.ndarray            # plant input gain, fitted (rad/s^2 per rad, generator speed)
    fl_kp: float             # Fl_Kp (s), nacelle velocity feedback

    def apply(self, discon: DisconFile, floating_feedback: bool) -> DisconFile:
        """``discon`` with this schedule (and Fl_Mode 1 with Fl_Kp when ``floating_feedback``)."""
        out = DisconFile(discon.text())
        out.set("PC_GS_n", len(self.angles))
        out.set("PC_GS_angles", self.angles)
        out.set("PC_GS_KP", self.kp)
        out.set("PC_GS_KI", self.ki)
        zeros = np.zeros(len(self.angles))
        out.set("PC_GS_KD", zeros)
        out.set("PC_GS_TF", zeros)
        out.set("Fl_Mode", 1 if floating_feedback else 0)
        out.set("Fl_Kp", self.fl_kp if floating_feedback else 0.0)
        return out


def _cq_slopes(rotor: Rotor, tsr: float, pitch: float) -> tuple[float, float, float]:
    """Cq and its central-difference slopes in tip-speed ratio and pitch (one grid step)."""
    t = rotor.tables
    h_tsr = float(np.min(np.diff(t.tsr)))
    h_pitch = float(np.min(np.diff(t.pitch)))
    cq = t.cq(tsr, pitch)
    d_tsr = (t.cq(tsr + h_tsr, pitch) - t.cq(tsr - h_tsr, pitch)) / (2 * h_tsr)
    d_pitch = (t.cq(tsr, pitch + h_pitch) - t.cq(tsr, pitch - h_pitch)) / (2 * h_pitch)
    return cq, d_tsr, d_pitch


def linearise_rotor(rotor: Rotor, settings: ControllerSettings, wind_speeds) -> RotorLinearisation:
    """Torque sensitivities at the above-rated operating points (no peak shaving)."""
    v = np.asarray(wind_speeds, dtype=float)
    omega, pitch, dq_do, dq_db, dq_dv = (np.empty(v.size) for _ in range(5))
    for i, vi in enumerate(v):
        omega[i], pitch[i], _ = operating_point(rotor, settings, vi, peak_shaving=False)
        tsr = omega[i] * rotor.radius / vi
        cq, d_tsr, d_pitch = _cq_slopes(rotor, tsr, pitch[i])
        k = 0.5 * rotor.rho * rotor.area * rotor.radius          # Q = k V^2 Cq(lambda, beta)
        dq_db[i] = k * vi ** 2 * d_pitch
        dq_do[i] = k * vi ** 2 * d_tsr * rotor.radius / vi
        dq_dv[i] = k * (2 * vi * cq - vi ** 2 * d_tsr * tsr / vi)
    return RotorLinearisation(v, omega, pitch, dq_do, dq_db, dq_dv)


def schedule_speeds(n: int = 30) -> np.ndarray:
    """PC_GS_n wind speeds from just above rated to cut-out (the toolbox's grid)."""
    return np.linspace(V_RATED, V_CUT_OUT, n + 1)[1:]


def tune_pitch_loop(rotor: Rotor, discon: DisconFile, omega_pc: float, zeta_pc: float,
                    n: int = 30, inertia: float = J_DRIVETRAIN) -> PitchTuning:
    """The gain schedule placing the closed pitch loop at ``omega_pc``, ``zeta_pc``."""
    if not (np.isfinite(omega_pc) and omega_pc > 0):
        raise ValueError(f"omega_pc = {omega_pc!r}: expected > 0 rad/s")
    if not (np.isfinite(zeta_pc) and zeta_pc > 0):
        raise ValueError(f"zeta_pc = {zeta_pc!r}: expected > 0")
    settings = ControllerSettings.from_discon(discon)
    lin = linearise_rotor(rotor, settings, schedule_speeds(n))
    n_gear = GEARBOX_RATIO
    power_term = settings.rated_power / (settings.efficiency * lin.rotor_speed ** 2)
    a_raw = (lin.dq_domega + power_term) / inertia
    b_raw = n_gear * lin.dq_dbeta / inertia
    v = lin.wind_speed
    a = np.polyval(np.polyfit(v, a_raw, 1), v)
    b = np.polyval(np.polyfit(v, b_raw, 1), v)
    kp = (2 * zeta_pc * omega_pc + a) / b
    ki = omega_pc ** 2 / b
    fl = linearise_rotor(rotor, settings, [FLOATING_FEEDBACK_WIND])
    fl_kp = float(fl.dq_dv[0] / fl.dq_dbeta[0])
    return PitchTuning(float(omega_pc), float(zeta_pc), lin.pitch, kp, ki, a, b, fl_kp)


# --------------------------------------------------------------------------- the DISCON.IN used
#: Why each DISCON.IN entry may differ from ROSCO's shipped NREL 5 MW file (README's table).
REASONS = {
    "PC_GS_n": "gain schedule of the floating pitch loop (tune_pitch_loop, the toolbox's "
               "method on this rotor)",
    "PC_GS_angles": "operating pitch of the schedule points (this rotor's torque balance)",
    "PC_GS_KP": "proportional gains placing the closed pitch loop at omega_pc, zeta_pc below "
                "the platform pitch frequency",
    "PC_GS_KI": "integral gains, same placement",
    "PC_GS_KD": "no derivative action (as shipped, rewritten with the schedule)",
    "PC_GS_TF": "no derivative filter (as shipped, rewritten with the schedule)",
    "Fl_Mode": "floating feedback on: nacelle fore-aft velocity to blade pitch",
    "Fl_Kp": "floating feedback gain dQ/dV / dQ/dbeta at 1.05 x rated wind (the toolbox's "
             "method)",
    "F_FlCornerFreq": "low-pass of the floating feedback at the platform pitch frequency, "
                      "damping 1 (the toolbox's choice)",
    "PS_Mode": "peak shaving switched off (--no-peak-shaving)",
}


def controller_discon(rotor: Rotor, discon: DisconFile, *, pitch_loop_frequency: float = 0.0,
                      pitch_loop_damping: float = LAND["zeta_pc"],
                      floating_feedback_gain: float = 0.0,
                      floating_filter_frequency: float = 0.0,
                      peak_shaving: bool = True) -> DisconFile:
    """The DISCON.IN that Rotor5MW runs for its parameters (one source for the FMU and the
    copy in the SSP): ``discon`` with the gain schedule of ``tune_pitch_loop`` when
    ``pitch_loop_frequency`` > 0 (rad/s; 0 keeps the file's schedule), PS_Mode from
    ``peak_shaving``, and, for a non-zero ``floating_feedback_gain`` (s), Fl_Mode 1 with that
    Fl_Kp and F_FlCornerFreq = (``floating_filter_frequency``, 1.0). F_FlHighPassFreq stays as
    shipped (0.01042 rad/s, the toolbox's default)."""
    out = DisconFile(discon.text())
    if pitch_loop_frequency > 0.0:
        out = tune_pitch_loop(rotor, out, pitch_loop_frequency,
                              pitch_loop_damping).apply(out, floating_feedback=False)
        # apply() writes Fl_Mode/Fl_Kp; put back the file's own unless a gain is given below
        for name in ("Fl_Mode", "Fl_Kp"):
            out.lines[out.index[name]] = discon.lines[discon.index[name]]
    out.set("PS_Mode", 1 if peak_shaving else 0)
    if floating_feedback_gain != 0.0:
        out.set("Fl_Mode", 1)
        out.set("Fl_Kp", float(floating_feedback_gain))
        out.set("F_FlCornerFreq", [float(floating_filter_frequency), 1.0])
    return out


def discon_differences(shipped: DisconFile, used: DisconFile) -> list[tuple[str, str, str, str]]:
    """(entry, shipped value, used value, reason) of every entry whose values differ
    (numbers compared as numbers, so a rewrite in another format is not a difference)."""
    out = []
    for name in shipped.index:
        a, b = shipped.raw(name), used.raw(name)
        try:
            same = np.array_equal(np.array(a.split(), float), np.array(b.split(), float))
        except ValueError:
            same = a == b
        if not same:
            out.append((name, a, b, REASONS.get(name, "")))
    return out
