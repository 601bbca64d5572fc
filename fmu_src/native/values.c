/* The turbine FMUs' plain variable table: values.h. */
#include <math.h>
#include <stdio.h>

#include "values.h"

const char *values_check(const ValueTable *t, int vr, double v, char *buf, size_t len)
{
    if (t->type[vr] == TYPE_INTEGER) {
        if (!(v >= t->min[vr] && v <= t->max[vr]) || v != floor(v)) {
            snprintf(buf, len, "%s = %.17g is not allowed: expected an integer in [%g, %g]",
                     t->name[vr], v, t->min[vr], t->max[vr]);
            return buf;
        }
        return NULL;
    }
    if (!isfinite(v) || v < t->min[vr] || v > t->max[vr]) {
        snprintf(buf, len, "%s = %.17g is not allowed: expected [%g, %g] %s", t->name[vr], v,
                 t->min[vr], t->max[vr], t->unit[vr]);
        return buf;
    }
    return NULL;
}

void values_reset(const ValueTable *t, double *val, unsigned char *refused)
{
    int i;
    for (i = 0; i < t->n; i++) {
        val[i] = t->start[i];
        refused[i] = 0;
    }
}

int values_first_refused(const ValueTable *t, const unsigned char *refused)
{
    int i;
    for (i = 0; i < t->n; i++) {
        if (refused[i]) {
            return i;
        }
    }
    return -1;
}

void values_get(const double *val, int type, const fmi2ValueReference vr[], size_t nvr,
                void *value)
{
    size_t i;
    for (i = 0; i < nvr; i++) {
        if (type == TYPE_REAL) {
            ((fmi2Real *)value)[i] = val[vr[i]];
        } else {
            ((fmi2Integer *)value)[i] = (fmi2Integer)val[vr[i]];
        }
    }
}

fmi2Status values_set(Frame *f, const ValueTable *t, double *val, unsigned char *refused,
                      int type, const fmi2ValueReference vr[], size_t nvr, const void *value)
{
    fmi2Status status = fmi2OK;
    char buf[320];
    size_t i;
    for (i = 0; i < nvr; i++) {
        int r = (int)vr[i];
        double v = type == TYPE_REAL ? ((const fmi2Real *)value)[i]
                                     : (double)((const fmi2Integer *)value)[i];
        const char *msg;
        if (t->causality[r] == CAUSALITY_FIXED && f->phase == PHASE_STEPPING) {
            if (v != val[r]) {
                status = frame_fail(f, "%s is a fixed parameter: set it before "
                                    "fmi2ExitInitializationMode (the value %.17g is kept)",
                                    t->name[r], val[r]);
            }
            continue;
        }
        msg = values_check(t, r, v, buf, sizeof buf);
        if (msg != NULL) {
            refused[r] = 1;
            status = frame_fail(f, "%s", msg);
            continue;
        }
        val[r] = v;
        refused[r] = 0;
    }
    return status;
}
