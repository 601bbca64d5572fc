"""The Python reference of the co-simulation engine: parameters, inputs, state, one step at
a time, by the coupling schedule of :mod:`floatdamp.engine.schedule`.

Every platform FMU, Python and native, and the core backend step the compiled engine
(``fmu_src/native``, :mod:`floatdamp.engine.compiled`); :class:`PlatformStepper` is the
independent implementation the tests check it against (``tests/conftest.ReferenceRunner``
drives it as an FMU), and the sea tests use its steady wave response. No FMI library here.
Nothing in it raises on bad input: every setter and step returns ``None`` on
success or a one-line message naming the variable and its allowed range, and the outputs
keep their last valid values (never NaN).
"""
from __future__ import annotations

import math

import numpy as np

from floatdamp.errors import FloatdampInputError
from floatdamp.hydrodynamics.hydro import as_table
from python_reference.integrate import StepFailure
from python_reference.simulate import (acceleration, damper_outputs, held_load, new_mooring,
                                      nonlinear_step)
from floatdamp.dynamics.model import TUNABLES, SemisubModel, active_state, full_state
from floatdamp.hydrodynamics.waves import Sea
from python_reference.waves import WaveExcitation, WaveKinematics
from floatdamp.mechanics._generated.outputs import platform_outputs_linear
from floatdamp.platform import Platform, output_arguments, tower_base_moment, tower_base_moment_linear
from floatdamp.engine.schedule import MAX_STEP, WAVE_SUBSTEP
from floatdamp.engine.variables import INPUTS, model_name, variables_for
from floatdamp.dynamics.model import MOORING_MODELS, RADIATION_MODELS, needs_nonlinear_path

_N_WAVE = 3  # wave load slots (about the CG) after the inputs in the linear path's vector
_NU = len(INPUTS) + _N_WAVE


class PlatformStepper:
    """One platform instance: the state machine an FMU exposes.

    Args:
        config: ``"baseline"``, ``"tmd"`` or ``"tid"``.
        hydro: hydro table/dataset/path (default: the shipped one).
    """

    def __init__(self, config: str, hydro=None):
        self.config = config
        self.model_name = model_name(config)
        self.variables = {v.name: v for v in variables_for(config)}
        self.values = {name: v.start for name, v in self.variables.items()}
        self.hydro = as_table(hydro)
        lo, hi = self.hydro.frequency_range
        self._omega_range = (lo, hi)
        self.output_names = [n for n, v in self.variables.items() if v.causality == "output"]
        self.outputs = [0.0] * len(self.output_names)
        self.errors: dict[str, str] = {}
        self.model: SemisubModel | None = None
        self.mooring = None  # MoorDyn system or catenary (mooring_model 2, 3) of this instance
        self._held = np.zeros(3)  # drag + mooring load held over the last step (N, N, N m)
        self.time = 0.0
        self.x = None  # linear: active state; nonlinear: full state (2n,)
        self.h = 0.01
        self._out_maps = None
        self._fast = {}  # step size -> (G, m): [x'; outputs] = G @ [x; u]
        self._xu = None  # linear path: [active state; inputs; wave load]
        self.sea: Sea | None = None
        self._excitation = None  # WaveExcitation, None in still water
        self._kinematics = None  # WaveKinematics at the drag points, None without drag/waves

    # ------------------------------------------------------------------ values
    def check(self, name: str, value) -> str | None:
        """Message if ``value`` is not allowed for ``name``, else None."""
        v = self.variables.get(name)
        if v is None:
            return f"{name}: no such variable in {self.model_name}"
        if v.type == "Boolean":
            return None
        if v.type == "Integer":
            ok = isinstance(value, (int, np.integer)) and not isinstance(value, bool) or (
                isinstance(value, float) and value.is_integer())
            if not ok or not v.min <= value <= v.max:
                return (f"{name} = {value!r} is not allowed: expected an integer from "
                        f"{v.min:g} to {v.max:g} ({v.description})")
            return None
        try:
            x = float(value)
        except (TypeError, ValueError):
            return f"{name} = {value!r} is not allowed: expected a real number"
        lo, hi = v.min, v.max
        lo_open = v.lo_open
        allowed = v.allowed()
        if name == "hydro_omega":
            lo, hi = self._omega_range
            lo_open = False
            allowed = f"[{lo:g}, {hi:g}] (the hydrodynamic data)"
        if v.causality == "input":
            allowed = "a finite value"
        bad = (math.isnan(x) or math.isinf(x) or x < lo or x > hi or (lo_open and x == lo))
        if bad:
            return f"{name} = {x!r} is not allowed: expected {allowed} {v.unit}".rstrip()
        return None

    def set(self, name: str, value) -> str | None:
        """Set one variable; returns an error message (and keeps the old value) if bad."""
        msg = self.check(name, value)
        if msg is None and self.model is not None:
            var = self.variables[name]
            if var.causality == "parameter" and var.variability == "fixed":
                msg = f"{name} is a fixed parameter: set it before initialisation"
        if msg is not None:
            self.errors[name] = msg
            return msg
        self.errors.pop(name, None)
        var = self.variables[name]
        self.values[name] = {"Boolean": bool, "Integer": int}.get(var.type, float)(value)
        if var.causality == "input" and self._xu is not None:
            self._xu[-_NU + INPUTS.index(name)] = self.values[name]
        if self.model is not None and var.causality == "parameter":
            self._rebuild()  # a tunable changed mid-run: keep the physical state
        return None

    def getter(self, name: str):
        """A fast zero-argument reader of one variable (outputs read the latest step)."""
        if self.variables[name].causality == "output":
            i = self.output_names.index(name)
            return lambda: self.outputs[i]
        return lambda: self.values[name]

    # ------------------------------------------------------------------ model
    def _platform(self) -> Platform:
        pf = {v.field: self.values[n] for n, v in self.variables.items() if v.field}
        base = Platform()
        kw = {f: pf.get(f, getattr(base, f)) for f in
              ("m1", "J1", "J_damper", "Lx", "Lz", "L_mass0", "L_inter0", "zG")}
        kw["column_top_z"] = kw["Lz"] + kw["zG"]
        return Platform(**kw)

    def _make_model(self) -> SemisubModel:
        damper = {n: self.values[n] for n in TUNABLES[self.config]}
        v = self.values
        return SemisubModel(self.config, mass_ratio=v.get("mass_ratio"),
                            omega=v["hydro_omega"],
                            radiation=RADIATION_MODELS[int(v["radiation_model"])],
                            drag=bool(v["viscous_drag"]),
                            mooring=MOORING_MODELS[int(v["mooring_model"])],
                            ballast_compensation=bool(v.get("ballast_compensation", False)),
                            hydro=self.hydro, platform=self._platform(), params=damper)

    def _make_sea(self) -> None:
        """The sea of the wave parameters, its excitation and its kinematics at the drag
        points; raises FloatdampInputError for a sea the data cannot carry."""
        v, pf = self.values, self.model.platform
        self.sea = Sea(int(v["wave_model"]), v["wave_height"], v["wave_period"], v["wave_gamma"],
                       int(v["wave_seed"]), omega_range=self._omega_range,
                       depth=pf.water_depth, g=pf.g)
        self._excitation = self._kinematics = None
        if not self.sea.still:
            self._excitation = WaveExcitation(self.sea, self.hydro.excitation(self.sea.omega, pf))
            drag = self.model.drag_model
            if drag is not None:
                self._kinematics = WaveKinematics(self.sea, drag.strip_points((0.0, 0.0, 0.0)))

    def _wave_load(self, t: float) -> np.ndarray:
        return np.zeros(3) if self._excitation is None else self._excitation.load(t)

    def _elevation(self, t: float) -> float:
        return 0.0 if self.sea is None or self.sea.still else float(self.sea.elevation(t))

    def _substeps(self, step_size: float) -> int:
        if self._excitation is None or step_size <= WAVE_SUBSTEP:
            return 1
        return math.ceil(step_size / WAVE_SUBSTEP - 1e-9)

    def _rebuild(self):
        y = self.full_state()
        try:
            self.model = self._make_model()
        except (FloatdampInputError, ValueError) as exc:
            self.errors["parameters"] = str(exc)
            return
        self._set_full_state(y)

    @property
    def nonlinear(self) -> bool:
        """The nonlinear path: asked for, or needed by drag / MoorDyn / the catenary."""
        return needs_nonlinear_path(self.values["viscous_drag"],
                                    MOORING_MODELS[int(self.values["mooring_model"])],
                                    self.values["nonlinear"])

    @property
    def x(self):
        """Linear: the active state; nonlinear: the full state (2n,)."""
        if self._xu is not None:
            return self._xu[:-_NU].copy()
        return self._x

    @x.setter
    def x(self, value):
        self._x = value
        if value is not None and not self.nonlinear:
            self._xu = np.concatenate([value, self._inputs(), np.zeros(_N_WAVE)])
        else:
            self._xu = None

    def full_state(self) -> np.ndarray:
        """Full physical state ``(q, q')`` (2n,)."""
        if self.nonlinear:
            return np.array(self.x, float)
        return full_state(self.model, self.x)

    def _set_full_state(self, y):
        y = np.asarray(y, float)
        self._out_maps = None
        self._fast = {}
        self.x = y.copy() if self.nonlinear else active_state(self.model, y)
        self._update_outputs(self._inputs())

    def _inputs(self) -> np.ndarray:
        """The FMU inputs (F_surge, F_heave, M_pitch, F_hub) as given (N, N, N m, N)."""
        return np.array([self.values[n] for n in INPUTS])

    def _load(self, inputs, theta1: float) -> np.ndarray:
        """Generalised load about the CG (3,) of the inputs on the exact pose."""
        return inputs[:3] + np.asarray(self.model.platform.hub_load(inputs[3], theta1))

    def _input_map(self) -> np.ndarray:
        """(3, 7) map from the inputs and the wave load to the generalised load, linearised
        about rest."""
        L = np.zeros((3, _NU))
        L[:, :3] = np.eye(3)
        L[:, 3] = self.model.platform.hub_load(1.0, 0.0)
        L[:, len(INPUTS):] = np.eye(3)
        return L

    # ------------------------------------------------------------------ FMI life cycle
    def initialize(self, start_time: float = 0.0) -> str | None:
        """Build the model from the parameters and put the platform at its initial pose."""
        if self.errors:
            return next(iter(self.errors.values()))
        try:
            self.model = self._make_model()
            self._make_sea()
            y0 = self.model.initial_state(self.values["x1_0"], self.values["z1_0"],
                                          self.values["theta1_0"])
        except (FloatdampInputError, ValueError) as exc:
            self.model = None
            return str(exc)
        self.close_mooring()  # the outputs below must not read a former instance's lines
        self.time = float(start_time)
        self.h = 0.01
        if self.values.get("wave_steady_start") and self._excitation is not None:
            y0 = y0 + self._steady_wave_state(self.time)
        self._set_full_state(y0)
        msg = self._start_mooring()
        if msg is None and self.mooring is not None:
            self._update_outputs(self._inputs())  # with the lines' tensions
        return msg

    def steady_wave_amplitudes(self) -> np.ndarray:
        """(N, n_state) complex full-state amplitudes of the linear steady-state response to
        the sea (after :meth:`initialize`): per component ``x_j = (i w_j I - A)^-1 B F_j``,
        the response being ``Re(sum_j x_j e^{i w_j t})``. The linear model is the one about
        rest with the linear mooring only (``SemisubModel.held_load_system``): drag has no
        linear part there, and the nonlinear moorings' stiffness, left out, moves the
        wave-frequency response by about (w_surge / w)^2, under 3 % at the lowest wave
        frequency of a JONSWAP with Tp = 20 s. The native FMUs do the same (``steady_wave_state``)."""
        if self._excitation is None:
            return np.zeros((0, self.model.n_state), complex)
        lin = self.model.held_load_system()
        A, B = lin.state_space()
        eye = np.eye(A.shape[0])
        F = self._excitation._F  # (N, 3): load = Re(F_j e^{i w_j t})
        X = np.array([np.linalg.solve(1j * w * eye - A, B @ f)
                      for w, f in zip(self.sea.omega, F)])
        return np.array([full_state(self.model, x.real) + 1j * full_state(self.model, x.imag)
                         for x in X])

    def steady_wave_response(self, times, amplitudes=None) -> np.ndarray:
        """(len(times), n_state) full state of the linear steady-state response to the sea
        at ``times`` (s): what ``wave_steady_start`` starts from."""
        X = self.steady_wave_amplitudes() if amplitudes is None else amplitudes
        t = np.atleast_1d(np.asarray(times, float))
        if len(X) == 0:
            return np.zeros((len(t), self.model.n_state))
        return (np.exp(1j * np.outer(t, self.sea.omega)) @ X).real

    def _steady_wave_state(self, t: float) -> np.ndarray:
        return self.steady_wave_response([t])[0]

    def _start_mooring(self) -> str | None:
        """A fresh mooring at the current pose (MoorDyn or catenary mooring only)."""
        self.close_mooring()
        self._held = np.zeros(3)
        try:
            self.mooring = new_mooring(self.model)
            if self.mooring is not None:
                y, n = self.full_state(), self.model.n
                self.mooring.initialize(y[:3], y[n:n + 3])
        except Exception as exc:  # MoorDyn reports failures as exceptions of its own
            self.mooring = None
            self.model = None
            name = "MoorDyn" if self.values["mooring_model"] == 2 else "catenary"
            return f"{name} mooring could not be initialised: {exc}"
        return None

    def close_mooring(self):
        if getattr(self, "mooring", None) is not None:
            self.mooring.close()
        self.mooring = None

    def step(self, current_time: float, step_size: float) -> str | None:
        """Advance by ``step_size`` (s) with the inputs held; None on success."""
        fast = self._fast.get(step_size)
        if fast is not None and not self.errors:
            # linear hot path: one matrix-vector product per sub-step gives the new state
            # and outputs
            G, m, n_sub = fast
            h = step_size / n_sub
            xu = self._xu
            start = xu[:m].copy() if n_sub > 1 else None
            for i in range(n_sub):
                if self._excitation is not None:
                    xu[-_N_WAVE:] = self._excitation.load(current_time + (i + 0.5) * h)
                z = G @ xu
                if not math.isfinite(z.sum()):
                    if start is not None:
                        xu[:m] = start  # a rejected step leaves no trace
                    return f"the state became non-finite at t = {current_time:g} s; step rejected"
                xu[:m] = z[:m]
            self.time = current_time + step_size
            self.outputs = self._assemble(z[m:])
            return None
        return self._step(current_time, step_size)

    def _step(self, current_time: float, step_size: float) -> str | None:
        if self.errors:
            return next(iter(self.errors.values()))
        if self.model is None:
            return "doStep before initialisation"
        if not (step_size > 0 and math.isfinite(step_size)):
            return f"communication step size = {step_size!r} is not allowed: expected > 0 s"
        if step_size > MAX_STEP:
            return (f"communication step size = {step_size!r} s is not allowed: expected at "
                    f"most {MAX_STEP:g} s")
        n_sub = self._substeps(step_size)
        h_sub = step_size / n_sub
        inputs = self._inputs()
        if not self.nonlinear:
            Ad, Bd = self.model.linear().discretize(h_sub)
            if self._out_maps is None:
                self._out_maps = self._linear_output_maps()
            Co, Do = self._out_maps
            if len(self._fast) > 32:  # variable step sizes: keep the cache bounded
                self._fast.clear()
            Bd = Bd @ self._input_map()  # the inputs as given, then the wave load
            self._fast[step_size] = (np.block([[Ad, Bd], [Co @ Ad, Co @ Bd + Do]]),
                                     Ad.shape[0], n_sub)
            return self.step(current_time, step_size)
        x0, h0, held0 = self.x, self.h, self._held
        mark = None if self.mooring is None else self.mooring.mark()
        x, h, held = x0, h0, held0
        for i in range(n_sub):
            t = current_time + i * h_sub
            msg, x, h, held = self._nonlinear_substep(x, h, inputs, t, h_sub)
            if msg is None and not np.all(np.isfinite(x)):
                msg = f"the state became non-finite at t = {t:g} s; step rejected"
            if msg is not None:
                if self.mooring is not None:
                    self.mooring.rollback(mark)  # a rejected step leaves no trace
                return msg
        state0 = (self.x, self.h, self.time, self._held, self.outputs)
        self.x, self.h = x, h
        self.time = current_time + step_size
        self._held = held
        try:
            self._update_outputs(inputs)
            bad = not all(math.isfinite(v) for v in self.outputs)
        except (ArithmeticError, np.linalg.LinAlgError, StepFailure,  # overflow, budget
                RuntimeError):  # no catenary reaches the new pose
            bad = True
        if bad:  # no trace of this step either
            self.x, self.h, self.time, self._held, self.outputs = state0
            if self.mooring is not None:
                self.mooring.rollback(mark)
            return (f"an output became non-finite at t = {current_time:g} s; "
                    "step rejected")
        return None

    def _nonlinear_substep(self, x, h, inputs, t: float, dt: float):
        """One (sub-)step of the nonlinear path: (message or None, x, h, held load)."""
        u = self._load(inputs, x[2]) + self._wave_load(t + 0.5 * dt)
        try:
            wv = None if self._kinematics is None else self._kinematics.velocity(t)
            held = held_load(self.model, x, wv)
        except (ArithmeticError, ValueError) as exc:
            return f"the drag load failed at t = {t:g} s: {exc}", x, h, None
        if self.mooring is not None:
            try:
                n = self.model.n
                held = held + self.mooring.step(x[:3], x[n:n + 3], t, dt)
            except Exception as exc:  # MoorDyn or catenary failure: the step is rejected
                return f"mooring step failed at t = {t:g} s: {exc}", x, h, None
        try:
            x, h = nonlinear_step(self.model, x, u + held, dt, h)
        except StepFailure as exc:
            return f"{exc} at t = {t:g} s", x, h, None
        except (ArithmeticError, np.linalg.LinAlgError) as exc:
            return f"the nonlinear integration failed at t = {t:g} s: {exc}", x, h, None
        return None, x, h, held

    # ------------------------------------------------------------------ outputs
    def _output_vector(self, y, u, f_hub: float) -> np.ndarray:
        """Outputs up to hub_velocity, then tower_base_moment, of the nonlinear model."""
        n = self.model.n
        pf = self.model.platform
        qdd = acceleration(self.model, y, u)
        out = list(y[:3]) + list(y[n:n + 3])
        if self.config != "baseline":
            stroke, force = damper_outputs(self.model, y, u, qdd)
            out += list(stroke) + list(force)
        out += pf.hub_motion(y[0], y[2], y[n], y[n + 2])
        out.append(tower_base_moment(pf, y[:3], y[n:n + 3], qdd, f_hub))
        return np.array(out)

    def _tensions(self) -> list[float]:
        """fairlead_tension_1..3 (N) of the lines at the current state."""
        m = self.mooring
        if m is None:
            return [0.0, 0.0, 0.0]
        if int(self.values["mooring_model"]) == 3:
            return m.fairlead_tensions(self.x[:3], self.time)
        return list(m.tensions)

    def _assemble(self, o) -> list[float]:
        """The output list from ``o`` (outputs up to hub_velocity, then the tower-base
        moment; the linear path's without its value at rest g Sx)."""
        moment = o[-1] + (0.0 if self.nonlinear else tower_base_moment_linear(
            self.model.platform, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), 0.0))
        return [*o[:-1].tolist(), self._elevation(self.time), float(moment), *self._tensions()]

    def _update_outputs(self, inputs):
        """Outputs at the current state with the inputs ``inputs`` (as given) and the wave
        load at the current time."""
        wave = self._wave_load(self.time)
        if self.nonlinear:
            u = self._load(inputs, self.x[2]) + self._held + wave
            o = self._output_vector(self.x, u, inputs[3])
        else:
            if self._out_maps is None:
                self._out_maps = self._linear_output_maps()
            Co, Do = self._out_maps
            o = Co @ self.x + Do @ np.concatenate([inputs, wave])
        self.outputs = self._assemble(o)

    def _linear_output_maps(self):
        """Outputs of the linear model as ``Co x + Do u``: the output relations are linear
        in (q, q', q''), and q'' of the linear model is linear in (x, u)."""
        lin = self.model.linear()
        A, B = lin.state_space()
        na = lin.n
        model = self.model

        def outputs_linear(x, u):
            y = full_state(model, x)
            qdd_a = A[na:2 * na] @ x + B[na:2 * na] @ u
            n = model.n
            q, qd = y[:n], y[n:2 * n]
            qdd = np.zeros(n)
            qdd[model.active] = qdd_a
            out = list(q[:3]) + list(qd[:3])
            if model.config != "baseline":
                out += list(model.eom.strokes(q))
                out += list(model.eom.top_forces(q, qd, qdd, model.p))
            # hub motion and tower-base moment linearised; the moment less its rest value
            # and its F_hub term (below)
            pf = model.platform
            hub_surge, hub_velocity, moment = platform_outputs_linear(
                *output_arguments(pf, q, qd, qdd, 0.0))
            out += [hub_surge, hub_velocity,
                    moment - tower_base_moment_linear(pf, np.zeros(3), np.zeros(3), 0.0)]
            return np.array(out, float)

        ns = A.shape[0]  # 2 na + radiation memory
        zero_x, zero_u = np.zeros(ns), np.zeros(3)
        Co = np.column_stack([outputs_linear(e, zero_u) for e in np.eye(ns)])
        Do = np.column_stack([outputs_linear(zero_x, e) for e in np.eye(3)])
        Do = Do @ self._input_map()
        # the thrust's own moment about the tower base (the hub above it)
        pf = self.model.platform
        Do[-1, INPUTS.index("F_hub")] += (tower_base_moment_linear(pf, np.zeros(3), np.zeros(3), 1.0)
                                          - tower_base_moment_linear(pf, np.zeros(3), np.zeros(3), 0.0))
        return Co, Do

    # ------------------------------------------------------------------ FMU state
    def get_state(self) -> dict:
        """The full physical and logical state as JSON-able data (MoorDyn's line state as
        base64 text)."""
        import base64

        moor = None if getattr(self, "mooring", None) is None else base64.b64encode(
            self.mooring.get_state()).decode("ascii")
        return {
            "values": dict(self.values), "errors": dict(self.errors), "time": self.time,
            "h": self.h, "initialized": self.model is not None,
            "y": None if self.model is None else self.full_state().tolist(),
            "mooring": moor, "held": [float(v) for v in self._held],
            "tensions": None if getattr(self, "mooring", None) is None else self._tensions(),
        }

    def set_state(self, state: dict) -> None:
        import base64

        self.values = dict(state["values"])
        self.errors = dict(state["errors"])
        self.time = float(state["time"])
        self.h = float(state["h"])
        if state["initialized"]:
            self.model = self._make_model()
            self._make_sea()
            self._held = np.array(state.get("held", (0.0, 0.0, 0.0)), float)
            self._set_full_state(state["y"])  # outputs with the held load of that state
            held = self._held
            msg = self._start_mooring()
            if msg is not None:
                raise FloatdampInputError("FMU state", "mooring", msg)
            if self.mooring is not None and state.get("mooring"):
                self.mooring.set_state(base64.b64decode(state["mooring"]))
                if state.get("tensions") is not None:  # MoorDyn's of that state
                    self.mooring.tensions = [float(v) for v in state["tensions"]]
            self._held = held  # _start_mooring reset it
            if self.mooring is not None:
                self._update_outputs(self._inputs())  # with the lines' tensions
        else:
            self.close_mooring()
            self.model, self.x = None, None
