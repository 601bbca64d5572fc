/*
 * Numerical kernels of the native FMUs (floatdamp): pure functions of their arguments, with
 * no model data and no state, so that each can be compiled alone. The package computes with
 * the same library where its numbers must be the FMUs' (floatdamp/engine/kernels.py binds
 * each function once), and each is checked against its independent reference
 * (tests/test_kernels.py: numpy, scipy and tests/python_reference). Matrices are dense and
 * row-major.
 */
#ifndef FLOATDAMP_KERNELS_H
#define FLOATDAMP_KERNELS_H

#include <stddef.h>
#include <stdint.h>

/* ---------------------------------------------------------------- linear algebra */
/* 1 if the n values are all finite. */
int fd_all_finite(const double *x, int n);
/* Solve A X = B (A n x n, B n x m, both overwritten) by Gaussian elimination with partial
 * pivoting; 0, or -1 if A is singular or not finite. */
int fd_gauss_solve(int n, double *A, int m, double *B);
/* C = A B (n x n). */
void fd_matmul(int n, const double *A, const double *B, double *C);
/* E = exp(A) (n x n): Pade 13 with scaling and squaring (Higham 2005, scipy.linalg.expm);
 * 0, or -1 if A is not finite, the Pade system is singular or memory runs out. */
int fd_expm(int n, const double *A, double *E);
/* X = (X + X^T) / 2 (3 x 3). */
void fd_symmetrise3(double *X);

/* ---------------------------------------------------------------- interpolation */
/* Value at w of the piecewise cubic on the n knots x with coefficients c[k] (highest power
 * first, in w - x[k]; scipy's PPoly.c[:, k]), extrapolated from the end intervals. The
 * native FMUs' tables carry scipy's PchipInterpolator coefficients, computed at build. */
double fd_piecewise_cubic(const double *x, int n, const double (*c)[4], double w);

/* ---------------------------------------------------------------- sums, draws */
/* numpy's pairwise summation of n doubles (DOUBLE_pairwise_sum, PW_BLOCKSIZE 128). */
double fd_pairwise_sum(const double *a, int n);
/* n uniform numbers in [0, 1) of SplitMix64 seeded with seed (waves.splitmix64_uniform). */
void fd_splitmix64_uniform(uint64_t seed, int n, double *out);

/* n uniform numbers in [0, 1) of numpy's legacy generator, numpy.random.seed(seed) then
 * numpy.random.rand(n): MT19937 seeded by init_genrand, 53-bit doubles from two draws. */
void fd_mt19937_uniform(uint32_t seed, long n, double *out);
/* y_t = sum_k X_k exp(+2 pi i k t / n), t = 0..n-1: the unnormalised inverse DFT of any
 * length n >= 1 (Bluestein's chirp-z transform over radix-2 FFTs), complex values as
 * (re, im) pairs; 0, or -1 if memory runs out. */
int fd_inverse_dft(long n, const double *X, double *y);

/* ---------------------------------------------------------------- waves */
/* The rules of a sea state (floatdamp.hydrodynamics.waves, its constants): the JONSWAP
 * band as multiples of the peak frequency, the steepness limits, gamma's range, and the
 * gravity (m/s^2) and water depth (m) of the dispersion relation. */
typedef struct {
    double band_lo, band_hi;
    double max_steepness_regular, max_steepness_jonswap;
    double gamma_lo, gamma_hi;
    double g, depth;
} FdSeaRules;

/* JONSWAP spectral density S (m^2 s/rad) at the n frequencies w (rad/s), 0 at w <= 0
 * (DNV-RP-C205; waves.jonswap). */
void fd_jonswap(const double *w, int n, double hs, double tp, double gamma, double *s);
/* Wavenumbers (rad/m) of omega^2 = g k tanh(k depth) (depth infinite: deep water) for the
 * n frequencies w (waves.wavenumber). */
void fd_wavenumbers(const double *w, int n, double g, double depth, double *k);
/* Why the sea of model (0 still water, 1 regular H, T; 2 JONSWAP Hs, Tp, gamma) with its
 * excitation known on [lo, hi] rad/s is refused, the JONSWAP peak period's range apart
 * (its callers hold it): NULL, or the parameter's name with its value in *value and its
 * allowed values in allowed (waves.Sea). */
const char *fd_sea_refusal(const FdSeaRules *rules, int model, double H, double T, double gamma,
                           double lo, double hi, double *value, char *allowed, size_t len);
/* The n components of a JONSWAP sea (waves.Sea): n equal bins of the band cut to [lo, hi],
 * in bin j the frequency omega_lo + (j + u_j) d_omega and the phase 2 pi u_{n+j} (u the 2 n
 * draws of SplitMix64 seeded with seed, in work), the amplitude sqrt(2 S(omega) d_omega).
 * Returns d_omega. */
double fd_jonswap_components(const FdSeaRules *rules, double hs, double tp, double gamma,
                             uint64_t seed, double lo, double hi, int n, double *omega,
                             double *amp, double *phase, double *work);

/* ---------------------------------------------------------------- elastic catenary */
typedef struct {
    double L;     /* unstretched length (m) */
    double w;     /* weight per length in water (N/m) */
    double EA;    /* axial stiffness (N) */
    double tol;   /* Newton's tolerance on the fairlead position, per metre of line */
    int max_iter;
} FdCatenaryLine;

/* r = (x - xf, z - zf, dx/dH, dx/dV, dz/dV) of the line with fairlead tensions (H, V) and
 * frictionless seabed contact (mooring.catenary_residual). */
void fd_catenary_residual(const FdCatenaryLine *line, double H, double V, double xf, double zf,
                          double *r);
/* Peyrot and Goulois' starting tensions (mooring.catenary_initial_guess). */
void fd_catenary_guess(const FdCatenaryLine *line, double xf, double zf, double *H, double *V);
/* Newton from (*H, *V), each step halved until H, V > 0 and the residual falls
 * (mooring.catenary_solve); 0 with the tensions in (*H, *V), or -1. */
int fd_catenary_solve(const FdCatenaryLine *line, double xf, double zf, double *H, double *V);
/* The n lines with anchors anchor and fairleads at x (3 n, m): each solved from start[i] =
 * (H, V) (not positive: no start) and, failing that, from Peyrot and Goulois' start, the
 * solution kept in start[i]; the fairlead forces -H (dx, dy) / xf, -V into f (3 n) and each
 * tension sqrt(H^2 + V^2) into tension (n). 0, or i + 1 for the first line no catenary
 * reaches (QuasiStaticCatenary.fairlead_forces). */
int fd_catenary_spread(const FdCatenaryLine *line, int n, const double (*anchor)[3],
                       const double *x, double (*start)[2], double *f, double *tension);

/* ---------------------------------------------------------------- rigid-body points */
/* The n points of body-frame offsets (X, Y, Z) from the CG (m) on the planar pose q = (x1,
 * z1, theta1) with rates qd, the CG at height zG at rest: positions x and velocities xd (3 n)
 * and levers lev (2 n: X' = X cos + Z sin, Z' = -X sin + Z cos); v = v_G + omega x lever,
 * omega = theta1' e_y (mooring.fairlead_kinematics). */
void fd_pose_points(int n, const double (*offset)[3], double zG, const double *q,
                    const double *qd, double *x, double *xd, double *lev);
/* The load about the CG (F_x, F_z, M_y) of the forces f (3 n) at the levers lev (2 n)
 * (mooring.generalised_load). */
void fd_moment_sum(int n, const double *lev, const double *f, double *out);


/* ---------------------------------------------------------------- ODE */
#define FD_DOPRI_SINGULAR 1  /* the derivative could not be evaluated */
#define FD_DOPRI_NONFINITE 2 /* the error estimate or the state became non-finite */
#define FD_DOPRI_UNDERFLOW 3 /* a rejected sub-step fell below 1e-12 dt */
#define FD_DOPRI_TOO_MANY 4  /* more than max_steps sub-steps */

/* dy = f(y); 0, or non-zero if it cannot be evaluated. */
typedef int FdDerivative(void *ctx, const double *y, double *dy);
/* Advance y (n values) over dt with adaptive Dormand-Prince 5(4), rtol 1e-10 and atol 1e-12
 * on every value (python_reference.integrate.advance), from the trial sub-step *h (the next trial
 * sub-step on return). work: 9 n doubles. 0 or an FD_DOPRI_ code; on failure y may hold a
 * partial result and *h is unchanged. */
int fd_dopri5(int n, FdDerivative *f, void *ctx, double *y, double dt, double *h,
              long max_steps, double *work);

#endif
