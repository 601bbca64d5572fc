"""The assembled platform model: generated mechanics + hydrodynamics + mooring.

``M(q) q'' = f(q, q') + P^T F_p``, with ``q_p = (x1, z1, theta1)`` the first three
coordinates, ``P`` the selector of those coordinates, and the platform load about the CG

    F_p = -A q_p'' - B q_p' - K q_p - F_mem + F_drag(q, q') + F_moor + u,

``u = (F_surge, F_heave, M_pitch)`` external loads (N, N, N m). The mechanics (``M``, ``f``
and the linearisation) come from :mod:`floatdamp.mechanics._generated`; the hydrodynamics
from :class:`floatdamp.hydrodynamics.hydro.HydroTable`. Model choices (one switch each):

* ``radiation="constant"`` (the reference study): ``A = A(omega)``, ``B = B(omega)`` at one
  frequency, no memory. ``radiation="cummins"``: ``A = A_inf`` and ``B = 0``, and the
  radiation memory ``F_mem = Cr xr``, ``xr' = Ar xr + Br q_p'`` is the fitted state-space
  realisation of Cummins' convolution (:mod:`floatdamp.hydrodynamics.radiation`); the
  state grows by ``xr``.
* ``drag``: Morison quadratic drag on the OC4 members at the exact pose
  (:mod:`floatdamp.hydrodynamics.drag`); nonlinear, so decays with drag take the nonlinear
  path. Like the mooring it is a load coupled once per communication step: evaluated on
  the exact pose and rates at the step start and held over the step (``drag_coupling =
  "step"``, the default; the engine and the FMUs do the same). ``drag_coupling =
  "continuous"`` puts it inside the integrator instead, for the Python reference
  (``tests/python_reference``) to check that choice: at 0.0125 s steps the two decays differ by
  far less than the drag uncertainty (tests/test_oc4_model.py), and the held load costs one
  drag evaluation per step instead of six.
* ``mooring="none"``, ``"linear"`` (OC4 linearised stiffness, added to ``K``),
  ``"moordyn"`` (three lumped-mass lines in MoorDyn, :mod:`floatdamp.hydrodynamics.mooring`,
  stepped once per communication step with the platform's pose and rates at the step start;
  their load, less the static load at rest, is held over the step) or ``"catenary"`` (the
  three lines as quasi-static elastic catenaries, MAP++'s model: their load at the pose at
  the step start, less the static load, held over the step; no line dynamics). The
  linearisation of a MoorDyn or catenary model uses the catenary stiffness at rest.
* ``ballast_compensation``: where the damper weight goes. The reference study adds the
  damper masses to the platform (total mass m1 (1 + mu)) and leaves their weight out (spring
  preload). A designer keeps the platform at its draft instead: each damper replaces water
  ballast of the same mass at the same place (the damper mass's rest position in its
  column). Then the system's mass, CG and pitch inertia at rest are the undamped ones, the
  floating equilibrium does not move. The platform body then carries ``m1' = m1 - 3 m_d``
  with its own CG at ``zP = -3 m_d z_r / m1'`` below the system CG (z_r the damper masses'
  rest height above it) and ``J1' = J1 - sum_i (m_d r_i^2 + J_damper) - m1' zP^2`` about its
  own CG (r_i from the system CG to damper mass i at rest). This enters the equations only
  through the body parameters of the generated mechanics (``m1, J1, zP`` in
  :meth:`SemisubModel._parameter_vector`); the hydrostatic and mooring restoring are
  unchanged because the total weight and the system CG are.

Presets (:data:`MODELS`): ``paper`` is the reference study's setting, ``oc4`` the platform
as it floats (Cummins radiation, drag, MoorDyn mooring, ballast compensation).

With ``mass_ratio = 0`` a damper has no mass and carries no load, so its coordinates are
frozen at rest and the platform behaves as the baseline.

State vectors: the full state is ``y = (q (n), q' (n), xr (r))``, r the radiation memory
order (0 with constant coefficients).
"""
from __future__ import annotations

import importlib
import math
from collections.abc import Mapping

import numpy as np

from ..errors import FloatdampInputError, check_choice, check_range
from ..hydrodynamics.hydro import as_table
from ..mechanics import ballast as _ballast
from ..mechanics._generated.ballast import body_parameters
from ..mechanics.linear import LinearSystem
from ..mechanics import networks as _networks
from ..mechanics.networks import CONFIGS, NETWORKS, known_configs
from ..platform import OC4, Platform

#: Allowed mass-ratio range (total damper mass / m1).
MASS_RATIO_RANGE = (0.0, 0.5)


class _Tunables(Mapping):
    """``TUNABLES[config]``: the tunable damper parameters of a configuration (built in or
    loaded from a network file), in optimiser order."""

    def __getitem__(self, config):
        return _networks.tunables(config)

    def __iter__(self):
        return iter(known_configs())

    def __len__(self):
        return len(known_configs())


TUNABLES = _Tunables()
#: Units of the built-in tunables.
UNITS = {p.name: p.unit for net in NETWORKS.values() for p in net.specs}
#: Default frequency for constant coefficients (rad/s): the baseline heave resonance, where
#: the heave decay lives (see :func:`floatdamp.dynamics.modes.resonant_omega`).
DEFAULT_OMEGA = 0.363
#: Default damper parameters (used when not given): a TMD tuned by Den Hartog's rule to the
#: heave resonance for mu = 0.05, and a TID with a unit-order inerter and series spring.
DEFAULT_PARAMETERS = {"mass_ratio": 0.05, **{p.name: p.default for net in NETWORKS.values()
                                              for p in net.specs}}
RADIATION_MODELS = ("constant", "cummins")
MOORING_MODELS = ("none", "linear", "moordyn", "catenary")
#: Mooring models that are nonlinear loads of the pose (their decays take the nonlinear path).
NONLINEAR_MOORINGS = ("moordyn", "catenary")


def needs_nonlinear_path(drag=False, mooring="none", nonlinear=False) -> bool:
    """The one rule that picks the nonlinear path (exact kinematics, Dormand-Prince): drag,
    MoorDyn and the catenary are nonlinear loads of the motion; ``nonlinear`` asks for the
    exact kinematics without them. Everything else has a linear model about rest."""
    return bool(nonlinear) or bool(drag) or mooring in NONLINEAR_MOORINGS


def options_need_nonlinear(options: dict) -> bool:
    """:func:`needs_nonlinear_path` of a :func:`model_options` dict."""
    return needs_nonlinear_path(options.get("drag"), options.get("mooring", "none"))
#: Model presets: the reference study's setting and the platform as it really floats.
MODELS = {
    "paper": {"radiation": "constant", "drag": False, "mooring": "none",
              "ballast_compensation": False},
    "oc4": {"radiation": "cummins", "drag": True, "mooring": "moordyn",
            "ballast_compensation": True},
}


def model_options(model: str = "paper", **overrides) -> dict:
    """The preset ``model`` (``"paper"`` or ``"oc4"``) with ``overrides`` (None ignored)."""
    check_choice("model", model, tuple(MODELS))
    opts = dict(MODELS[model])
    opts.update({k: v for k, v in overrides.items() if v is not None})
    return opts


def generated(config: str):
    """The generated equations module of ``config``: committed for the built-ins, derived
    once into a cache for a network loaded from a file."""
    check_choice("config", config, known_configs())
    if config in CONFIGS:
        return importlib.import_module(
            f"{__package__.rsplit('.', 1)[0]}.mechanics._generated.eom_{config}")
    from ..mechanics.codegen import network_module

    return network_module(_networks.network(config))


def check_damper(config: str, name: str, value) -> float:
    """Validate one tunable: finite, >= 0; > 0 for an inerter that gives a massless node
    its only inertia (the TID's b: at 0 its mass matrix is singular)."""
    net = _networks.network(config)
    positive = net is not None and net.sole_inertance(name)
    return check_range(f"{name} ({config})", value, 0.0, math.inf, lo_open=positive,
                       hi_open=True)


class SemisubModel:
    """The semisubmersible with its dampers, ready to simulate.

    Args:
        config: ``"baseline"``, ``"tmd"``, ``"tid"`` or the name of a network loaded from a
            file (:func:`floatdamp.mechanics.networks.load_network`).
        mass_ratio: total damper mass / m1, in [0, 0.5] (ignored for the baseline).
        k, c, b, kd: damper values (N/m, N s/m, kg, N/m), the same in every column;
            missing ones take the network's defaults.
        params: damper values by name (any network's parameters; with k, c, b, kd).
        omega: frequency (rad/s) of the constant hydrodynamic coefficients
            (``radiation="constant"`` only).
        radiation: ``"constant"`` or ``"cummins"`` (module docstring).
        drag: Morison viscous drag on the members.
        mooring: ``"none"``, ``"linear"``, ``"moordyn"`` or ``"catenary"`` (``True``/``False`` mean
            ``"linear"``/``"none"``).
        ballast_compensation: dampers replace ballast of equal mass (module docstring).
        hydro: hydro dataset, HydroTable or path (default: the shipped Capytaine data).
        platform: mass properties and layout.
        extra_damping: optional (3, 3) extra linear damping about the CG.
        radiation_damping: keep the BEM radiation damping (False removes it, e.g. for
            energy checks).
        drag_coupling: ``"step"`` or ``"continuous"`` (module docstring).
        linearized: use only the linearisation about rest, also for simulation: drag is
            left out (give its equivalent linear damping in ``extra_damping``) and MoorDyn
            enters by its quasi-static catenary stiffness. For fast surrogate objectives.
    """

    def __init__(self, config: str = "baseline", *, mass_ratio: float | None = None,
                 k=None, c=None, b=None, kd=None, params: dict | None = None,
                 omega: float = DEFAULT_OMEGA,
                 radiation: str = "constant", drag: bool = False, mooring="none",
                 ballast_compensation: bool = False, hydro=None,
                 platform: Platform = OC4, extra_damping=None,
                 radiation_damping: bool = True, drag_coupling: str = "step",
                 linearized: bool = False):
        self.config = check_choice("config", config, known_configs())
        self.network = _networks.network(config)
        self.eom = generated(config)
        self.platform = platform
        given = {n: v for n, v in {"k": k, "c": c, "b": b, "kd": kd}.items() if v is not None}
        given.update(params or {})
        names = TUNABLES[config]
        for name in given:
            if name not in names:
                raise FloatdampInputError(
                    "parameter", name, f"a parameter of {config}: "
                    + (", ".join(names) if names else "none (the baseline has no damper)"))
        defaults = _networks.defaults(config)
        self.damper = {name: check_damper(config, name, given.get(name, defaults[name]))
                       for name in names}
        if config == "baseline":
            self.mass_ratio = 0.0
        else:
            mu = DEFAULT_PARAMETERS["mass_ratio"] if mass_ratio is None else mass_ratio
            self.mass_ratio = check_range("mass_ratio", mu, *MASS_RATIO_RANGE)
        if isinstance(mooring, (bool, np.bool_)):
            mooring = "linear" if mooring else "none"
        self.radiation = check_choice("radiation", radiation, RADIATION_MODELS)
        self.mooring = check_choice("mooring", mooring, MOORING_MODELS)
        self.drag = bool(drag)
        self.drag_coupling = check_choice("drag_coupling", drag_coupling, ("step", "continuous"))
        self.linearized = bool(linearized)
        self.ballast_compensation = bool(ballast_compensation)
        self.omega = float(omega)
        self.hydro = as_table(hydro)
        self.A_hyd, self.B_hyd, self.K_hyd = self.hydro.coefficients(
            omega, platform, mooring=self.mooring == "linear", extra_damping=extra_damping)
        self.memory = None  # (Ar, Br, Cr) about the CG with Cummins radiation
        if self.radiation == "cummins":
            self.A_hyd = self.hydro.infinite_frequency_added_mass(platform)
            ss = self.hydro.radiation_state_space(platform)
            self.memory = (np.asarray(ss.A, float), np.asarray(ss.B, float),
                           np.asarray(ss.C, float))
            self.B_hyd = np.zeros((3, 3)) if extra_damping is None else (
                0.5 * (np.asarray(extra_damping, float) + np.asarray(extra_damping, float).T))
        if not radiation_damping:
            self.B_hyd = np.zeros((3, 3))
            self.memory = None
        self.K_moor_lin = np.zeros((3, 3))  # MoorDyn's / catenary's linearisation
        if self.mooring in NONLINEAR_MOORINGS:
            from ..hydrodynamics.mooring import rest_stiffness

            self.K_moor_lin = rest_stiffness(platform)
        self.drag_model = None
        if self.drag and not self.linearized:
            from ..hydrodynamics.drag import MorisonDrag

            self.drag_model = MorisonDrag(platform)
        self.n = self.eom.N_DOF
        self.n_memory = 0 if self.memory is None else self.memory[0].shape[0]
        # DOFs that move: with no damper mass the damper coordinates are frozen at rest.
        self.active = np.arange(self.n) if self.mass_ratio > 0 else np.arange(3)
        self.p = self._parameter_vector()
        self._held_system = None
        self._linear = None

    @property
    def needs_nonlinear(self) -> bool:
        """Drag, MoorDyn and the catenary are nonlinear loads: their decays take the
        nonlinear path."""
        return needs_nonlinear_path(self.drag, self.mooring) and not self.linearized

    @property
    def n_state(self) -> int:
        """Length of the full state ``(q, q', xr)``."""
        return 2 * self.n + self.n_memory

    # ------------------------------------------------------------------ parameters
    def _parameter_vector(self) -> list[float]:
        """The equations' parameters (floatdamp.mechanics.ballast): the body's and the
        damper mass from the closed form, the network's damper values (a built-in damper
        value this network lacks: 0), the platform's values of the other names."""
        pf = self.platform
        body = dict(zip(_ballast.RESULTS, body_parameters(
            pf.m1, pf.J1, pf.J_damper, self.mass_ratio, *(col.x_top for col in pf.columns),
            pf.Lz, pf.L_mass0, float(self.ballast_compensation))))
        if body["J1"] <= 0:
            raise FloatdampInputError("mass_ratio", self.mass_ratio,
                                      "small enough that the ballast it replaces leaves "
                                      "the platform a positive pitch inertia")
        values = {**body, **self.damper}
        return [float(values[n] if n in values else 0.0 if n in UNITS else getattr(pf, n))
                for n in self.eom.PARAMETERS]

    @property
    def coordinate_names(self) -> tuple[str, ...]:
        return self.eom.COORDINATES

    # ------------------------------------------------------------------ linear model
    def linear(self) -> LinearSystem:
        """The linearisation about rest over the active coordinates (cached). Drag has no
        linear part about rest (it is quadratic in velocity) and is left out; MoorDyn enters
        by its quasi-static stiffness."""
        if self._linear is None:
            self._linear = self._linear_system(self.K_hyd + self.K_moor_lin)
        return self._linear

    def _linear_system(self, K_platform) -> LinearSystem:
        """The mechanics linearised about rest over the active coordinates, with the
        hydrodynamics and the platform stiffness ``K_platform`` (3, 3) about the CG."""
        M0, C0, K0 = (np.asarray(X, float) for X in self.eom.linear_matrices(self.p))
        M0[:3, :3] += self.A_hyd
        C0[:3, :3] += self.B_hyd
        K0[:3, :3] += K_platform
        F = np.zeros((self.n, 3))
        F[:3, :3] = np.eye(3)
        a = self.active
        ix = np.ix_(a, a)
        return LinearSystem(M0[ix], C0[ix], K0[ix], F[a],
                            tuple(self.coordinate_names[i] for i in a), memory=self.memory)

    # ------------------------------------------------------------------ held loads
    def held_load_system(self) -> LinearSystem:
        """The model with its loads held: :meth:`linear` without the nonlinear moorings'
        linearisation (the mooring is one of the held loads on the nonlinear path), cached;
        also the model of the steady wave start and of the equilibrium under thrust."""
        if self._held_system is None:
            self._held_system = self._linear_system(self.K_hyd)
        return self._held_system

    # ------------------------------------------------------------------ outputs
    def initial_state(self, x1_0: float = 0.0, z1_0: float = 0.0, theta1_0: float = 0.0):
        """Full state (n_state,) with the platform displaced and everything else at rest
        (radiation memory empty: the platform is released from rest)."""
        for name, v in (("x1_0", x1_0), ("z1_0", z1_0), ("theta1_0", theta1_0)):
            check_range(name, v)
        y = np.zeros(self.n_state)
        y[:3] = (x1_0, z1_0, theta1_0)
        return y

    def energy(self, y) -> float:
        """Total mechanical energy (J): kinetic + spring + hydrostatic + added-mass kinetic
        (constant-coefficient model, no mooring beyond the linear one)."""
        n = self.n
        q, qd = y[:n], y[n:2 * n]
        T, U = self.eom.energies(q, qd, self.p)
        qp, vp = q[:3], qd[:3]
        return float(T + U + 0.5 * qp @ self.K_hyd @ qp + 0.5 * vp @ self.A_hyd @ vp)


def full_state(model: SemisubModel, x_active: np.ndarray) -> np.ndarray:
    """Expand a linear-system state (active q, active q', memory) to the full state."""
    n, a = model.n, model.active
    na = len(a)
    y = np.zeros(model.n_state)
    y[a] = x_active[:na]
    y[n + a] = x_active[na:2 * na]
    y[2 * n:] = x_active[2 * na:]
    return y


def active_state(model: SemisubModel, y: np.ndarray) -> np.ndarray:
    n, a = model.n, model.active
    return np.concatenate([y[a], y[n + a], y[2 * n:]])
