/*
 * The Semisub model of the native co-simulation FMUs (floatdamp), behind the frame every
 * floatdamp FMU shares (frame.c with its FMI 2.0 or 3.0 layer: life cycle, phases, logging,
 * value-reference and causality checks, FMU-state lists and framing; the contract is
 * frame.h).
 *
 * The model-specific parts (equations of motion generated from the sympy derivation, the
 * variable table, the hydrodynamic coefficient table, the Cummins radiation fit, the
 * Morison drag strips, the MoorDyn coupling layout and the catenary lines' data) are in
 * "model.h", written by `floatdamp build --native` (harness/fmus/native.py) from the Python
 * core, so that no number exists twice. What every configuration shares is here and in one
 * module per physics beside it (semisub.h declares what they give each other):
 * semisub_hydro.c (coefficients, radiation memory), semisub_waves.c (the sea),
 * semisub_drag.c (Morison drag), semisub_mooring.c (catenaries, MoorDyn), with
 * semisub_dynamics.c (the time integration, one communication step of each path),
 * semisub_values.c (the value checks) and semisub_states.c (FMU states):
 *
 *   - the values: their ranges (VAR_MIN/VAR_MAX of model.h), fixed parameters kept after
 *     initialisation, tunable parameters and inputs checked against the model they make
 *     (a value that would make it singular or an output non-finite is refused);
 *   - FMU states that hold only the primary state (values, pose, radiation memory, held
 *     load, and MoorDyn's own serialised line state), validated field by field before use;
 *     the derived model is rebuilt from the values on restore;
 *   - the hydrodynamic coefficients at hydro_omega: monotone cubic (PCHIP: scipy's
 *     PchipInterpolator's coefficients, computed at build), moved to the CG with the rigid-body transformation
 *     and the buoyancy stiffness' geometric term (see floatdamp/hydrodynamics/hydro.py);
 *   - the platform model of floatdamp/dynamics/model.py (SemisubModel) and the coupling
 *     schedule of floatdamp/engine/schedule.py (tests/python_reference/engine.py checks it):
 *       radiation_model = 0: constant A(omega), B(omega);
 *       radiation_model = 1 (Cummins): added mass A_inf, no B, memory states xr with
 *         xr' = Ar xr + Br q_p', load -Cr xr (the fitted state space, moved to the CG);
 *       viscous_drag: Morison drag on the OC4 strips (hydrodynamics/drag.py), evaluated
 *         once per communication step on the exact pose and rates at the step start and
 *         held over the step;
 *       mooring_model = 1: the OC4 linearised stiffness; mooring_model = 2: three MoorDyn
 *         lines coupled at the fairleads (hydrodynamics/mooring.py), stepped once per
 *         communication step with the pose and rates at its start, their load at the
 *         step's end (less the static load at rest) held over the step; mooring_model = 3:
 *         the three lines as quasi-static elastic catenaries (python_reference.mooring.CatenaryMooring,
 *         MAP++'s model, solved in C by Newton's method), their load at the pose at the
 *         step start (less the static load at rest) held over the step;
 *     drag, MoorDyn and the catenary take the nonlinear path;
 *   - the linear model (with the radiation memory when Cummins) advanced exactly (matrix
 *     exponential, Pade 13 with scaling and squaring, zero-order-hold inputs), the
 *     nonlinear model integrated with adaptive Dormand-Prince 5(4) (rtol 1e-10, atol 1e-12
 *     on every state, as tests/python_reference/integrate.py; the Python reference takes the
 *     exact zero-order-hold step instead where the mechanics are linear (its
 *     linear_mechanics: the bare platform), 1e-13 apart; at most MAX_SUBSTEPS sub-steps
 *     per communication step, so one doStep has bounded work), each stage solving the
 *     mass-matrix system by Gaussian elimination with partial pivoting.
 *
 * MoorDyn (moordyn_runtime.c): its library is shipped in binaries/linux64/ and loaded at
 * run time only by instances that use it; the FMU binary itself needs libc and libm only.
 * The coupling is only asked of MoorDyn inside a physical domain: each fairlead at most
 * MD_MAX_REACH from its anchor at the start and the end of a step, at most MD_MAX_SPEED
 * fast (outside it the step or the initialisation is refused; see check_mooring_domain).
 *
 * Robustness: every value, output and state is finite whenever a call returns fmi2OK. A
 * value, step or state that would make the model singular or any output non-finite is
 * refused and the instance keeps its previous state (MoorDyn's lines included). Every
 * non-OK status comes with a log message, delivered even with loggingOn = false (fmi2Error
 * and fmi2Discard are not debug output). The FMU never calls exit(); its only global mutable
 * state is the frame's list of live instances; it prints nothing (MoorDyn's console is
 * silenced while it is created). No
 * communication step is longer than MAX_STEP (refused at once), so one doStep has bounded
 * work.
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "semisub.h"

/* ------------------------------------------------------------------ model */
static double value_or(const State *s, int vr, double fallback)
{
    return vr >= 0 ? s->k.val[vr] : fallback;
}

/* Derive the model from the values; 0 on success, else -1 with the reason in why.
 *
 * The mechanics parameters as model.h packs them (floatdamp.mechanics.ballast): the body's
 * m1, J1, zP and the damper mass from the generated closed form body_parameters, the FMU's
 * values of the other names, the network's damper values; a built-in damper value this
 * network lacks stays 0. */
int build_model(State *s, char *why, size_t len)
{
    const double mu = value_or(s, VR_MASS_RATIO, 0.0);
    double a[N_BODY_ARG], body[N_BODY_RESULT];
    int i;
    for (i = 0; i < N_BODY_ARG; i++) {
        a[i] = BODY_ARG_SCALE[i] * value_or(s, BODY_ARG_VR[i], BODY_ARG_DEF[i]);
    }
    body_parameters(a, body);
    if (!(body[1] > 0.0)) {
        snprintf(why, len, "with ballast_compensation, mass_ratio = %g replaces so much "
                 "ballast that the platform body's pitch inertia %g kg.m2 is not positive",
                 mu, body[1]);
        return -1;
    }
    memset(s->p, 0, sizeof s->p);
    for (i = 0; i < N_BODY_RESULT; i++) {
        s->p[BODY_RESULT_P[i]] = body[i];
    }
    for (i = 0; i < N_PLAIN_PARAM; i++) {
        s->p[PLAIN_PARAM_P[i]] = value_or(s, PLAIN_PARAM_VR[i], PLAIN_PARAM_DEF[i]);
    }
    for (i = 0; i < N_NET_PARAM; i++) { /* the network's own values (model.h) */
        s->p[NET_PARAM_P[i]] = s->k.val[NET_PARAM_VR[i]];
    }
    s->zG = value_or(s, VR_ZG, DEF_ZG);
    s->memory = s->k.val[VR_RADIATION_MODEL] == RADIATION_CUMMINS;
    s->drag = s->k.val[VR_VISCOUS_DRAG] != 0.0;
    s->moordyn = s->k.val[VR_MOORING_MODEL] == MOORING_MOORDYN;
    s->catenary = s->k.val[VR_MOORING_MODEL] == MOORING_CATENARY;
    s->nonlinear = s->k.val[VR_NONLINEAR] != 0.0 || s->drag ||
                   NONLINEAR_MOORING(s->k.val[VR_MOORING_MODEL]);
    if (s->memory && NR == 0) {
        snprintf(why, len, "%s", "radiation_model = 1 (Cummins) needs hydrodynamic data with "
                 "the infinite-frequency added mass and a radiation fit; the data this FMU "
                 "was built with has none");
        return -1;
    }
    hydro_coefficients(s, s->k.val[VR_HYDRO_OMEGA], s->zG, s->k.val[VR_MOORING_MODEL] == MOORING_LINEAR);
    if (s->memory) {
        radiation_memory(s, s->zG);
    }
    s->drag_dz = DRAG_ZG - s->zG;
    s->cat_have = 0; /* the fairleads below may have moved */
    for (i = 0; i < MD_NLINES; i++) { /* mooring._body_offsets: fairleads - (0, 0, zG) */
        s->md_off[i][0] = MD_FAIRLEAD[i][0] - 0.0;
        s->md_off[i][1] = MD_FAIRLEAD[i][1] - 0.0;
        s->md_off[i][2] = MD_FAIRLEAD[i][2] - s->zG;
    }
    if (s->catenary) {
        static const double rest[3] = {0.0, 0.0, 0.0};
        if (catenary_total(s, rest, 0.0, s->cat_static, NULL, why, len) != 0) {
            return -1;
        }
    }
    s->n_act = (mu > 0.0) ? N : 3;
    for (i = 0; i < s->n_act; i++) {
        s->act[i] = i;
    }
    s->nx = 2 * s->n_act + (s->memory ? NR : 0);
    s->n_cache = 0;
    s->next_cache = 0;
    if (!fd_all_finite(s->p, EOM_N_PARAM) || !fd_all_finite(s->Ah, 9) ||
        !fd_all_finite(s->Bh, 9) || !fd_all_finite(s->Kh, 9) || !fd_all_finite(s->Br, NRX * 3) ||
        !fd_all_finite(s->Cr, 3 * NRX)) {
        snprintf(why, len, "%s", "the model parameters overflow (mass_ratio * m1 or the "
                                 "hydrodynamic matrices are not finite)");
        return -1;
    }
    if (linear_state_space(s, s->Alin, s->Blin) != 0) {
        snprintf(why, len, "the mass matrix is singular or the model matrices overflow for "
                 "these parameters (m1 = %g kg, mass_ratio = %g, J1 = %g kg.m2, "
                 "J_damper = %g kg.m2)", value_or(s, VR_M1, DEF_M1), mu,
                 value_or(s, VR_J1, DEF_J1), value_or(s, VR_J_DAMPER, DEF_J_DAMPER));
        return -1;
    }
    return 0;
}

/* The outputs at the current state and inputs into out[N_OUT]; 0 if all are finite. The
 * nonlinear model's loads use the current pose plus the load held over the last step; its
 * hub motion is exact, the linear one's linearised (x1 + Zh theta1), as
 * PlatformStepper._output_vector / _linear_output_maps. The wave load in the loads: wave,
 * or when NULL the sea's at time (PlatformStepper._update_outputs; its linear hot path
 * gives the one held over the last sub-step, which doStep passes); the elevation output is
 * the sea's at the origin at time. */
int compute_outputs(State *s, double time, const double *wave, double *out)
{
    double u[NU], qdd[N], stroke[3], force[3], wl[3];
    const double *q = s->k.y, *qd = s->k.y + N;
    int i, j;
    platform_load(s, s->nonlinear ? q[2] : 0.0, u);
    if (wave == NULL) {
        wave_load(s->sea, time, wl);
        wave = wl;
    }
    if (s->nonlinear) {
        for (i = 0; i < NU; i++) {
            u[i] = u[i] + s->k.held[i] + wave[i];
        }
        if (accelerations(s, s->k.y, u, qdd) != 0) {
            return -1;
        }
    } else {
        const double *A = s->Alin, *B = s->Blin;
        double x[NY];
        int na = s->n_act, ns = s->nx;
        linear_from_full(s, s->k.y, x);
        memset(qdd, 0, sizeof qdd);
        for (i = 0; i < NU; i++) {
            u[i] = u[i] + wave[i];
        }
        for (i = 0; i < na; i++) {
            double acc = 0.0;
            for (j = 0; j < ns; j++) {
                acc += A[(na + i) * ns + j] * x[j];
            }
            for (j = 0; j < NU; j++) {
                acc += B[(na + i) * NU + j] * u[j];
            }
            qdd[s->act[i]] = acc;
        }
    }
    out[VR_SURGE - VR_OUT0] = q[0];
    out[VR_HEAVE - VR_OUT0] = q[1];
    out[VR_PITCH - VR_OUT0] = q[2];
    out[VR_SURGE_VELOCITY - VR_OUT0] = qd[0];
    out[VR_HEAVE_VELOCITY - VR_OUT0] = qd[1];
    out[VR_PITCH_VELOCITY - VR_OUT0] = qd[2];
    if (VR_STROKE_2 >= 0) {
        eom_strokes(q, stroke);
        eom_top_forces(q, qd, qdd, s->p, force);
        for (i = 0; i < 3; i++) {
            out[VR_STROKE_2 - VR_OUT0 + i] = stroke[i];
            out[VR_DAMPER_FORCE_2 - VR_OUT0 + i] = force[i];
        }
    }
    { /* hub motion and tower-base moment: floatdamp.mechanics.outputs, generated */
        const double a[16] = {q[0], q[1], q[2], qd[0], qd[1], qd[2], qdd[0], qdd[1], qdd[2],
                              s->k.val[VR_F_HUB], hub_lever(s),
                              TWR_BASE_HEIGHT - value_or(s, VR_ZG, DEF_ZG), HYD_G, TWR_SX,
                              TWR_SZ, TWR_JB};
        double o[3];
        if (s->nonlinear) {
            platform_outputs(a, o);
        } else {
            platform_outputs_linear(a, o);
        }
        out[VR_HUB_SURGE - VR_OUT0] = o[0];
        out[VR_HUB_VELOCITY - VR_OUT0] = o[1];
        out[VR_TOWER_BASE_MOMENT - VR_OUT0] = o[2];
    }
    out[VR_WAVE_ELEVATION - VR_OUT0] = wave_elevation(s->sea, time);
    /* fairlead tensions: MoorDyn's of its last step, the catenary's at this pose, else 0 */
    for (i = 0; i < MD_NLINES; i++) {
        out[VR_FAIRLEAD_TENSION_1 - VR_OUT0 + i] = s->moordyn ? s->md_tension[i] : 0.0;
    }
    if (s->catenary) {
        double mo[3], tension[MD_NLINES];
        char why[320];
        if (catenary_total(s, q, time, mo, tension, why, sizeof why) != 0) {
            out[VR_FAIRLEAD_TENSION_1 - VR_OUT0] = NAN; /* no catenary reaches this pose */
        } else {
            for (i = 0; i < MD_NLINES; i++) {
                out[VR_FAIRLEAD_TENSION_1 - VR_OUT0 + i] = tension[i];
            }
        }
    }
    return fd_all_finite(out, N_OUT) ? 0 : -1;
}

/* Name of the first non-finite output, for messages. */
const char *bad_output(const double *out)
{
    int i;
    for (i = 0; i < N_OUT; i++) {
        if (!isfinite(out[i])) {
            return VAR_NAME[VR_OUT0 + i];
        }
    }
    return "an acceleration";
}

void commit_outputs(State *s, const double *out)
{
    memcpy(&s->k.val[VR_OUT0], out, sizeof(double) * N_OUT);
}

/* Build the model of an initialised state at `time` and its sea (into sea, unless it holds
 * it already) and check its outputs; 0 or -1 with why. */
int prepare_stepping(State *s, Sea *sea, double time, char *why, size_t len)
{
    double out[N_OUT];
    if (build_model(s, why, len) != 0) {
        return -1;
    }
    if (!sea_matches(sea, &s->k) && sea_build(sea, s, why, len) != 0) {
        return -1;
    }
    s->sea = sea;
    if (compute_outputs(s, time, NULL, out) != 0) {
        snprintf(why, len, "%s is not finite at the initial state for these parameters",
                 bad_output(out));
        return -1;
    }
    commit_outputs(s, out);
    return 0;
}

/* ------------------------------------------------------------------ the model contract */
/* The full state (q, q', xr) for floatdamp_run's callers: the core backend's trajectories. */
static size_t state_vector(const Frame *f, double *y)
{
    if (y != NULL) {
        memcpy(y, ((const Component *)f->model)->s.k.y, sizeof(double) * NY);
    }
    return NY;
}

const FrameModel FRAME_MODEL = {
    MODEL_IDENTIFIER, MODEL_GUID, "floatdamp-fmus3", N_VARS, VAR_TYPE, VAR_CAUSALITY, VAR_NAME,
    1, N_LOG_CATEGORIES, LOG_CATEGORIES,
    {NULL, NULL, NULL, state_vector}};

void *model_instantiate(Frame *f, const char *uri, fmi2Boolean visible, fmi2Boolean logging_on)
{
    Component *c;
    (void)uri; /* without a local resources folder, MoorDyn's input is looked for next to
                * the binary */
    (void)visible;
    (void)logging_on;
    c = (Component *)calloc(1, sizeof(Component));
    if (c == NULL || (c->sea = (Sea *)calloc(1, sizeof(Sea))) == NULL) {
        free(c);
        frame_fail(f, "%s", "fmi2Instantiate: out of memory");
        return NULL;
    }
    c->frame = f;
    set_defaults(&c->s);
    return c;
}

void model_free(Frame *f)
{
    Component *c = (Component *)f->model;
    fdmd_close(c->md.rt); /* MoorDyn's system, library and private directory */
    free(c->md.state0);
    free(c->md.undo);
    sea_free(c->sea);
    free(c);
}

fmi2Status model_exit_initialization(Frame *f)
{
    Component *c = (Component *)f->model;
    State *s = &c->s;
    char why[400];
    int bad = first_refused(s);
    if (bad >= 0) {
        return frame_fail(f, "initialisation failed: %s holds a refused value: set a valid one",
                          VAR_NAME[bad]);
    }
    memset(s->k.y, 0, sizeof s->k.y);
    memset(s->k.held, 0, sizeof s->k.held);
    s->k.y[0] = s->k.val[VR_X1_0];
    s->k.y[1] = s->k.val[VR_Z1_0];
    s->k.y[2] = s->k.val[VR_THETA1_0];
    s->k.h = 0.01;
    memset(s->md_tension, 0, sizeof s->md_tension);
    if (prepare_stepping(s, c->sea, f->time, why, sizeof why) != 0) {
        return frame_fail(f, "initialisation failed: %s; the instance stays in initialisation "
                          "mode", why);
    }
    if (s->k.val[VR_WAVE_STEADY_START] != 0.0 && s->sea != NULL && s->sea->n > 0) {
        double out[N_OUT];
        if (steady_wave_state(s, s->sea, f->time, s->k.y) != 0) {
            return frame_fail(f, "initialisation failed: wave_steady_start: the linear model's "
                              "response to the sea could not be solved; the instance stays in "
                              "initialisation mode");
        }
        if (compute_outputs(s, f->time, NULL, out) != 0) {
            return frame_fail(f, "initialisation failed: %s is not finite at the initial "
                              "state; the instance stays in initialisation mode",
                              bad_output(out));
        }
        commit_outputs(s, out);
    }
    if ((s->moordyn && md_start(c, s, s->md_tension, why, sizeof why) != 0) ||
        (s->catenary && catenary_start(s, why, sizeof why) != 0)) {
        return frame_fail(f, "initialisation failed: %s; the instance stays in initialisation "
                          "mode", why);
    }
    if (s->moordyn) { /* the outputs again, with the lines' tensions */
        double out[N_OUT];
        if (compute_outputs(s, f->time, NULL, out) != 0) {
            return frame_fail(f, "initialisation failed: %s is not finite at the initial "
                              "state; the instance stays in initialisation mode",
                              bad_output(out));
        }
        commit_outputs(s, out);
    }
    return fmi2OK;
}

fmi2Status model_terminate(Frame *f)
{
    (void)f;
    return fmi2OK;
}

fmi2Status model_reset(Frame *f)
{
    set_defaults(&((Component *)f->model)->s);
    return fmi2OK;
}

fmi2Status model_get(Frame *f, int type, const fmi2ValueReference vr[], size_t nvr, void *value)
{
    const double *val = ((Component *)f->model)->s.k.val;
    size_t i;
    for (i = 0; i < nvr; i++) {
        double v = val[vr[i]];
        if (type == TYPE_REAL) {
            ((fmi2Real *)value)[i] = v;
        } else if (type == TYPE_INTEGER) {
            ((fmi2Integer *)value)[i] = (fmi2Integer)v;
        } else {
            ((fmi2Boolean *)value)[i] = v != 0.0 ? fmi2True : fmi2False;
        }
    }
    return fmi2OK;
}

fmi2Status model_set(Frame *f, int type, const fmi2ValueReference vr[], size_t nvr,
                     const void *value)
{
    fmi2Status status = fmi2OK;
    size_t i;
    for (i = 0; i < nvr; i++) {
        double v = type == TYPE_REAL ? ((const fmi2Real *)value)[i]
                 : type == TYPE_INTEGER ? (double)((const fmi2Integer *)value)[i]
                 : ((const fmi2Boolean *)value)[i] ? 1.0 : 0.0;
        if (set_value(f, vr[i], v) != fmi2OK) {
            status = fmi2Error;
        }
    }
    return status;
}

fmi2Status model_do_step(Frame *f, double t, double dt, fmi2Boolean no_prior_state)
{
    Component *c = (Component *)f->model;
    State *s = &c->s;
    double saved[NY], saved_held[3], out[N_OUT], saved_h, wl[3];
    double saved_tension[MD_NLINES];
    char why[520];
    int bad, moved = 0;
    long n_sub;
    (void)no_prior_state;
    bad = first_refused(s);
    if (bad >= 0) {
        return frame_fail(f, "doStep refused: %s holds a refused value: set a valid one",
                          VAR_NAME[bad]);
    }
    if (dt > MAX_STEP) {
        return frame_fail(f, "doStep: communication step size = %g s is not allowed: expected at "
                          "most %g s", dt, MAX_STEP);
    }
    n_sub = wave_substeps(s->sea, dt);
    if (n_sub == 0) {
        return frame_fail(f, "doStep: communication step size = %g s is not allowed with "
                          "waves: expected at most %g s (%d sub-steps of %g s)", dt,
                          MAX_SUBSTEPS * WAVE_SUBSTEP, MAX_SUBSTEPS, WAVE_SUBSTEP);
    }
    memcpy(saved, s->k.y, sizeof saved);
    memcpy(saved_held, s->k.held, sizeof saved_held);
    memcpy(saved_tension, s->md_tension, sizeof saved_tension);
    saved_h = s->k.h;
    if (s->nonlinear) {
        if (s->moordyn && n_sub > 1) { /* several MoorDyn steps: keep the lines to go back */
            if (c->md.undo == NULL &&
                (c->md.undo = (uint64_t *)malloc(sizeof(uint64_t) * MD_STATE_WORDS)) == NULL) {
                return frame_fail(f, "%s", "doStep: out of memory");
            }
            if (c->md.broken || !fdmd_ready(c->md.rt) ||
                fdmd_save(c->md.rt, c->md.undo, why, sizeof why) != 0) {
                return frame_fail(f, "mooring step failed at t = %g s with step %g s: %s; step "
                                  "rejected", t, dt, c->md.broken || !fdmd_ready(c->md.rt)
                                  ? "the MoorDyn lines were lost after a failed step: restore "
                                    "an FMU state or reset" : why);
            }
        }
        bad = nonlinear_advance(c, t, dt, n_sub, &moved, why, sizeof why) != 0 ? 3
            : !fd_all_finite(s->k.y, NY) ? 1 : compute_outputs(s, t + dt, NULL, out) != 0 ? 2 : 0;
    } else if (linear_advance(s, t, dt, n_sub, wl) != 0) {
        return frame_fail(f, "the zero-order-hold discretisation overflows for step %g s at "
                          "t = %g s; step rejected", dt / (double)n_sub, t);
    } else { /* the outputs with the wave load of the last sub-step */
        bad = !fd_all_finite(s->k.y, NY) ? 1 : compute_outputs(s, t + dt, wl, out) != 0 ? 2 : 0;
    }
    if (bad) {
        memcpy(s->k.y, saved, sizeof saved);
        memcpy(s->k.held, saved_held, sizeof saved_held);
        memcpy(s->md_tension, saved_tension, sizeof saved_tension);
        s->k.h = saved_h;
        undo_mooring(c, moved, n_sub);
        if (bad == 3) {
            return frame_fail(f, "%s", why);
        }
        return frame_fail(f, "%s became non-finite at t = %g s with step %g s; step rejected",
                          bad == 1 ? "the state" : bad_output(out), t, dt);
    }
    commit_outputs(s, out);
    return fmi2OK;
}
