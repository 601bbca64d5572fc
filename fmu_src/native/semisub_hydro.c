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

void hydro_coefficients(State *s, double omega, double zG, int mooring)
{
    double A[9], B[9], T[9], Tsw[9], Km[9];
    int e;
    for (e = 0; e < 9; e++) {
        A[e] = fd_piecewise_cubic(HYD_OMEGA, HYD_NW, HYD_A_PCHIP[e], omega);
        B[e] = fd_piecewise_cubic(HYD_OMEGA, HYD_NW, HYD_B_PCHIP[e], omega);
    }
    fd_transform3(HYD_REF[0], HYD_REF[2], 0.0, zG, T);
    fd_congruence3(T, A, s->Ah);
    fd_congruence3(T, B, s->Bh);
    fd_congruence3(T, HYD_K, s->Kh);
    s->Kh[8] -= HYD_RHO * HYD_G * HYD_VOL * (zG - HYD_REF[2]);
    if (mooring) {
        fd_transform3(0.0, 0.0, 0.0, zG, Tsw);
        fd_congruence3(Tsw, MOORING_K, Km);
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
    double T[9];
    int i, j, k;
    fd_transform3(HYD_REF[0], HYD_REF[2], 0.0, zG, T);
    fd_congruence3(T, HYD_AINF, s->Ah);
    fd_symmetrise3(s->Ah);
    memset(s->Bh, 0, sizeof s->Bh);
    for (i = 0; i < NR; i++) {
        for (j = 0; j < 3; j++) {
            double acc = 0.0;
            for (k = 0; k < 3; k++) {
                acc += RAD_B[i][k] * T[k * 3 + j];
            }
            s->Br[i * 3 + j] = acc;
        }
    }
    for (i = 0; i < 3; i++) {
        for (j = 0; j < NR; j++) {
            double acc = 0.0;
            for (k = 0; k < 3; k++) {
                acc += T[k * 3 + i] * RAD_C[k][j];
            }
            s->Cr[i * NRX + j] = acc;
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
