/*
 * The contract between the FMI 2.0 co-simulation frame (fmi2_frame.c) and a model (floatdamp).
 *
 * The frame is written once for every FMU floatdamp compiles (the native Semisub FMUs,
 * semisub_model.c, and the guard in front of pythonfmu's wrapper, pythonfmu_guard.c), in the
 * shape of the Modelica Reference-FMUs: it owns what the standard defines and what every
 * FMU must enforce alike,
 *   - the co-simulation state machine (FMI 2.0.4, section 4.2.4): instantiated ->
 *     initialisation mode -> stepping -> terminated; a call out of order is refused with
 *     fmi2Error and a message and changes nothing (no FMU enters the standard's error state);
 *   - the instances handed out (a freed or made-up pointer is refused without a message;
 *     freed instances stay in a quarantine so that their address is not reused at once);
 *   - logging: fmi2Error, fmi2Discard and fmi2Fatal messages are always delivered, others
 *     only with logging on and their category enabled;
 *   - the value references, types and causalities of every get/set (from the model's table)
 *     and the phases in which a variable may be set;
 *   - the continuity of communication points and a finite, positive step;
 *   - FMU states: the list an instance handed out (only those pointers are used), and the
 *     serialised frame: tag[16], GUID (with its NUL), uint64 payload length, double time,
 *     int32 phase, int32 reserved (0), the model's payload, uint64 FNV-1a hash of everything
 *     before it; truncated, extended, corrupted or foreign bytes are refused before the model
 *     decodes its payload.
 * A model supplies its table (FrameModel) and the functions declared below; it never sees an
 * instance pointer the frame has not checked. Every function returning fmi2Status logs its
 * own refusals with frame_fail.
 */
#ifndef FLOATDAMP_FMI2_FRAME_H
#define FLOATDAMP_FMI2_FRAME_H

#include <stddef.h>

#include "fmi2Functions.h"

/* variable types and causalities of the model's table */
#define TYPE_REAL 0
#define TYPE_INTEGER 1
#define TYPE_BOOLEAN 2
#define TYPE_STRING 3

#define CAUSALITY_FIXED 0   /* fixed parameter: set before fmi2ExitInitializationMode */
#define CAUSALITY_TUNABLE 1 /* tunable parameter */
#define CAUSALITY_INPUT 2
#define CAUSALITY_OUTPUT 3
#define CAUSALITY_OTHER 4   /* local, calculated parameter, constant: never settable */

/* phases of the co-simulation state machine */
#define PHASE_INSTANTIATED 0
#define PHASE_INIT 1
#define PHASE_STEPPING 2 /* the standard's slaveInitialized (stepComplete) */
#define PHASE_TERMINATED 3

typedef struct FrameState FrameState;

/* One instance as the frame holds it; the model's own data is behind `model`. */
typedef struct {
    fmi2CallbackFunctions cb; /* the host's */
    char name[128];           /* instanceName */
    char *resource_dir;       /* fmuResourceLocation as a local folder, or NULL */
    int logging_on;
    unsigned categories;      /* bits of the model's log categories enabled */
    int phase;
    double time;              /* the last communication point, or the start time */
    FrameState *states;       /* FMU states handed out and not freed */
    void *model;
} Frame;

/* What the frame needs to know of a model: its identity and variable table. */
typedef struct {
    const char *identifier;        /* modelIdentifier */
    const char *guid;
    const char *state_tag;         /* 15 characters: the first bytes of a serialised state */
    int n_vars;
    const int *type;               /* TYPE_* per value reference */
    const int *causality;          /* CAUSALITY_* per value reference */
    const char *const *name;       /* variable names */
    int can_state;                 /* canGetAndSetFMUstate */
    int n_categories;              /* the modelDescription's LogCategories, logAll included */
    const char *const *categories;
} FrameModel;

extern const FrameModel FRAME_MODEL;

/* ---------------------------------------------------------------- the frame's services */
void frame_log(Frame *f, fmi2Status status, const char *fmt, ...);
fmi2Status frame_fail(Frame *f, const char *fmt, ...); /* logs an fmi2Error, returns it */

/* ---------------------------------------------------------------- what a model provides */
/* Create the model's data after the frame has checked the type and GUID (f->resource_dir is
 * set; `uri` is the host's fmuResourceLocation). NULL refuses the instance: the model has
 * told the host why with frame_fail. */
void *model_instantiate(Frame *f, const char *uri, fmi2Boolean visible, fmi2Boolean logging_on);
void model_free(Frame *f);
/* Called first in every call on a live instance (fmi2OK to go on). */
fmi2Status model_begin_call(Frame *f, const char *function);

fmi2Status model_setup_experiment(Frame *f, fmi2Boolean tolerance_defined, double tolerance,
                                  double start, fmi2Boolean stop_defined, double stop);
fmi2Status model_enter_initialization(Frame *f);
fmi2Status model_exit_initialization(Frame *f);
fmi2Status model_terminate(Frame *f);
fmi2Status model_reset(Frame *f); /* the frame then sets the phase and time back */

/* vr[0..nvr) are checked against the table: of `type`, and settable in this phase for set. */
fmi2Status model_get(Frame *f, int type, const fmi2ValueReference vr[], size_t nvr, void *value);
fmi2Status model_set(Frame *f, int type, const fmi2ValueReference vr[], size_t nvr,
                     const void *value);
/* t continues f->time, dt > 0 and t + dt finite; the frame moves f->time on fmi2OK/Warning. */
fmi2Status model_do_step(Frame *f, double t, double dt, fmi2Boolean no_prior_state);

/* FMU states: the model's part of one (`*data` NULL: a new one; else replace its content). */
fmi2Status model_get_state(Frame *f, void **data);
/* Restore `data`, saved in `phase` at `time`; the frame sets its phase and time on success. */
fmi2Status model_set_state(Frame *f, void *data, int phase, double time);
void model_free_state(Frame *f, void *data);
fmi2Status model_state_size(Frame *f, void *data, int phase, size_t *size);
fmi2Status model_serialize(Frame *f, void *data, int phase, unsigned char *out, size_t size);
/* The payload of a well-framed state: validate it and make a state of it in *data. */
fmi2Status model_deserialize(Frame *f, const unsigned char *in, size_t size, int phase,
                             double time, void **data);

#endif
