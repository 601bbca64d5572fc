"""The coupling schedule of the platform FMUs, declared once: the compiled engine
(``fmu_src/native/semisub_dynamics.c``, its constants generated into each native FMU's
``model.h`` by :mod:`floatdamp.harness.fmus.native`) steps by it, and the Python reference
in ``tests/python_reference`` checks it.

Stepping: the linear model advances exactly by its zero-order-hold discretisation (cached
per step size, so any communication step works); the nonlinear model sub-steps with
adaptive Dormand-Prince to a relative tolerance of 1e-10, or, where its mechanics are
linear (the bare platform), takes the exact
zero-order-hold step of the held loads. Viscous drag and the MoorDyn and catenary moorings
are nonlinear loads, so with any of them the nonlinear path is taken whatever ``nonlinear``
says (:func:`floatdamp.dynamics.model.needs_nonlinear_path`). The mooring is stepped once per
communication step with the pose and rates at the step start, and its load is held over the
step (see :mod:`floatdamp.dynamics.model`).

Waves (``wave_model`` 1 or 2, :mod:`floatdamp.hydrodynamics.waves`): the excitation is taken
at the middle of each (sub-)step and held over it (second order in the step: the relative
error is about (omega h)^2 / 24, 2e-4 at 2 rad/s and h = 0.02 s), and a communication step
longer than :data:`WAVE_SUBSTEP` is split into equal sub-steps no longer than that. With drag
on, the water velocity of the waves at the drag points (still-water positions) at the step
start enters the relative velocity of the held drag. The outputs with a feedthrough of the
load (``damper_force_*``) take, after a step on the linear path, the wave load of its last
sub-step (mid-point), and after initialisation or a restored state the wave load at that time.

Structural loads (outputs after ``wave_elevation``): ``tower_base_moment`` from the body's
accelerations at the output time (:func:`floatdamp.platform.tower_base_moment` on the exact
pose, its linearisation on the linear path); ``fairlead_tension_1..3`` of the lines at the
output time: MoorDyn's after its last step (or build, restore), the catenary's solved at the
current pose, 0 without those moorings.
"""

#: Longest (sub-)step over which the wave excitation is held, s.
WAVE_SUBSTEP = 0.05
#: Longest communication step of the platform FMUs (Python and native), s. Longer steps are
#: refused at once: in waves a step is split into sub-steps of WAVE_SUBSTEP (2000 at the
#: bound: 1-3 s with drag here), and nothing is coupled over a step this long anyway
#: (the platform's natural periods are 17 to 110 s).
MAX_STEP = 100.0
