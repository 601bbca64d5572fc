/*
 * The Rotor5MW model of the native co-simulation FMU (floatdamp), behind the frame every
 * floatdamp FMU shares (frame.c with its FMI layer; the contract is frame.h).
 *
 * The same model as the Python Rotor5MW FMU (floatdamp/aero/rotor.py, whose docstring states
 * the physics and conventions once): the quasi-steady NREL 5 MW rotor from ROSCO's Cp/Ct/Cq
 * surfaces (bilinear, clipped), the rigid drivetrain integrated by RK4 between controller
 * samples, and ROSCO called through the Bladed-style DISCON interface as a sampled-data
 * controller. Each step does the operations of RotorStepper in the same order, so the two
 * FMUs give the same numbers.
 *
 * What Python computes once is data here, written into "rotor_model.h" by
 * harness/fmus/native_rotor.py: the variable table, the turbine's constants, the performance
 * tables, the DISCON.IN settings of the steady operating point, and the parts of the pitch-loop
 * tuning (floatdamp.aero.tuning.tune_pitch_loop) that do not depend on the parameters: the
 * schedule's pitch angles, the fitted plant pole a and gain b, and the floating feedback gain.
 * From omega_pc and zeta_pc this file makes only Kp = (2 zeta omega + a) / b, Ki = omega^2 / b.
 *
 * ROSCO keeps its state in Fortran SAVE variables, so each instance loads a private copy of
 * ROSCO's library (resources/rosco/libdiscon.so, or DISCON.dll on Windows, copied to a
 * temporary file). On Linux the copy is unlinked once mapped and the runtime libraries the
 * wheel's build links against are loaded once per process, by path and globally, so the copy
 * finds them by soname; the Windows DLL links its Fortran runtime statically, and its copy is
 * deleted when it is unloaded. ROSCO prints its banner and warnings to standard output: on
 * Linux its Fortran runtime's writes to descriptor 1 on the thread of a DISCON call are taken
 * into the instance (elsewhere, and where that cannot be set up, every call runs with
 * descriptor 1 sent to a private file; rosco_controller.c), and the text is logged through
 * the FMI logger.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "frame.h"
#include "values.h"
#include "rotor_model.h"
#include "rosco_controller.h"

#ifndef M_PI /* not in strict C99's math.h */
#define M_PI 3.14159265358979323846
#endif

#define OPERATING 0
#define PARKED 1

typedef struct {
    double val[N_VARS];
    unsigned char refused[N_VARS]; /* 1: the last value set for this variable was refused */
    int ready, state;
    double omega, pitch, q_gen, azimuth, t0, dt, v_prev, acc;
    long k;
    Discon *ctl;
} Rotor;

/* ------------------------------------------------------------------ Python's arithmetic */
static double py_mod(double a, double b) /* float % float, b > 0 */
{
    double m = fmod(a, b);
    if (m != 0.0) {
        if ((b < 0.0) != (m < 0.0)) {
            m += b;
        }
    } else {
        m = copysign(0.0, b);
    }
    return m;
}

/* PerformanceTables._locate: index and weight of x on the grid, clipped to its ends */
static void locate(const double *grid, int n, double x, int *i, double *w)
{
    int lo = 0, hi = n;
    if (x <= grid[0]) {
        *i = 0;
        *w = 0.0;
        return;
    }
    if (x >= grid[n - 1]) {
        *i = n - 2;
        *w = 1.0;
        return;
    }
    while (lo < hi) { /* bisect_right */
        int mid = (lo + hi) / 2;
        if (x < grid[mid]) {
            hi = mid;
        } else {
            lo = mid + 1;
        }
    }
    *i = lo - 1 < n - 2 ? lo - 1 : n - 2; /* NaN lands past the end: keep the index valid */
    *w = (x - grid[*i]) / (grid[*i + 1] - grid[*i]);
}

/* PerformanceTables.coefficients, component k (0 Cp, 1 Ct, 2 Cq) */
static double coefficient(double tsr, double pitch, int k)
{
    int i, j;
    double u, w;
    locate(PERF_TSR, N_TSR, tsr, &i, &u);
    locate(PERF_PITCH, N_PITCH, pitch, &j, &w);
    return (1 - u) * ((1 - w) * PERF_TABLE[i][j][k] + w * PERF_TABLE[i][j + 1][k]) +
           u * ((1 - w) * PERF_TABLE[i + 1][j][k] + w * PERF_TABLE[i + 1][j + 1][k]);
}

/* Rotor.torque: aerodynamic torque (N m) */
static double torque(double omega, double pitch, double v)
{
    v = V_MIN > v ? V_MIN : v;
    return 0.5 * RHO_AIR * ROTOR_AREA * ROTOR_RADIUS *
           coefficient(omega * ROTOR_RADIUS / v, pitch, 2) * v * v;
}

/* np.interp(x, xp, fp) of one value (numpy's arr_interp) */
static double interp(double x, const double *xp, const double *fp, int n)
{
    int j = 0;
    if (x < xp[0]) {
        return fp[0];
    }
    if (x > xp[n - 1]) {
        return fp[n - 1];
    }
    while (j < n - 1 && xp[j + 1] <= x) {
        j++;
    }
    if (j == n - 1 || xp[j] == x) {
        return fp[j];
    }
    return (fp[j + 1] - fp[j]) / (xp[j + 1] - xp[j]) * (x - xp[j]) + fp[j];
}

/* rotor.operating_point: steady (omega rad/s, pitch rad, generator torque N m) at wind v */
static void operating_point(double v, int peak_shaving, double *omega_out, double *pitch_out,
                            double *q_out)
{
    const double n = GEARBOX_RATIO;
    double beta_min = FINE_PITCH, om_min, om_rated, omega, q_gen, target, lo, hi;
    int it;
    v = V_MIN > v ? V_MIN : v;
    if (peak_shaving) {
        double ps = interp(v, PS_WIND, PS_PITCH, N_PS);
        beta_min = ps > beta_min ? ps : beta_min;
    }
    om_min = GEN_SPEED_MIN / n;
    om_rated = GEN_SPEED_RATED / n;
    omega = TSR_OPT * v / ROTOR_RADIUS;
    omega = om_min > omega ? om_min : omega;
    omega = om_rated < omega ? om_rated : omega;
    q_gen = torque(omega, beta_min, v) / n;
    *omega_out = omega;
    if (omega < om_rated || q_gen <= RATED_TORQUE) {
        *pitch_out = beta_min;
        *q_out = 0.0 > q_gen ? 0.0 : q_gen;
        return;
    }
    target = RATED_TORQUE * n;
    lo = beta_min;
    hi = PERF_PITCH[N_PITCH - 1];
    *q_out = RATED_TORQUE;
    if (torque(omega, hi, v) > target) {
        *pitch_out = hi;
        return;
    }
    for (it = 0; it < 60; it++) {
        double mid = 0.5 * (lo + hi);
        if (torque(omega, mid, v) > target) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    *pitch_out = 0.5 * (lo + hi);
}

/* ------------------------------------------------------------------ the model */
/* RotorStepper._control: one controller call at t0 + k dt; 0, or -1 with why */
static int control(Frame *f, Rotor *r, int status, char *why, size_t len)
{
    Discon *c = r->ctl;
    const double v_rel = r->val[VR_WIND_SPEED] - r->val[VR_HUB_VELOCITY];
    const double n = GEARBOX_RATIO, p_mech = r->q_gen * n * r->omega;
    float *s = c->swap;
    double pitch, q_gen;
    if (c->finished) {
        snprintf(why, len, "%s", "the ROSCO instance was already finished");
        return -1;
    }
    s[0] = (float)status;
    s[1] = (float)(r->t0 + (double)r->k * r->dt);
    s[2] = (float)r->dt;
    s[3] = s[32] = s[33] = (float)r->pitch; /* records 4, 33, 34: blade pitch angles */
    s[9] = 0.0f;                            /* record 10: pitch position actuator */
    s[13] = (float)p_mech;                  /* record 14: shaft power */
    s[14] = (float)(GENERATOR_EFFICIENCY * p_mech); /* record 15: electrical power */
    s[19] = (float)(n * r->omega);          /* record 20: generator speed */
    s[20] = (float)r->omega;                /* record 21: rotor speed */
    s[22] = (float)r->q_gen;                /* record 23: generator torque */
    s[23] = 0.0f;                           /* record 24: nacelle yaw error */
    s[26] = (float)v_rel;                   /* record 27: hub wind speed */
    s[27] = 0.0f;                           /* record 28: collective pitch control */
    s[36] = 0.0f;                           /* record 37: nacelle heading */
    s[48] = (float)MSG_SIZE;                /* record 49: message buffer size */
    s[49] = (float)(strlen(c->infile) + 1); /* record 50 */
    s[50] = (float)(strlen(c->outname) + 1); /* record 51 */
    s[52] = (float)r->acc;                  /* record 53: tower-top fore-aft acceleration */
    s[53] = 0.0f;                           /* record 54: side-side acceleration */
    s[59] = (float)r->azimuth;              /* record 60 */
    s[60] = 3.0f;                           /* record 61: number of blades */
    s[82] = 0.0f;                           /* record 83: nacelle rotational acceleration */
    if (status == 0 && !discon_inputs_present(c)) {
        snprintf(why, len, "%s", "ROSCO's input files are gone before its first call (removed "
                 "by another process?); calling it would stop the process");
        return -1;
    }
    c->fail = 0;
    discon_call(c);
    c->calls++;
    if (status == 0) {
        remove_inputs(c, 0); /* read; nothing else is written */
    }
    if (c->fail < 0) {
        c->msg[MSG_SIZE - 1] = '\0';
        snprintf(why, len, "ROSCO: %s", c->msg);
        return -1;
    }
    pitch = (double)s[44];
    q_gen = (double)s[46];
    if (!(isfinite(pitch) && isfinite(q_gen))) {
        snprintf(why, len, "ROSCO returned a non-finite command at t = %g s", f->time);
        return -1;
    }
    r->pitch = pitch;
    r->q_gen = q_gen;
    r->k++;
    return 0;
}

/* RotorStepper._integrate: RK4 of J dOmega/dt = Q(Omega) - N Q_gen with the inputs held */
static void integrate(Rotor *r, double h, double v_rel)
{
    const double beta = r->pitch, load = GEARBOX_RATIO * r->q_gen, j = J_DRIVETRAIN;
    const double om = r->omega;
    double k1, k2, k3, k4;
    k1 = (torque(om, beta, v_rel) - load) / j;
    k2 = (torque(om + 0.5 * h * k1, beta, v_rel) - load) / j;
    k3 = (torque(om + 0.5 * h * k2, beta, v_rel) - load) / j;
    k4 = (torque(om + h * k3, beta, v_rel) - load) / j;
    r->omega = om + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    r->azimuth = py_mod(r->azimuth + h * 0.5 * (om + r->omega), 2.0 * M_PI);
}

static void outputs(Rotor *r)
{
    double *val = r->val;
    double thrust = 0.0, p_aero = 0.0; /* feathered: beyond the tables, loads not modelled */
    if (r->state == OPERATING) {       /* Rotor.loads */
        double v = val[VR_WIND_SPEED] - val[VR_HUB_VELOCITY], tsr, q;
        v = V_MIN > v ? V_MIN : v;
        tsr = r->omega * ROTOR_RADIUS / v;
        q = 0.5 * RHO_AIR * ROTOR_AREA * v * v;
        thrust = q * coefficient(tsr, r->pitch, 1);
        p_aero = q * ROTOR_RADIUS * coefficient(tsr, r->pitch, 2) * r->omega;
    }
    val[VR_THRUST] = thrust;
    val[VR_ROTOR_SPEED] = r->omega * RPM;
    val[VR_BLADE_PITCH] = r->pitch * (180.0 / M_PI);
    val[VR_GENERATOR_TORQUE] = r->q_gen;
    val[VR_GENERATOR_POWER] = GENERATOR_EFFICIENCY * r->q_gen * GEARBOX_RATIO * r->omega;
    val[VR_AERO_POWER] = p_aero;
}

static void close_controller(Frame *f, Rotor *r)
{
    r->ready = 0;
    discon_close(f, r->ctl);
    r->ctl = NULL;
}

/* ------------------------------------------------------------------ the model contract */
const FrameModel FRAME_MODEL = {
    MODEL_IDENTIFIER, MODEL_GUID, "floatdamp-rotor", N_VARS, VAR_TYPE, VAR_CAUSALITY, VAR_NAME,
    0, N_LOG_CATEGORIES, LOG_CATEGORIES,
    {NULL, NULL, NULL, NULL}}; /* no hooks */

void *model_instantiate(Frame *f, const char *uri, fmi2Boolean visible, fmi2Boolean logging_on)
{
    Rotor *r = (Rotor *)calloc(1, sizeof(Rotor));
    (void)uri; (void)visible; (void)logging_on;
    if (r == NULL) {
        frame_fail(f, "%s", "fmi2Instantiate: out of memory");
        return NULL;
    }
    values_reset(&VALUE_TABLE, r->val, r->refused);
    return r;
}

void model_free(Frame *f)
{
    Rotor *r = (Rotor *)f->model;
    close_controller(f, r);
    free(r);
}

/* RotorStepper.initialize: ROSCO loaded, the rotor at its operating point, the first call */
fmi2Status model_exit_initialization(Frame *f)
{
    Rotor *r = (Rotor *)f->model;
    double *val = r->val, v_rel;
    char why[1400];
    int bad = values_first_refused(&VALUE_TABLE, r->refused);
    if (bad >= 0) {
        return frame_fail(f, "initialisation failed: %s holds a refused value: set a valid one",
                          VAR_NAME[bad]);
    }
    close_controller(f, r);
    r->state = (int)val[VR_ROTOR_STATE];
    r->dt = val[VR_CONTROLLER_DT];
    if (r->state == OPERATING && (r->ctl = discon_open(f, val, why, sizeof why)) == NULL) {
        return frame_fail(f, "Rotor5MW could not load ROSCO: %s", why);
    }
    r->t0 = f->time;
    v_rel = val[VR_WIND_SPEED] - val[VR_HUB_VELOCITY];
    r->azimuth = 0.0;
    r->k = 0;
    r->v_prev = val[VR_HUB_VELOCITY];
    r->acc = 0.0;
    if (r->state != OPERATING) { /* feathered, no generator torque, ROSCO not called */
        r->omega = r->state == PARKED ? 0.0 : val[VR_INITIAL_ROTOR_SPEED] / RPM;
        r->pitch = FEATHERED;
        r->q_gen = 0.0;
    } else {
        operating_point(v_rel, val[VR_PEAK_SHAVING] != 0.0, &r->omega, &r->pitch, &r->q_gen);
        if (val[VR_INITIAL_ROTOR_SPEED] > 0.0) {
            double q;
            r->omega = val[VR_INITIAL_ROTOR_SPEED] / RPM;
            q = torque(r->omega, r->pitch, v_rel) / GEARBOX_RATIO;
            q = 0.0 > q ? 0.0 : q;
            r->q_gen = RATED_TORQUE < q ? RATED_TORQUE : q;
        }
        bad = control(f, r, 0, why, sizeof why);
        capture_end(f, r->ctl);
        if (bad != 0) {
            close_controller(f, r);
            return frame_fail(f, "%s", why);
        }
    }
    r->ready = 1;
    outputs(r);
    return fmi2OK;
}

fmi2Status model_terminate(Frame *f)
{
    close_controller(f, (Rotor *)f->model);
    return fmi2OK;
}

fmi2Status model_reset(Frame *f)
{
    Rotor *r = (Rotor *)f->model;
    close_controller(f, r);
    memset(r, 0, sizeof *r);
    values_reset(&VALUE_TABLE, r->val, r->refused);
    return fmi2OK;
}

fmi2Status model_get(Frame *f, int type, const fmi2ValueReference vr[], size_t nvr, void *value)
{
    values_get(((const Rotor *)f->model)->val, type, vr, nvr, value);
    return fmi2OK;
}

fmi2Status model_set(Frame *f, int type, const fmi2ValueReference vr[], size_t nvr,
                     const void *value)
{
    Rotor *r = (Rotor *)f->model;
    return values_set(f, &VALUE_TABLE, r->val, r->refused, type, vr, nvr, value);
}

/* RotorStepper.step: advance by dt with the inputs held, ROSCO at its samples */
fmi2Status model_do_step(Frame *f, double t, double dt, fmi2Boolean no_prior_state)
{
    Rotor *r = (Rotor *)f->model;
    const double *val = r->val;
    double v_rel, t_end, eps, saved[4];
    long saved_k;
    char why[1400];
    int bad = values_first_refused(&VALUE_TABLE, r->refused);
    (void)no_prior_state;
    if (!r->ready) {
        return frame_fail(f, "%s", "doStep: Rotor5MW is not initialised (or failed to "
                          "initialise)");
    }
    if (bad >= 0) {
        return frame_fail(f, "doStep: %s holds a refused value: set a valid one",
                          VAR_NAME[bad]);
    }
    if (dt > ROTOR_MAX_STEP) {
        return frame_fail(f, "doStep: communication step size = %g s is not allowed: expected "
                          "> 0 and at most %g s", dt, ROTOR_MAX_STEP);
    }
    v_rel = val[VR_WIND_SPEED] - val[VR_HUB_VELOCITY];
    r->acc = (val[VR_HUB_VELOCITY] - r->v_prev) / dt;
    r->v_prev = val[VR_HUB_VELOCITY];
    if (r->state != OPERATING) { /* no load on the feathered rotor: constant speed */
        r->azimuth = py_mod(r->azimuth + dt * r->omega, 2.0 * M_PI);
        outputs(r);
        return fmi2OK;
    }
    saved[0] = r->omega;
    saved[1] = r->pitch;
    saved[2] = r->q_gen;
    saved[3] = r->azimuth;
    saved_k = r->k;
    t_end = t + dt;
    eps = 1e-9 * (1.0 > fabs(t_end) ? 1.0 : fabs(t_end));
    while (t < t_end - eps) {
        double t_sample = r->t0 + (double)r->k * r->dt, t_next;
        if (t >= t_sample - eps) {
            if (control(f, r, 1, why, sizeof why) != 0) {
                capture_end(f, r->ctl);
                r->omega = saved[0];
                r->pitch = saved[1];
                r->q_gen = saved[2];
                r->azimuth = saved[3];
                r->k = saved_k;
                return frame_fail(f, "doStep: %s (t = %g s); step rejected", why, t);
            }
            t_sample = r->t0 + (double)r->k * r->dt;
        }
        t_next = t_sample < t_end ? t_sample : t_end;
        integrate(r, t_next - t, v_rel);
        t = t_next;
    }
    capture_end(f, r->ctl); /* the host's output back, ROSCO's text logged */
    if (!isfinite(r->omega)) {
        r->omega = saved[0];
        r->pitch = saved[1];
        r->q_gen = saved[2];
        r->azimuth = saved[3];
        r->k = saved_k;
        return frame_fail(f, "doStep: the rotor speed became non-finite at t = %g s; step "
                          "rejected", t_end - dt);
    }
    outputs(r);
    return fmi2OK;
}

/* ------------------------------------------------------------------ FMU states */
/* ROSCO's state is in its library's SAVE variables, out of reach: no FMU states (the frame
 * refuses them, canGetAndSetFMUstate = false). */
fmi2Status model_get_state(Frame *f, void **data)
{
    (void)data;
    return frame_fail(f, "%s", "fmi2GetFMUstate: ROSCO's controller state cannot be saved");
}

fmi2Status model_set_state(Frame *f, void *data, int phase, double time)
{
    (void)data; (void)phase; (void)time;
    return frame_fail(f, "%s", "fmi2SetFMUstate: ROSCO's controller state cannot be restored");
}

void model_free_state(Frame *f, void *data)
{
    (void)f;
    free(data);
}

fmi2Status model_state_size(Frame *f, void *data, int phase, size_t *size)
{
    (void)data; (void)phase; (void)size;
    return frame_fail(f, "%s", "fmi2SerializedFMUstateSize: no FMU states");
}

fmi2Status model_serialize(Frame *f, void *data, int phase, unsigned char *out, size_t size)
{
    (void)data; (void)phase; (void)out; (void)size;
    return frame_fail(f, "%s", "fmi2SerializeFMUstate: no FMU states");
}

fmi2Status model_deserialize(Frame *f, const unsigned char *in, size_t size, int phase,
                             double time, void **data)
{
    (void)in; (void)size; (void)phase; (void)time; (void)data;
    return frame_fail(f, "%s", "fmi2DeSerializeFMUstate: no FMU states");
}
