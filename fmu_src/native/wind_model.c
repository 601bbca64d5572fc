/*
 * The Wind model of the native co-simulation FMU (floatdamp), behind the frame every
 * floatdamp FMU shares (frame.c with its FMI layer; the contract is frame.h).
 *
 * Hub-height free-stream wind speed, steady or IEC 61400-1 Kaimal turbulence, the same series
 * as the Python Wind FMU (floatdamp/aero/wind.py, which runs PyConTurb's gen_turb for one
 * point), operation by operation: the Kaimal spectrum 4 tau / (1 + 6 tau f)^(5/3) with
 * tau = L / U (L = 8.1 Lambda_1, Lambda_1 = 0.7 z below 60 m, 42 m above) at f_k = k / T,
 * magnitudes sqrt(S df / 2) without the mean, scaled so that the record's sample standard
 * deviation is TI U exactly; uniform phases from numpy's legacy generator seeded with
 * wind_seed (the Nyquist phase of an even record rounded to 0 or pi); the inverse real DFT;
 * the mean added. Between samples the output is linear in time, and the record repeats.
 * The variable table, hub height and bounds are in "wind_model.h", written by
 * harness/fmus/native_wind.py from floatdamp.aero.wind.
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "frame.h"
#include "kernels.h"
#include "values.h"
#include "wind_model.h"

#ifndef M_PI /* not in strict C99's math.h */
#define M_PI 3.14159265358979323846
#endif

typedef struct {
    double val[N_VARS];
    unsigned char refused[N_VARS]; /* 1: the last value set for this variable was refused */
} WindValues;

typedef struct {
    WindValues v;
    double *samples; /* the turbulent record (NULL: steady wind) */
    long n;
} Wind;

/* ------------------------------------------------------------------ the record */
/* The record of the values in w (w->samples, w->n); 0, or -1 with why. */
static int make_record(Wind *w, char *why, size_t len)
{
    const double U = w->v.val[VR_MEAN_WIND_SPEED], ti = w->v.val[VR_TURBULENCE_INTENSITY];
    const double dt = w->v.val[VR_TIME_STEP], ratio = w->v.val[VR_RECORD_LENGTH] / dt;
    const double z = WIND_HUB_HEIGHT;
    double T, df, tau, sigma, alpha, std_now, *mag2, *X, *y, *mags;
    long nt, nf, k;
    free(w->samples);
    w->samples = NULL;
    w->n = 0;
    if (ti == 0.0) {
        return 0; /* steady */
    }
    if (ratio > WIND_MAX_SAMPLES) {
        snprintf(why, len, "record_length / time_step = %.0f samples is not allowed: "
                 "expected at most 4e6", ratio);
        return -1;
    }
    nt = (long)nearbyint(ratio); /* Python's round: half to even */
    if (nt < 16) {
        snprintf(why, len, "Wind could not generate the turbulence: record_length / "
                 "time_step = %ld samples: need at least 16", nt);
        return -1;
    }
    T = (double)nt * dt;
    nf = nt / 2 + 1;
    df = 1.0 / T; /* freq[1] = 1 / T */
    /* pyconturb.spectral_models.kaimal_spectrum: Lambda_1 by height, L_u = 8.1 Lambda_1 */
    tau = ((0.7 * z * (double)(z < 60.0) + 42.0 * (double)(z >= 60.0)) * 8.1) / U;
    sigma = ti * U;
    mags = (double *)malloc(sizeof(double) * (size_t)nf);
    mag2 = (double *)malloc(sizeof(double) * (size_t)nf);
    X = (double *)calloc(2 * (size_t)nt, sizeof(double));
    y = (double *)malloc(2 * sizeof(double) * (size_t)nt);
    w->samples = (double *)malloc(sizeof(double) * (size_t)nt);
    if (mags == NULL || mag2 == NULL || X == NULL || y == NULL || w->samples == NULL) {
        free(mags); free(mag2); free(X); free(y); free(w->samples);
        w->samples = NULL;
        snprintf(why, len, "%s", "Wind could not generate the turbulence: out of memory");
        return -1;
    }
    for (k = 0; k < nf; k++) { /* pyconturb.magnitudes.spc_to_mag */
        double f = (double)k / T;
        double spec = (4.0 * tau) / pow(1.0 + 6.0 * tau * f, 5.0 / 3.0);
        mags[k] = k == 0 ? 0.0 : sqrt(spec * df / 2.0);
        mag2[k] = mags[k] * mags[k];
    }
    std_now = sqrt((double)nt / (double)(nt - 1) *
                   (2.0 * fd_pairwise_sum(mag2, (int)nf) -
                    (double)((nt + 1) % 2) * mag2[nf - 1]));
    alpha = sigma / std_now;
    fd_mt19937_uniform((uint32_t)w->v.val[VR_WIND_SEED], nf, mag2); /* the phases' draws */
    for (k = 0; k < nf; k++) { /* the one-sided spectrum, mirrored into the full one */
        double m = alpha * mags[k], theta = 2.0 * M_PI * mag2[k];
        double re = m * cos(theta), im = m * sin(theta);
        if (k == nf - 1 && nt % 2 == 0) { /* Nyquist: phase 0 or pi for a real signal */
            re = m * cos(nearbyint(cos(theta)) * M_PI);
            im = 0.0;
        }
        if (k == 0) {
            im = 0.0; /* irfft takes the real part of the mean and the Nyquist terms */
        }
        X[2 * k] = re;
        X[2 * k + 1] = im;
        if (k > 0 && nt - k != k) {
            X[2 * (nt - k)] = re;
            X[2 * (nt - k) + 1] = -im;
        }
    }
    free(mags);
    free(mag2);
    if (fd_inverse_dft(nt, X, y) != 0) {
        free(X); free(y); free(w->samples);
        w->samples = NULL;
        snprintf(why, len, "%s", "Wind could not generate the turbulence: out of memory");
        return -1;
    }
    for (k = 0; k < nt; k++) {
        w->samples[k] = y[2 * k] + U;
    }
    free(X);
    free(y);
    for (k = 0; k < nt; k++) {
        if (!isfinite(w->samples[k])) {
            free(w->samples);
            w->samples = NULL;
            snprintf(why, len, "%s", "Wind could not generate the turbulence: the record is "
                     "not finite");
            return -1;
        }
    }
    w->n = nt;
    return 0;
}

/* WindField.speed: linear between samples, periodic; the mean without turbulence. */
static double speed(const Wind *w, double t)
{
    double x, i, frac, a, b;
    long j;
    if (w->samples == NULL) {
        return w->v.val[VR_MEAN_WIND_SPEED];
    }
    x = t / w->v.val[VR_TIME_STEP];
    i = floor(x);
    frac = x - i;
    i = fmod(i, (double)w->n); /* exact, also where i is beyond any integer type */
    if (i < 0.0) {
        i += (double)w->n;
    }
    j = (long)i;
    a = w->samples[j];
    b = w->samples[(j + 1) % w->n];
    return (1.0 - frac) * a + frac * b;
}

/* ------------------------------------------------------------------ the model contract */
const FrameModel FRAME_MODEL = {
    MODEL_IDENTIFIER, MODEL_GUID, "floatdamp-wind1", N_VARS, VAR_TYPE, VAR_CAUSALITY, VAR_NAME,
    1, N_LOG_CATEGORIES, LOG_CATEGORIES,
    {NULL, NULL, NULL, NULL}}; /* no hooks */

void *model_instantiate(Frame *f, const char *uri, fmi2Boolean visible, fmi2Boolean logging_on)
{
    Wind *w = (Wind *)calloc(1, sizeof(Wind));
    (void)uri; (void)visible; (void)logging_on;
    if (w == NULL) {
        frame_fail(f, "%s", "fmi2Instantiate: out of memory");
        return NULL;
    }
    values_reset(&VALUE_TABLE, w->v.val, w->v.refused);
    return w;
}

void model_free(Frame *f)
{
    Wind *w = (Wind *)f->model;
    free(w->samples);
    free(w);
}

fmi2Status model_exit_initialization(Frame *f)
{
    Wind *w = (Wind *)f->model;
    char why[400];
    int bad = values_first_refused(&VALUE_TABLE, w->v.refused);
    if (bad >= 0) {
        return frame_fail(f, "initialisation failed: %s holds a refused value: set a valid one",
                          VAR_NAME[bad]);
    }
    if (make_record(w, why, sizeof why) != 0) {
        return frame_fail(f, "initialisation failed: %s; the instance stays in initialisation "
                          "mode", why);
    }
    w->v.val[VR_WIND_SPEED] = speed(w, f->time);
    return fmi2OK;
}

fmi2Status model_terminate(Frame *f)
{
    (void)f;
    return fmi2OK;
}

fmi2Status model_reset(Frame *f)
{
    Wind *w = (Wind *)f->model;
    free(w->samples);
    w->samples = NULL;
    w->n = 0;
    values_reset(&VALUE_TABLE, w->v.val, w->v.refused);
    return fmi2OK;
}

fmi2Status model_get(Frame *f, int type, const fmi2ValueReference vr[], size_t nvr, void *value)
{
    values_get(((const Wind *)f->model)->v.val, type, vr, nvr, value);
    return fmi2OK;
}

fmi2Status model_set(Frame *f, int type, const fmi2ValueReference vr[], size_t nvr,
                     const void *value)
{
    Wind *w = (Wind *)f->model;
    fmi2Status status = values_set(f, &VALUE_TABLE, w->v.val, w->v.refused, type, vr, nvr,
                                   value); /* every variable but the output is fixed */
    if (f->phase != PHASE_STEPPING) { /* before initialisation the output is the mean */
        w->v.val[VR_WIND_SPEED] = w->v.val[VR_MEAN_WIND_SPEED];
    }
    return status;
}

fmi2Status model_do_step(Frame *f, double t, double dt, fmi2Boolean no_prior_state)
{
    Wind *w = (Wind *)f->model;
    (void)no_prior_state;
    if (dt > WIND_MAX_STEP) {
        return frame_fail(f, "doStep: communication step size = %g s is not allowed: expected "
                          "at most %g s", dt, WIND_MAX_STEP);
    }
    w->v.val[VR_WIND_SPEED] = speed(w, t + dt);
    return fmi2OK;
}

/* ------------------------------------------------------------------ FMU states */
/* The values only: the record is a function of them, made again on restore. Payload:
 * double val[N_VARS], uint8 refused[N_VARS]. */
#define SER_SIZE (N_VARS * sizeof(double) + N_VARS)

fmi2Status model_get_state(Frame *f, void **data)
{
    WindValues *v = (WindValues *)*data;
    if (v == NULL && (v = (WindValues *)malloc(sizeof(WindValues))) == NULL) {
        return frame_fail(f, "%s", "fmi2GetFMUstate: out of memory");
    }
    *v = ((const Wind *)f->model)->v;
    *data = v;
    return fmi2OK;
}

static int valid_values(const WindValues *v, char *why, size_t len)
{
    char buf[320];
    int i;
    for (i = 0; i < N_VARS; i++) {
        if (v->refused[i] > 1 || (v->refused[i] && VAR_CAUSALITY[i] == CAUSALITY_OUTPUT)) {
            snprintf(why, len, "the refusal flag of %s is not valid", VAR_NAME[i]);
            return -1;
        }
        if (VAR_CAUSALITY[i] == CAUSALITY_OUTPUT ? !isfinite(v->val[i])
                                                 : values_check(&VALUE_TABLE, i, v->val[i], buf, sizeof buf)
                                                       != NULL) {
            snprintf(why, len, "%s = %.17g is not valid", VAR_NAME[i], v->val[i]);
            return -1;
        }
    }
    return 0;
}

fmi2Status model_set_state(Frame *f, void *data, int phase, double time)
{
    Wind *w = (Wind *)f->model, trial;
    char why[400];
    (void)time;
    memset(&trial, 0, sizeof trial);
    trial.v = *(const WindValues *)data;
    if (phase >= PHASE_STEPPING && make_record(&trial, why, sizeof why) != 0) {
        return frame_fail(f, "fmi2SetFMUstate: the FMU state cannot be simulated (%s); the "
                          "instance is unchanged", why);
    }
    free(w->samples);
    *w = trial;
    return fmi2OK;
}

void model_free_state(Frame *f, void *data)
{
    (void)f;
    free(data);
}

fmi2Status model_state_size(Frame *f, void *data, int phase, size_t *size)
{
    (void)f; (void)data; (void)phase;
    *size = SER_SIZE;
    return fmi2OK;
}

fmi2Status model_serialize(Frame *f, void *data, int phase, unsigned char *out, size_t size)
{
    const WindValues *v = (const WindValues *)data;
    (void)f; (void)phase; (void)size;
    memcpy(out, v->val, N_VARS * sizeof(double));
    memcpy(out + N_VARS * sizeof(double), v->refused, N_VARS);
    return fmi2OK;
}

fmi2Status model_deserialize(Frame *f, const unsigned char *in, size_t size, int phase,
                             double time, void **data)
{
    WindValues v, *copy;
    char why[400];
    (void)phase; (void)time;
    if (size != SER_SIZE) {
        return frame_fail(f, "fmi2DeSerializeFMUstate: a payload of %u bytes is not a state of "
                          "%s (expected %u)", (unsigned)size, MODEL_IDENTIFIER,
                          (unsigned)SER_SIZE);
    }
    memcpy(v.val, in, N_VARS * sizeof(double));
    memcpy(v.refused, in + N_VARS * sizeof(double), N_VARS);
    if (valid_values(&v, why, sizeof why) != 0) {
        return frame_fail(f, "fmi2DeSerializeFMUstate: the state is not valid: %s", why);
    }
    if ((copy = (WindValues *)malloc(sizeof v)) == NULL) {
        return frame_fail(f, "%s", "fmi2DeSerializeFMUstate: out of memory");
    }
    *copy = v;
    *data = copy;
    return fmi2OK;
}
