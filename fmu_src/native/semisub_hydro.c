/*
 * The hydrodynamic coefficients at hydro_omega (the table's PCHIP, its coefficients from scipy
 * at build; moved to the CG) and the
 * Cummins radiation memory of the native Semisub FMUs (floatdamp/hydrodynamics/hydro.py,
 * radiation.py).
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "semisub.h"

/* X (3 x 3) about the point (x, z) moved to (tx, tz): T^T X T (moved_matrix, generated). */
static void matrix_moved(const double *X, double x, double z, double tx, double tz,
                         double *out)
{
    double a[11];
    memcpy(a, X, 9 * sizeof(double));
    a[9] = x - tx;
    a[10] = z - tz;
    moved_matrix(a, out);
}

/* A 3-vector about (x, z) moved to (tx, tz) as a load, T^T f (moved_load, generated); a row
 * r of a map into the velocities about (x, z), r T, moves the same way. */
static void load_moved(const double *f, double x, double z, double tx, double tz, double *out)
{
    const double a[5] = {f[0], f[1], f[2], x - tx, z - tz};
    moved_load(a, out);
}

void hydro_coefficients(State *s, double omega, double zG, int mooring)
{
    double A[9], B[9], Km[9];
    int e;
    for (e = 0; e < 9; e++) {
        A[e] = fd_piecewise_cubic(HYD_OMEGA, HYD_NW, HYD_A_PCHIP[e], omega);
        B[e] = fd_piecewise_cubic(HYD_OMEGA, HYD_NW, HYD_B_PCHIP[e], omega);
    }
    matrix_moved(A, HYD_REF[0], HYD_REF[2], 0.0, zG, s->Ah);
    matrix_moved(B, HYD_REF[0], HYD_REF[2], 0.0, zG, s->Bh);
    matrix_moved(HYD_K, HYD_REF[0], HYD_REF[2], 0.0, zG, s->Kh);
    s->Kh[8] -= HYD_RHO * HYD_G * HYD_VOL * (zG - HYD_REF[2]);
    if (mooring) {
        matrix_moved(MOORING_K, 0.0, 0.0, 0.0, zG, Km);
        for (e = 0; e < 9; e++) {
            s->Kh[e] += Km[e];
        }
    }
    fd_symmetrise3(s->Ah);
    fd_symmetrise3(s->Bh);
    fd_symmetrise3(s->Kh);
}

/* Cummins radiation about the CG (HydroTable.infinite_frequency_added_mass and
 * radiation_state_space -> RadiationStateSpace.transformed): A_inf -> sym(T^T A_inf T),
 * no frequency-dependent damping, Br -> Br T, Cr -> T^T Cr, T the transformation from
 * the CG to the data's reference point. The memory's A is unchanged (RAD_A, sparse). */
void radiation_memory(State *s, double zG)
{
    int i, j;
    matrix_moved(HYD_AINF, HYD_REF[0], HYD_REF[2], 0.0, zG, s->Ah);
    fd_symmetrise3(s->Ah);
    memset(s->Bh, 0, sizeof s->Bh);
    for (i = 0; i < NR; i++) { /* each row of Br */
        load_moved(RAD_B[i], HYD_REF[0], HYD_REF[2], 0.0, zG, s->Br + i * 3);
    }
    for (j = 0; j < NR; j++) { /* each column of Cr */
        const double col[3] = {RAD_C[0][j], RAD_C[1][j], RAD_C[2][j]};
        double moved[3];
        load_moved(col, HYD_REF[0], HYD_REF[2], 0.0, zG, moved);
        for (i = 0; i < 3; i++) {
            s->Cr[i * NRX + j] = moved[i];
        }
    }
}

/* Memory load Cr xr (3) and xr' = Ar xr + Br q_p' (NR) of the full state y. */
void memory_load(const State *s, const double *y, double *mem)
{
    const double *xr = y + NS;
    int i, j;
    for (i = 0; i < 3; i++) {
        double acc = 0.0;
        for (j = 0; j < NR; j++) {
            acc += s->Cr[i * NRX + j] * xr[j];
        }
        mem[i] = acc;
    }
}

void memory_rate(const State *s, const double *y, double *dxr)
{
    const double *xr = y + NS, *qd = y + N;
    int i, j;
    for (i = 0; i < NR; i++) {
        double acc = 0.0;
        for (j = RAD_A_ROW[i]; j < RAD_A_ROW[i + 1]; j++) {
            acc += RAD_A_VAL[j] * xr[RAD_A_COL[j]];
        }
        dxr[i] = acc + (s->Br[i * 3] * qd[0] + s->Br[i * 3 + 1] * qd[1] +
                        s->Br[i * 3 + 2] * qd[2]);
    }
}
