/*
 * Morison drag on the OC4 strips of the native Semisub FMUs (floatdamp/hydrodynamics/drag.py).
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "semisub.h"

/* Morison drag about the CG, (F_x N, F_z N, M_y N m), on the exact pose q and rates qd, in
 * the water velocity of the sea at time t at the drag points' still-water positions (zero
 * in still water): floatdamp.hydrodynamics.drag.MorisonDrag.force with the velocity of
 * WaveKinematics (SemisubModel.held_load), term by term over the
 * strip table DRAG_* that harness/fmus/native.py generates from MorisonDrag.strip_table()
 * (strips, then end faces with axial drag; (x, z) of the strip start and its extent
 * relative to the CG of a platform with zG = DRAG_ZG, unit axis or face normal, and the
 * coefficients 1/2 rho Cd D ds and 1/2 rho Cd_ax A). Each strip carries the drag of its
 * submerged fraction at the centre of its wet part (the still-water plane z = 0). */
void drag_load(const State *s, const double *q, const double *qd, double t, double *F)
{
    const double c = cos(q[2]), sn = sin(q[2]), zc = s->zG + q[1];
    const double u1 = qd[0], w1 = qd[1], om = qd[2], dz = s->drag_dz;
    Sea *sea = s->sea != NULL && s->sea->n > 0 && s->sea->n_kin > 0 ? s->sea : NULL;
    double Fx = 0.0, Fz = 0.0, mzx = 0.0, mxz = 0.0;
    double pc[NWC], ps[NWC], vel[DRAG_NP][2];
    unsigned char have[DRAG_NP];
    int i;
    if (sea != NULL) { /* the phases once (by the angle sum, on the sea's sines and cosines
                        * at t); each point's velocity when a wet strip needs it */
        const double *rc, *rs;
        sea_rotation(sea, t, &rc, &rs);
        for (i = 0; i < sea->n; i++) {
            pc[i] = rc[i] * sea->cos_phase[i] - rs[i] * sea->sin_phase[i];
            ps[i] = rs[i] * sea->cos_phase[i] + rc[i] * sea->sin_phase[i];
        }
        memset(have, 0, sizeof have);
    }
    for (i = 0; i < DRAG_NP; i++) {
        const double ax = DRAG_A[0][i], az = DRAG_A[1][i] + dz;
        const double dx = DRAG_D[0][i], dzz = DRAG_D[1][i];
        double hs = -sn * ax + c * az, hd = -sn * dx + c * dzz; /* heights, R[1] @ (A, D) */
        double za = zc + hs, zlo = za < za + hd ? za : za + hd;
        double frac = -zlo / (fabs(hd) > 1e-12 ? fabs(hd) : 1e-12);
        double sc, px, pz, X, Z, Ux, Uz, tx, tz, ty, ua, uny, unx, unz, gt, fx, fz;
        frac = frac > 0.0 ? (frac < 1.0 ? frac : 1.0) : 0.0;
        if (frac == 0.0) {
            continue; /* dry: no load (MorisonDrag gives exactly 0 here too) */
        }
        sc = hd >= 0.0 ? 0.5 * frac : 1.0 - 0.5 * frac;
        px = ax + sc * dx;
        pz = az + sc * dzz;
        X = c * px + sn * pz; /* rotated offset of the wet centre from the CG */
        Z = -sn * px + c * pz;
        Ux = -u1 - om * Z; /* relative flow: the water's velocity minus the point's */
        Uz = -w1 + om * X;
        if (sea != NULL) {
            int r = sea->kin_of[i];
            if (!have[r]) {
                water_velocity(sea, r, pc, ps, vel[r]);
                have[r] = 1;
            }
            Ux = Ux + vel[r][0];
            Uz = Uz + vel[r][1];
        }
        tx = c * DRAG_T[0][i] + sn * DRAG_T[1][i];
        tz = -sn * DRAG_T[0][i] + c * DRAG_T[1][i];
        ty = DRAG_TY[i];
        ua = Ux * tx + Uz * tz;
        uny = -ua * ty;
        unx = Ux - ua * tx;
        unz = Uz - ua * tz;
        gt = (DRAG_KT[i] * frac) * sqrt((unx * unx + unz * unz) + uny * uny);
        fx = gt * unx;
        fz = gt * unz;
        if (i >= DRAG_NSTRIPS) { /* end face: axial drag */
            double ga = DRAG_KA[i] * frac * fabs(ua) * ua;
            fx += ga * tx;
            fz += ga * tz;
        }
        Fx += fx;
        Fz += fz;
        mzx += Z * fx;
        mxz += X * fz;
    }
    F[0] = Fx;
    F[1] = Fz;
    F[2] = mzx - mxz;
}
