/*
 * A plain variable table for the turbine FMUs' models (wind_model.c, rotor_model.c): every
 * variable a double (Integer ones hold whole numbers), with one flag per variable saying that
 * the last value set for it was refused, so that initialisation and stepping refuse to start
 * from it. The table itself (names, units, types, causalities, ranges, starts) is generated
 * into each model's header (floatdamp.harness.fmus.native.table_header) as VALUE_TABLE.
 */
#ifndef FLOATDAMP_VALUES_H
#define FLOATDAMP_VALUES_H

#include <stddef.h>

#include "frame.h"

typedef struct {
    int n;
    const char *const *name;
    const char *const *unit;
    const int *type;      /* TYPE_REAL or TYPE_INTEGER */
    const int *causality; /* CAUSALITY_FIXED, CAUSALITY_INPUT or CAUSALITY_OUTPUT */
    const double *min, *max, *start;
} ValueTable;

/* NULL if v is allowed for variable vr, else the message (in buf) naming it and its range. */
const char *values_check(const ValueTable *t, int vr, double v, char *buf, size_t len);
/* Every value at its start, no refusal. */
void values_reset(const ValueTable *t, double *val, unsigned char *refused);
/* The first variable holding a refused value, or -1. */
int values_first_refused(const ValueTable *t, const unsigned char *refused);
/* fmi2Get*: vr[] already checked by the frame against the table's types. */
void values_get(const double *val, int type, const fmi2ValueReference vr[], size_t nvr,
                void *value);
/* fmi2Set*: each value checked against its range (a refused one is flagged and logged,
 * the old one kept); a fixed parameter cannot change once stepping. */
fmi2Status values_set(Frame *f, const ValueTable *t, double *val, unsigned char *refused,
                      int type, const fmi2ValueReference vr[], size_t nvr, const void *value);

#endif
