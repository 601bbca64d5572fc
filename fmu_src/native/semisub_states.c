/*
 * FMU states of the native Semisub FMUs: the primary state only (values, pose, radiation
 * memory, held load and MoorDyn's serialised lines), validated field by field before use;
 * the derived model is rebuilt from the values on restore.
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "semisub.h"

/* ------------------------------------------------------------------ FMU states */
/* The payload of a serialised state (native byte order; frame.c frames it with the
 * phase and time): int32 n_vars, int32 ny, int32 md_words (MD_STATE_WORDS or 0), int32 0,
 * double h, double held[3], double val[N_VARS], double y[NY], uint8 refused[N_VARS], then
 * md_words uint64 words of MoorDyn's own state (only for a stepping state with
 * mooring_model = 2). */
#define SER_OFF_DBL (4 * sizeof(int32_t))
#define SER_N_DBL (4 + N_VARS + NY)
#define SER_OFF_REF (SER_OFF_DBL + SER_N_DBL * sizeof(double))
#define SER_OFF_MD (SER_OFF_REF + N_VARS)
#define SER_SIZE_MD (SER_OFF_MD + MD_STATE_WORDS * sizeof(uint64_t))

/* A state carries MoorDyn's lines exactly when it is stepping with mooring_model = 2. */
static int needs_md(const Core *k, int phase)
{
    return phase == PHASE_STEPPING && k->val[VR_MOORING_MODEL] == MOORING_MOORDYN;
}

/* Every field of a primary state in range; 0 or -1 with why. */
static int validate_core(const Core *k, char *why, size_t len)
{
    char buf[320];
    int i, memory, held_possible;
    if (!(k->h > 0.0) || !isfinite(k->h)) {
        snprintf(why, len, "sub-step %g s is not valid", k->h);
        return -1;
    }
    if (!fd_all_finite(k->y, NY)) {
        snprintf(why, len, "%s", "the mechanical state is not finite");
        return -1;
    }
    if (!fd_all_finite(k->held, 3)) {
        snprintf(why, len, "%s", "the held drag and mooring load is not finite");
        return -1;
    }
    for (i = 0; i < N_VARS; i++) {
        if (k->refused[i] > 1 || (k->refused[i] && VAR_CAUSALITY[i] == CAUSALITY_OUTPUT)) {
            snprintf(why, len, "the refusal flag of %s is not valid", VAR_NAME[i]);
            return -1;
        }
        if (VAR_CAUSALITY[i] == CAUSALITY_OUTPUT) {
            if (!isfinite(k->val[i])) {
                snprintf(why, len, "output %s is not finite", VAR_NAME[i]);
                return -1;
            }
        } else if (check_value(i, k->val[i], buf, sizeof buf) != NULL) {
            snprintf(why, len, "%s", buf);
            return -1;
        }
    }
    /* parts a model does not have are empty */
    memory = k->val[VR_RADIATION_MODEL] == RADIATION_CUMMINS;
    held_possible = k->val[VR_VISCOUS_DRAG] != 0.0 || NONLINEAR_MOORING(k->val[VR_MOORING_MODEL]);
    for (i = NS; i < NY; i++) {
        if (!memory && k->y[i] != 0.0) {
            snprintf(why, len, "%s", "radiation memory states without radiation_model = 1");
            return -1;
        }
    }
    if (!held_possible && (k->held[0] != 0.0 || k->held[1] != 0.0 || k->held[2] != 0.0)) {
        snprintf(why, len, "%s", "a held load without viscous drag or a MoorDyn or catenary "
                 "mooring");
        return -1;
    }
    return 0;
}

/* Make a validated primary state of `phase` at `time` (and MoorDyn words md, NULL without
 * MoorDyn) the instance's state, rebuilding the model. The MoorDyn words go into the lines
 * last, when nothing else can fail. */
static fmi2Status restore_core(Frame *f, const Core *k, int phase, double time,
                               const uint64_t *md)
{
    const char *what = "fmi2SetFMUstate";
    Component *c = (Component *)f->model;
    char why[400];
    State *trial;
    Sea *sea = c->sea;
    if (validate_core(k, why, sizeof why) != 0) {
        return frame_fail(f, "%s: the FMU state is not valid (%s); the instance is unchanged",
                          what, why);
    }
    if ((md != NULL) != needs_md(k, phase) ||
        (md != NULL && md_validate(md, why, sizeof why) != 0)) {
        return frame_fail(f, "%s: the FMU state is not valid (%s); the instance is unchanged",
                          what, md != NULL || !needs_md(k, phase)
                                    ? why : "MoorDyn's line state is missing");
    }
    trial = (State *)malloc(sizeof(State));
    if (trial == NULL) {
        return frame_fail(f, "%s: out of memory", what);
    }
    set_defaults(trial);
    trial->k = *k;
    trial->sea = c->sea;
    memcpy(trial->md_tension, &k->val[VR_FAIRLEAD_TENSION_1], sizeof trial->md_tension);
    /* another sea is built aside: the instance keeps its own until the restore succeeds */
    if (phase >= PHASE_STEPPING && !sea_matches(c->sea, k) &&
        (sea = (Sea *)calloc(1, sizeof(Sea))) == NULL) {
        free(trial);
        return frame_fail(f, "%s: out of memory", what);
    }
    if (phase >= PHASE_STEPPING && prepare_stepping(trial, sea, time, why, sizeof why) != 0) {
        free(trial);
        if (sea != c->sea) {
            sea_free(sea);
        }
        return frame_fail(f, "%s: the FMU state cannot be simulated (%s); the instance is "
                          "unchanged", what, why);
    }
    if (md != NULL) {
        unsigned long gen = fdmd_generation(c->md.rt);
        int had = c->md.rt != NULL;
        if (md_static(c, trial, why, sizeof why) != 0 ||
            fdmd_load(c->md.rt, md, why, sizeof why) != 0) {
            free(trial);
            if (sea != c->sea) {
                sea_free(sea);
            }
            if (needs_md(&c->s.k, f->phase) && (!had || fdmd_generation(c->md.rt) != gen)) {
                c->md.broken = 1; /* the instance's own lines were replaced on the way */
                return frame_fail(f, "%s: MoorDyn's lines cannot be restored (%s); the "
                                  "instance keeps its state but must be restored or reset "
                                  "before it steps", what, why);
            }
            return frame_fail(f, "%s: MoorDyn's lines cannot be restored (%s); the instance "
                              "is unchanged", what, why);
        }
    }
    if (md != NULL) {
        c->md.broken = 0;
    }
    if (sea != c->sea) {
        sea_free(c->sea);
        c->sea = sea;
    }
    c->s = *trial;
    c->s.sea = c->sea;
    free(trial);
    return fmi2OK;
}

static Snapshot *new_snapshot(Frame *f)
{
    Snapshot *snap = (Snapshot *)calloc(1, sizeof(Snapshot));
    if (snap == NULL) {
        frame_fail(f, "%s", "FMU state: out of memory");
    }
    return snap;
}

static void free_snapshot(Snapshot *snap)
{
    if (snap != NULL) {
        free(snap->md);
        free(snap);
    }
}

/* The instance's state into a snapshot (MoorDyn's lines serialised when needed). */
fmi2Status model_get_state(Frame *f, void **data)
{
    Component *c = (Component *)f->model;
    Snapshot *snap = (Snapshot *)*data;
    uint64_t *md;
    char why[400] = "";
    if (snap == NULL && (snap = new_snapshot(f)) == NULL) {
        return fmi2Error;
    }
    md = snap->md;
    if (needs_md(&c->s.k, f->phase)) {
        if (c->md.broken || !fdmd_ready(c->md.rt)) {
            snprintf(why, sizeof why, "%s", "the MoorDyn lines were lost after a failed step");
        } else if (md == NULL &&
                   (md = (uint64_t *)malloc(sizeof(uint64_t) * MD_STATE_WORDS)) == NULL) {
            snprintf(why, sizeof why, "%s", "out of memory");
        } else if (fdmd_save(c->md.rt, md, why, sizeof why) == 0) {
            why[0] = '\0';
        } else if (why[0] == '\0') {
            snprintf(why, sizeof why, "%s", "MoorDyn's lines could not be saved");
        }
        if (why[0] != '\0') {
            if (md != snap->md) {
                free(md);
            }
            if (snap != *data) {
                free_snapshot(snap);
            }
            return frame_fail(f, "fmi2GetFMUstate: %s", why);
        }
    } else {
        free(md);
        md = NULL;
    }
    snap->md = md;
    snap->k = c->s.k;
    *data = snap;
    return fmi2OK;
}

fmi2Status model_set_state(Frame *f, void *data, int phase, double time)
{
    const Snapshot *snap = (const Snapshot *)data;
    return restore_core(f, &snap->k, phase, time, snap->md);
}

void model_free_state(Frame *f, void *data)
{
    (void)f;
    free_snapshot((Snapshot *)data);
}

fmi2Status model_state_size(Frame *f, void *data, int phase, size_t *size)
{
    (void)f;
    *size = needs_md(&((const Snapshot *)data)->k, phase) ? SER_SIZE_MD : SER_OFF_MD;
    return fmi2OK;
}

fmi2Status model_serialize(Frame *f, void *data, int phase, unsigned char *out, size_t size)
{
    const Snapshot *snap = (const Snapshot *)data;
    const Core *k = &snap->k;
    int32_t ints[4];
    double dbl[SER_N_DBL];
    (void)f;
    (void)size; /* model_state_size's */
    ints[0] = N_VARS;
    ints[1] = NY;
    ints[2] = needs_md(k, phase) ? MD_STATE_WORDS : 0;
    ints[3] = 0;
    dbl[0] = k->h;
    memcpy(dbl + 1, k->held, sizeof k->held);
    memcpy(dbl + 4, k->val, sizeof k->val);
    memcpy(dbl + 4 + N_VARS, k->y, sizeof k->y);
    memcpy(out, ints, sizeof ints);
    memcpy(out + SER_OFF_DBL, dbl, sizeof dbl);
    memcpy(out + SER_OFF_REF, k->refused, N_VARS);
    if (ints[2] != 0) {
        memcpy(out + SER_OFF_MD, snap->md, MD_STATE_WORDS * sizeof(uint64_t));
    }
    return fmi2OK;
}

fmi2Status model_deserialize(Frame *f, const unsigned char *in, size_t size, int phase,
                             double time, void **data)
{
    Snapshot *snap;
    Core k;
    int32_t ints[4];
    double dbl[SER_N_DBL];
    char why[400];
    uint64_t *md = NULL;
    (void)time;
    if (size != SER_OFF_MD && size != SER_SIZE_MD) {
        return frame_fail(f, "fmi2DeSerializeFMUstate: a payload of %u bytes is not a state of "
                          "%s (expected %u bytes, or %u with MoorDyn's lines)", (unsigned)size,
                          MODEL_IDENTIFIER, (unsigned)SER_OFF_MD, (unsigned)SER_SIZE_MD);
    }
    memcpy(ints, in, sizeof ints);
    if (ints[0] != N_VARS || ints[1] != NY || ints[3] != 0 ||
        ints[2] != (size == SER_SIZE_MD ? MD_STATE_WORDS : 0)) {
        return frame_fail(f, "fmi2DeSerializeFMUstate: layout %d variables, %d states, %d "
                          "MoorDyn words does not match %s (%d, %d, %d)", (int)ints[0],
                          (int)ints[1], (int)ints[2], MODEL_IDENTIFIER, N_VARS, NY,
                          size == SER_SIZE_MD ? MD_STATE_WORDS : 0);
    }
    memset(&k, 0, sizeof k);
    memcpy(dbl, in + SER_OFF_DBL, sizeof dbl);
    k.h = dbl[0];
    memcpy(k.held, dbl + 1, sizeof k.held);
    memcpy(k.val, dbl + 4, sizeof k.val);
    memcpy(k.y, dbl + 4 + N_VARS, sizeof k.y);
    memcpy(k.refused, in + SER_OFF_REF, N_VARS);
    if (validate_core(&k, why, sizeof why) != 0) {
        return frame_fail(f, "fmi2DeSerializeFMUstate: the state is not valid: %s", why);
    }
    if ((size == SER_SIZE_MD) != needs_md(&k, phase)) {
        return frame_fail(f, "fmi2DeSerializeFMUstate: the state is not valid: %s",
                          needs_md(&k, phase) ? "MoorDyn's line state is missing"
                                              : "it carries MoorDyn words its model does not "
                                                "have");
    }
    if (size == SER_SIZE_MD) {
        md = (uint64_t *)malloc(MD_STATE_WORDS * sizeof(uint64_t));
        if (md == NULL) {
            return frame_fail(f, "%s", "fmi2DeSerializeFMUstate: out of memory");
        }
        memcpy(md, in + SER_OFF_MD, MD_STATE_WORDS * sizeof(uint64_t));
        if (md_validate(md, why, sizeof why) != 0) {
            free(md);
            return frame_fail(f, "fmi2DeSerializeFMUstate: the state is not valid: %s", why);
        }
    }
    if ((snap = new_snapshot(f)) == NULL) {
        free(md);
        return fmi2Error;
    }
    snap->k = k;
    snap->md = md;
    *data = snap;
    return fmi2OK;
}
