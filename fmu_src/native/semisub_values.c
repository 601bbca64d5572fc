/*
 * The values of the native Semisub FMUs: each variable's check against its range and the
 * model it makes, and the defaults.
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "semisub.h"

/* ------------------------------------------------------------------ variables */
/* ------------------------------------------------------------------ variables */
const char *check_value(int vr, double v, char *buf, size_t len)
{
    double lo = VAR_MIN[vr], hi = VAR_MAX[vr];
    int lo_open = VAR_LO_OPEN[vr];
    const char *allowed = VAR_ALLOWED[vr];
    char omega_allowed[96];
    if (VAR_TYPE[vr] == TYPE_BOOLEAN) {
        if (v != 0.0 && v != 1.0) {
            snprintf(buf, len, "%s = %.17g is not allowed: expected true or false", VAR_NAME[vr],
                     v);
            return buf;
        }
        return NULL;
    }
    if (VAR_TYPE[vr] == TYPE_INTEGER) {
        if (!(v >= lo && v <= hi) || v != floor(v)) {
            snprintf(buf, len, "%s = %.17g is not allowed: expected %s", VAR_NAME[vr], v, allowed);
            return buf;
        }
        return NULL;
    }
    if (vr == VR_HYDRO_OMEGA) {
        lo = HYD_OMEGA[0];
        hi = HYD_OMEGA[HYD_NW - 1];
        lo_open = 0;
        snprintf(omega_allowed, sizeof omega_allowed, "[%g, %g] (the hydrodynamic data)", lo, hi);
        allowed = omega_allowed;
    }
    if (isnan(v) || isinf(v) || v < lo || v > hi || (lo_open && v == lo)) {
        snprintf(buf, len, "%s = %.17g is not allowed: expected %s %s", VAR_NAME[vr], v,
                 allowed, VAR_UNIT[vr]);
        return buf;
    }
    return NULL;
}

/* One value of a settable variable (the frame has checked its type, causality and phase). */
fmi2Status set_value(Frame *f, fmi2ValueReference vr, double v)
{
    Component *c = (Component *)f->model;
    char buf[320], why[400];
    double out[N_OUT];
    const char *msg;
    State *s = &c->s;
    int caus = VAR_CAUSALITY[vr];
    if (f->phase == PHASE_STEPPING && caus == CAUSALITY_FIXED) {
        if (v == s->k.val[vr]) {
            return fmi2OK; /* re-setting the current value changes nothing */
        }
        return frame_fail(f, "%s is a fixed parameter: set it before fmi2ExitInitializationMode "
                          "(the value %.17g is kept)", VAR_NAME[vr], s->k.val[vr]);
    }
    msg = check_value((int)vr, v, buf, sizeof buf);
    if (msg != NULL) {
        s->k.refused[vr] = 1;
        return frame_fail(f, "%s", msg);
    }
    if (f->phase == PHASE_STEPPING && caus == CAUSALITY_TUNABLE) {
        State *trial = (State *)malloc(sizeof(State));
        int bad;
        if (trial == NULL) {
            return frame_fail(f, "%s: out of memory", VAR_NAME[vr]);
        }
        *trial = *s;
        trial->k.val[vr] = v;
        bad = build_model(trial, why, sizeof why) != 0;
        if (!bad && compute_outputs(trial, f->time, NULL, out) != 0) {
            snprintf(why, sizeof why, "%s would not be finite", bad_output(out));
            bad = 1;
        }
        if (bad) {
            free(trial);
            s->k.refused[vr] = 1;
            return frame_fail(f, "%s = %.17g is refused: %s; the value %.17g is kept",
                              VAR_NAME[vr], v, why, s->k.val[vr]);
        }
        commit_outputs(trial, out);
        trial->k.refused[vr] = 0;
        *s = *trial; /* keeps the physical state */
        free(trial);
        return fmi2OK;
    }
    if (f->phase == PHASE_STEPPING && caus == CAUSALITY_INPUT) {
        double old = s->k.val[vr];
        s->k.val[vr] = v;
        if (compute_outputs(s, f->time, NULL, out) != 0) {
            s->k.val[vr] = old;
            s->k.refused[vr] = 1;
            return frame_fail(f, "%s = %.17g is refused: %s would not be finite; the value "
                              "%.17g is kept", VAR_NAME[vr], v, bad_output(out), old);
        }
        commit_outputs(s, out);
        s->k.refused[vr] = 0;
        return fmi2OK;
    }
    s->k.val[vr] = v;
    s->k.refused[vr] = 0;
    return fmi2OK;
}

int first_refused(const State *s)
{
    int i;
    for (i = 0; i < N_VARS; i++) {
        if (s->k.refused[i]) {
            return i;
        }
    }
    return -1;
}

void set_defaults(State *s)
{
    int i;
    memset(s, 0, sizeof *s);
    for (i = 0; i < N_VARS; i++) {
        s->k.val[i] = VAR_START[i];
    }
    s->k.h = 0.01;
}
