/*
 * The mooring lines of the native Semisub FMUs: the fairleads' kinematics, the quasi-static
 * catenaries and MoorDyn per instance (floatdamp/hydrodynamics/mooring.py).
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "semisub.h"

/* ------------------------------------------------------------------ fairleads */
/* Fairlead positions x, velocities xd (MD_NDOF, the MoorDyn coupled points in the order of
 * the input) and levers (X', Z') from the CG, on the exact planar pose (fd_pose_points). */
static void fairleads(const State *s, const double *q, const double *qd, double *x,
                      double *xd, double (*lev)[2])
{
    fd_pose_points(MD_NLINES, (const double(*)[3])s->md_off, s->zG, q, qd, x, xd, lev[0]);
}

/* The mooring domain (native FMU only; the Python core does not check it): MoorDyn is
 * asked to move a fairlead only from and to points at most MD_MAX_REACH from its anchor
 * (twice the unstretched line length: a line stretched by 100 %, far beyond any chain's
 * strength) at speeds up to MD_MAX_SPEED. Inside it MoorDyn's explicit integration stays
 * stable at its own time step (floatdamp.hydrodynamics.mooring.default_moordyn_dt);
 * outside it the lumped-mass model means nothing and its arithmetic can overflow. */
static const char *check_mooring_domain(const double *x, const double *xd, double dt)
{
    int i, j;
    if (!fd_all_finite(x, MD_NDOF) || !fd_all_finite(xd, MD_NDOF)) {
        return "a fairlead position or velocity is not finite";
    }
    for (i = 0; i < MD_NLINES; i++) {
        double d0 = 0.0, d1 = 0.0, v = 0.0;
        for (j = 0; j < 3; j++) {
            double a = x[3 * i + j] - MD_ANCHOR[i][j], b = a + xd[3 * i + j] * dt;
            d0 += a * a;
            d1 += b * b;
            v += xd[3 * i + j] * xd[3 * i + j];
        }
        if (!(sqrt(d0) <= MD_MAX_REACH) || !(sqrt(d1) <= MD_MAX_REACH)) {
            return "a fairlead would be farther from its anchor than twice the line length";
        }
        if (!(sqrt(v) <= MD_MAX_SPEED)) {
            return "a fairlead would move faster than the mooring model allows";
        }
    }
    return NULL;
}

/* ------------------------------------------------------------------ quasi-static catenary */
/* mooring_model = 3: python_reference.mooring.CatenaryMooring, operation by
 * operation. Each line an elastic catenary with frictionless seabed contact, solved by
 * Newton's method from its tensions at rest; the load at the pose at the start of a step,
 * less its value at rest, held over the step. */

/* The OC4 lines (mooring.OC4_MOORING, as model.h gives them). */
static const FdCatenaryLine CATENARY_LINE = {CAT_L, CAT_W, CAT_EA, CAT_TOL, CAT_MAX_ITER};

/* CatenaryMooring._lines: the lines' load about the CG at pose q (not less the static
 * load) into out and, unless NULL, each line's fairlead tension sqrt(H^2 + V^2) (N) into
 * tension; 0, or -1 with why. */
int catenary_total(State *s, const double *q, double t, double *out, double *tension,
                   char *why, size_t len)
{
    static const double zero[3] = {0.0, 0.0, 0.0};
    double x[MD_NDOF], xd[MD_NDOF], f[MD_NDOF], lev[MD_NLINES][2], start[MD_NLINES][2];
    const char *dom;
    int bad;
    if (!(s->cat_have && memcmp(s->cat_q, q, sizeof s->cat_q) == 0)) { /* a new pose */
        fairleads(s, q, zero, x, xd, lev);
        dom = check_mooring_domain(x, xd, 0.0);
        if (dom != NULL) {
            snprintf(why, len, "mooring domain at t = %g s: %s", t, dom);
            return -1;
        }
        memcpy(start, CAT_REST, sizeof start); /* every pose from the tensions at rest */
        bad = fd_catenary_spread(&CATENARY_LINE, MD_NLINES, MD_ANCHOR, x, start, f,
                                 s->cat_tension);
        if (bad != 0) {
            s->cat_have = 0;
            snprintf(why, len, "mooring at t = %g s: no catenary of line %d reaches its "
                     "fairlead", t, bad);
            return -1;
        }
        fd_moment_sum(MD_NLINES, lev[0], f, s->cat_load);
        memcpy(s->cat_q, q, sizeof s->cat_q);
        s->cat_have = 1;
    }
    memcpy(out, s->cat_load, sizeof s->cat_load);
    if (tension != NULL) {
        memcpy(tension, s->cat_tension, sizeof s->cat_tension);
    }
    return 0;
}

/* CatenaryMooring.step: the load at the state's pose less the static load into mo. */
int catenary_load(State *s, double t, double *mo, char *why, size_t len)
{
    int i;
    if (catenary_total(s, s->k.y, t, mo, NULL, why, len) != 0) {
        return -1;
    }
    for (i = 0; i < 3; i++) {
        mo[i] = mo[i] - s->cat_static[i];
    }
    return 0;
}

/* CatenaryMooring.initialize: the initial pose must be one the lines reach. */
int catenary_start(State *s, char *why, size_t len)
{
    double mo[3];
    char inner[320];
    if (catenary_load(s, 0.0, mo, inner, sizeof inner) != 0) {
        snprintf(why, len, "catenary mooring could not be initialised: %s", inner);
        return -1;
    }
    return 0;
}

/* ------------------------------------------------------------------ MoorDyn per instance */
/* The library and the private directory, loaded on first use. */
static int md_open(Component *c, char *why, size_t len)
{
    FdMoorDynConfig cfg;
    if (c->md.rt != NULL) {
        return 0;
    }
    if (c->md.state0 == NULL) {
        c->md.state0 = (uint64_t *)malloc(sizeof(uint64_t) * MD_STATE_WORDS);
        if (c->md.state0 == NULL) {
            snprintf(why, len, "%s", "MoorDyn: out of memory");
            return -1;
        }
    }
    cfg.lib_file = MD_LIB_FILE;
    cfg.input_file = MD_INPUT_FILE;
    cfg.resource_dir = c->frame->resource_dir;
    cfg.n_dof = MD_NDOF;
    cfg.state_words = MD_STATE_WORDS;
    cfg.node_max_distance = MD_NODE_MAX_DISTANCE;
    cfg.node_max_speed = MD_NODE_MAX_SPEED;
    c->md.rt = fdmd_open(&cfg, why, len);
    return c->md.rt != NULL ? 0 : -1;
}

/* MoorDyn words of an FMU state: the layout known at build time (MD_COUNT_*), every real
 * finite and at most MD_REAL_MAX in magnitude. */
int md_validate(const uint64_t *words, char *why, size_t len)
{
    return fdmd_validate(words, MD_STATE_WORDS, MD_COUNT_POS, MD_COUNT_VAL, MD_N_COUNTS,
                         MD_REAL_MAX, why, len);
}

/* Each line's fairlead tension (N): the magnitude of its force f on its coupled point
 * (python_reference.mooring._point_tensions). */
static void point_tensions(const double *f, double *tension)
{
    int i;
    for (i = 0; i < MD_NLINES; i++) {
        tension[i] = sqrt(f[3 * i] * f[3 * i] + f[3 * i + 1] * f[3 * i + 1] +
                          f[3 * i + 2] * f[3 * i + 2]);
    }
}

/* What MoorDyn printed while building the lines, to the logger as information. */
static void log_md_messages(Component *c)
{
    const char *text = fdmd_messages(c->md.rt);
    if (text != NULL && text[0] != '\0') {
        frame_log(c->frame, fmi2OK, "MoorDyn: %s", text);
    }
}

/* The static load at rest for the CG height of s, as MoorDynMooring's constructor: the
 * lines built at the undisplaced pose, their load about the CG there (levers not moved),
 * and that state (MoorDynMooring._state0). Computed once per CG height; leaves a live
 * system. */
int md_static(Component *c, const State *s, char *why, size_t len)
{
    const double zero[3] = {0.0, 0.0, 0.0};
    double x[MD_NDOF], xd[MD_NDOF], f[MD_NDOF], lev[MD_NLINES][2];
    char inner[320];
    if (md_open(c, why, len) != 0) {
        return -1;
    }
    if (c->md.have_static && c->md.static_zG == s->zG && fdmd_ready(c->md.rt)) {
        return 0;
    }
    c->md.have_static = 0;
    fairleads(s, zero, zero, x, xd, lev);
    if (fdmd_build(c->md.rt, x, xd, f, why, len) != 0 ||
        fdmd_save(c->md.rt, c->md.state0, why, len) != 0) {
        return -1;
    }
    if (md_validate(c->md.state0, inner, sizeof inner) != 0) { /* self-check of the layout */
        if (snprintf(why, len, "the bundled MoorDyn library's state does not have the layout "
                     "the FMU was built for (%s)", inner) < 0) {
            why[0] = '\0';
        }
        return -1;
    }
    fd_moment_sum(MD_NLINES, lev[0], f, c->md.static_load);
    point_tensions(f, c->md.static_tension);
    c->md.static_zG = s->zG;
    c->md.have_static = 1;
    log_md_messages(c);
    return 0;
}

/* The lines at the initial pose, as MoorDynMooring.initialize: at rest the equilibrium as
 * built (no new solve), else new lines in static equilibrium at the pose; their fairlead
 * tensions into tension. */
int md_start(Component *c, const State *s, double *tension, char *why, size_t len)
{
    const double *q = s->k.y, *qd = s->k.y + N;
    double x[MD_NDOF], xd[MD_NDOF], f[MD_NDOF], lev[MD_NLINES][2];
    const char *dom;
    fairleads(s, q, qd, x, xd, lev);
    dom = check_mooring_domain(x, xd, 0.0);
    if (dom != NULL) {
        snprintf(why, len, "the initial pose is outside the MoorDyn mooring model: %s", dom);
        return -1;
    }
    if (md_static(c, s, why, len) != 0) {
        return -1;
    }
    c->md.broken = 0;
    if (q[0] == 0.0 && q[1] == 0.0 && q[2] == 0.0 && qd[0] == 0.0 && qd[1] == 0.0 &&
        qd[2] == 0.0) {
        memcpy(tension, c->md.static_tension, sizeof c->md.static_tension);
        return fdmd_load(c->md.rt, c->md.state0, why, len);
    }
    if (fdmd_build(c->md.rt, x, xd, f, why, len) != 0) {
        return -1;
    }
    point_tensions(f, tension);
    log_md_messages(c);
    return 0;
}

/* Step the lines over [t, t + dt] from the state's pose and rates; their load at t + dt
 * about the CG less the static load into mo and their fairlead tensions then into tension
 * (MoorDynMooring.step). 0 or -1 with why (the lines unchanged). */
int md_step(Component *c, const State *s, double t, double dt, double *mo,
            double *tension, char *why, size_t len)
{
    const double *q = s->k.y, *qd = s->k.y + N;
    double x[MD_NDOF], xd[MD_NDOF], f[MD_NDOF], lev[MD_NLINES][2], w;
    const char *dom;
    int i;
    if (c->md.broken || !fdmd_ready(c->md.rt) || !c->md.have_static) {
        snprintf(why, len, "%s", "the MoorDyn lines were lost after a failed step: restore an "
                 "FMU state or reset");
        return -1;
    }
    if (dt > MD_DT_MAX) {
        snprintf(why, len, "communication step size = %g s is not allowed with mooring_model "
                 "= 2: expected at most %g s", dt, MD_DT_MAX);
        return -1;
    }
    fairleads(s, q, qd, x, xd, lev);
    dom = check_mooring_domain(x, xd, dt);
    if (dom != NULL) {
        snprintf(why, len, "the platform left the MoorDyn mooring model: %s", dom);
        return -1;
    }
    if (fdmd_step(c->md.rt, x, xd, t, dt, f, why, len) != 0) {
        if (!fdmd_ready(c->md.rt)) {
            c->md.broken = 1;
        }
        return -1;
    }
    /* the forces at t + dt act where MoorDyn moved the fairleads (r + v dt); the CG moved by
     * v_G dt, so each lever turned by (omega x lever) dt */
    w = qd[2] * dt;
    for (i = 0; i < MD_NLINES; i++) {
        double lx = lev[i][0], lz = lev[i][1];
        lev[i][0] = lx + w * lz;
        lev[i][1] = lz - w * lx;
    }
    fd_moment_sum(MD_NLINES, lev[0], f, mo);
    for (i = 0; i < 3; i++) {
        mo[i] = mo[i] - c->md.static_load[i];
    }
    point_tensions(f, tension);
    return 0;
}

static void md_undo(Component *c)
{
    if (fdmd_undo(c->md.rt) != 0) {
        c->md.broken = 1;
    }
}

/* Take back the MoorDyn steps of a rejected doStep: `moved` steps of its n_sub (the lines
 * were saved in md.undo at its start when n_sub > 1). */
void undo_mooring(Component *c, int moved, long n_sub)
{
    char why[400];
    if (moved == 0) {
        return;
    }
    if (n_sub == 1) {
        md_undo(c);
    } else if (fdmd_load(c->md.rt, c->md.undo, why, sizeof why) != 0) {
        c->md.broken = 1;
    }
}
