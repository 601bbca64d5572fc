/*
 * The FMI co-simulation frame of floatdamp's compiled FMUs and its contract with a model.
 *
 * The frame is written once for every FMU floatdamp compiles (the native Semisub FMUs,
 * semisub_model.c, and the guard in front of pythonfmu's wrapper, pythonfmu_guard.c), in the
 * shape of the Modelica Reference-FMUs: frame.c owns what every FMU must enforce alike, and
 * a thin layer per standard maps its functions onto it (fmi2_frame.c for FMI 2.0,
 * fmi3_frame.c for FMI 3.0; an FMU is compiled with one of them):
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
#ifndef FLOATDAMP_FRAME_H
#define FLOATDAMP_FRAME_H

#include <stddef.h>

/* The frame and its models speak FMI 2.0's types (fmi2Status, fmi2Boolean, ...); the FMI 3.0
 * layer converts at its edge (the status values are the same numbers). */
#include "fmi2FunctionTypes.h"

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

/* Delivers one message to the host, in the way of the standard the FMU was built for. */
typedef void FrameLogger(const void *host, const char *instance, fmi2Status status,
                         const char *category, const char *message);

/* The host's callbacks, as the FMI layer received them. */
typedef union {
    fmi2CallbackFunctions fmi2;
    struct {
        void *environment;
        void (*log_message)(void); /* fmi3LogMessageCallback, cast back by fmi3_frame.c */
    } fmi3;
} FrameHost;

/* The standard's names of the functions the frame's messages mention. */
#define N_INSTANTIATE 0
#define N_RESET 1
#define N_ENTER_INIT 2
#define N_EXIT_INIT 3
#define N_TERMINATE 4
#define N_DO_STEP 5
typedef struct {
    const char *names[6];
} FrameNames;

/* One instance as the frame holds it; the model's own data is behind `model`. */
typedef struct {
    FrameLogger *logger;      /* NULL: the host takes no messages */
    FrameHost host;
    const FrameNames *names;
    char scratch[256];        /* a message part being composed */
    char name[128];           /* instanceName */
    char *resource_dir;       /* fmuResourceLocation as a local folder, or NULL */
    int logging_on;
    unsigned categories;      /* bits of the model's log categories enabled */
    int phase;
    double time;              /* the last communication point, or the start time */
    FrameState *states;       /* FMU states handed out and not freed */
    void *model;
} Frame;

/* What a model may do at the start of every call, in fmi2SetupExperiment and in
 * fmi2EnterInitializationMode (after the frame's checks); NULL: nothing (fmi2OK). */
typedef struct {
    fmi2Status (*begin_call)(Frame *f, const char *function); /* fmi2OK to go on */
    fmi2Status (*setup_experiment)(Frame *f, fmi2Boolean tolerance_defined, double tolerance,
                                   double start, fmi2Boolean stop_defined, double stop);
    fmi2Status (*enter_initialization)(Frame *f);
    /* The model's state vector into y (y NULL: nothing written); returns its length. For
     * floatdamp_run's callers that record the state, not only the outputs. */
    size_t (*state_vector)(const Frame *f, double *y);
} FrameHooks;

/* What the frame needs to know of a model: its identity, variable table and hooks. */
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
    FrameHooks hooks;
} FrameModel;

extern const FrameModel FRAME_MODEL;

/* ---------------------------------------------------------------- the run entry */
#if defined(_WIN32)
#define FRAME_EXPORT __declspec(dllexport)
#else
#define FRAME_EXPORT __attribute__((visibility("default")))
#endif
/* The engine's entry for in-process callers (floatdamp's core backend, through ctypes): n
 * communication steps of dt from t, each as fmi2DoStep takes it (phase, time and value
 * checks included), at the points t + i dt, recording after each the reals vr[0..nvr) into
 * outputs (n x nvr) and, when states is not NULL, the model's state into states (n x
 * n_state; hooks.state_vector, whose length must be n_state). Returns the steps taken: n, or
 * fewer when a step failed (its message went to the host's logger); -1 when instance is
 * not a live instance in stepping or the arguments are refused (with a message). */
FRAME_EXPORT long floatdamp_run(void *instance, double t, double dt, long n,
                                const fmi2ValueReference *vr, size_t nvr, double *outputs,
                                double *states, size_t n_state);
/* The length of the model's state that floatdamp_run records (0: it records none, or
 * instance is not a live instance). */
FRAME_EXPORT size_t floatdamp_state_length(void *instance);

/* ---------------------------------------------------------------- the frame's services */
void frame_log(Frame *f, fmi2Status status, const char *fmt, ...);
fmi2Status frame_fail(Frame *f, const char *fmt, ...); /* logs an fmi2Error, returns it */
/* The log category of a status: logStatusWarning, ...Discard, ...Error, ...Fatal, logAll. */
const char *frame_category(fmi2Status status);
/* One message to the host as it is, whatever the logging settings (a model filters). */
void frame_deliver(Frame *f, fmi2Status status, const char *category, const char *message);

/* ---------------------------------------------------------------- for the FMI layers */
/* The instance after the checks of the FMU type (cosimulation: 1 if the host asked for
 * co-simulation) and of the GUID or instantiation token; resource_dir: the resources
 * folder as a local path, or NULL; uri: as the host gave it (for the model's messages).
 * NULL with the reason given to the host. */
Frame *frame_instantiate(const char *name, int cosimulation, const char *token,
                         const char *resource_dir, const char *uri, FrameLogger *logger,
                         const FrameHost *host, const FrameNames *names, fmi2Boolean visible,
                         fmi2Boolean logging_on);
/* fmuResourceLocation (a file: URI) as a local folder (malloc'ed), or NULL. */
char *frame_resource_folder(const char *uri);
void frame_free(Frame *f);
/* fmi2OK if f is a live instance the model lets go on; fmi2Error otherwise (no message for
 * a pointer that is not a live instance: its logger may be gone with it). */
fmi2Status frame_enter(Frame *f, const char *function);
fmi2Status frame_set_debug_logging(Frame *f, fmi2Boolean on, size_t n, const char *const *names,
                                   const char *function);
fmi2Status frame_setup_experiment(Frame *f, fmi2Boolean tolerance_defined, double tolerance,
                                  double start, fmi2Boolean stop_defined, double stop,
                                  const char *function);
fmi2Status frame_enter_initialization(Frame *f, const char *function);
fmi2Status frame_exit_initialization(Frame *f, const char *function);
fmi2Status frame_terminate(Frame *f, const char *function);
fmi2Status frame_reset(Frame *f);
/* value: fmi2Real, fmi2Integer, fmi2Boolean or fmi2String as `type` says */
fmi2Status frame_get(Frame *f, int type, const fmi2ValueReference vr[], size_t nvr,
                     void *value, const char *function);
fmi2Status frame_set(Frame *f, int type, const fmi2ValueReference vr[], size_t nvr,
                     const void *value, const char *function);
fmi2Status frame_do_step(Frame *f, double t, double dt, fmi2Boolean no_prior_state);
fmi2Status frame_get_state(Frame *f, void **state, const char *function);
fmi2Status frame_set_state(Frame *f, void *state, const char *function);
fmi2Status frame_free_state(Frame *f, void **state, const char *function);
fmi2Status frame_state_size(Frame *f, void *state, size_t *size, const char *function);
fmi2Status frame_serialize(Frame *f, void *state, unsigned char *bytes, size_t size,
                           const char *function);
fmi2Status frame_deserialize(Frame *f, const unsigned char *bytes, size_t size, void **state,
                             const char *function);

/* ---------------------------------------------------------------- what a model provides */
/* Create the model's data after the frame has checked the type and GUID (f->resource_dir is
 * set; `uri` is the host's fmuResourceLocation). NULL refuses the instance: the model has
 * told the host why with frame_fail. */
void *model_instantiate(Frame *f, const char *uri, fmi2Boolean visible, fmi2Boolean logging_on);
void model_free(Frame *f);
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
