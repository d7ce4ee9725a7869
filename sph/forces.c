/* forces.c: equation of state and the SPH right-hand sides (Eqs. 7-10, 13-14 and the chosen schemes). */
#include <stdint.h>
#include <string.h>
#include <math.h>

#include "sph.h"
#include "kernel_cubic_spline.h"
#include "kernel_wendland_c2.h"
#include "visc_artificial.h"
#include "visc_laminar.h"
#include "boundary_repulsive.h"
#include "boundary_dynamic.h"
#include "density_continuity.h"
#include "density_delta.h"

/* Tait equation of state, Eq. 7: p = B ((rho/rho0)^gamma - 1), B from Eq. 8 */
double eos_pressure(double rho, double rho0, double B, double gamma)
{
    return B * (pow(rho / rho0, gamma) - 1.0);
}

/* Eq. 7 inverted: rho = rho0 (1 + p/B)^(1/gamma) */
double eos_density(double p, double rho0, double B, double gamma)
{
    return rho0 * pow(1.0 + p / B, 1.0 / gamma);
}

void eos_update(Sim *s)
{
    Particles *P = &s->P;
    const int n = P->n;
    const double rho0 = s->sc.rho0, B = s->B, c0 = s->c0, gam = s->sc.gamma;
    const int seven = gam == 7.0;
#pragma omp parallel for schedule(static)
    for (int i = 0; i < n; i++) {
        const double r = P->rho[i], x = r / rho0;
        double xg;
        if (seven) {
            const double x2 = x * x, x3 = x2 * x;
            xg = x3 * x3 * x; /* (rho/rho0)^7 */
        } else {
            xg = pow(x, gam);
        }
        const double p = B * (xg - 1.0);       /* Eq. 7 */
        P->p[i] = p;
        const double ir = 1.0 / r;
        P->irho[i] = ir;
        P->pr2[i] = p * ir * ir;
        P->c[i] = c0 * sqrt(xg / x);           /* c = c0 (rho/rho0)^((gamma-1)/2), from dp/drho */
    }
}

/* 1/sqrt(x) for x > 0 to full double precision without libm: a bit-level first guess (max relative error
 * 3.4e-2) and four Newton steps (3.4e-2 -> 1.7e-3 -> 4.4e-6 -> 2.9e-11 -> < 1e-16). libm's sqrt sets errno,
 * which stops GCC from vectorising the pair loop under the project's flags (no -fno-math-errno); this is
 * branch-free and vectorises. Checked against 1/sqrt in tests/c/test_kernel.c. */
static inline double inv_sqrt(double x)
{
    int64_t i;
    double y;
    memcpy(&i, &x, sizeof i);
    i = INT64_C(0x5FE6EB50C7B537A9) - (i >> 1);
    memcpy(&y, &i, sizeof y);
    const double hx = 0.5 * x;
    y = y * (1.5 - hx * y * y);
    y = y * (1.5 - hx * y * y);
    y = y * (1.5 - hx * y * y);
    y = y * (1.5 - hx * y * y);
    return y;
}

double sph_inv_sqrt(double x) { return inv_sqrt(x); }

/* constants and arrays of one force evaluation */
typedef struct {
    double h, invh, h2x4, eta2, alpha, beta, nu4, dcoef, gc2, D, r02, inv;
    const double *X, *Y, *VX, *VY, *RHO, *PR2, *C, *MS, *REP, *IRHO;
    const CellList *cl;
} PairCtx;

#define FL_NAME_I pair_cubic
#define FL_NAME forces_cubic
#define FL_F cubic_F3
#define FL_LAMINAR 0
#define FL_DELTA 0
#include "forces_loop.h"
#undef FL_NAME
#undef FL_NAME_I
#undef FL_LAMINAR
#undef FL_DELTA
#define FL_NAME_I pair_cubic_delta
#define FL_NAME forces_cubic_delta
#define FL_LAMINAR 0
#define FL_DELTA 1
#include "forces_loop.h"
#undef FL_NAME
#undef FL_NAME_I
#undef FL_LAMINAR
#undef FL_DELTA
#define FL_NAME_I pair_cubic_lam
#define FL_NAME forces_cubic_lam
#define FL_LAMINAR 1
#define FL_DELTA 0
#include "forces_loop.h"
#undef FL_NAME
#undef FL_NAME_I
#undef FL_LAMINAR
#undef FL_DELTA
#define FL_NAME_I pair_cubic_lam_delta
#define FL_NAME forces_cubic_lam_delta
#define FL_LAMINAR 1
#define FL_DELTA 1
#include "forces_loop.h"
#undef FL_NAME
#undef FL_NAME_I
#undef FL_LAMINAR
#undef FL_DELTA
#undef FL_F
#define FL_F wendland_F3
#define FL_NAME_I pair_wend
#define FL_NAME forces_wend
#define FL_LAMINAR 0
#define FL_DELTA 0
#include "forces_loop.h"
#undef FL_NAME
#undef FL_NAME_I
#undef FL_LAMINAR
#undef FL_DELTA
#define FL_NAME_I pair_wend_delta
#define FL_NAME forces_wend_delta
#define FL_LAMINAR 0
#define FL_DELTA 1
#include "forces_loop.h"
#undef FL_NAME
#undef FL_NAME_I
#undef FL_LAMINAR
#undef FL_DELTA
#define FL_NAME_I pair_wend_lam
#define FL_NAME forces_wend_lam
#define FL_LAMINAR 1
#define FL_DELTA 0
#include "forces_loop.h"
#undef FL_NAME
#undef FL_NAME_I
#undef FL_LAMINAR
#undef FL_DELTA
#define FL_NAME_I pair_wend_lam_delta
#define FL_NAME forces_wend_lam_delta
#define FL_LAMINAR 1
#define FL_DELTA 1
#include "forces_loop.h"

typedef void (*ForceFn)(Sim *);
/* [kernel][laminar][delta] */
static const ForceFn FORCES[2][2][2] = {
    {{forces_cubic, forces_cubic_delta}, {forces_cubic_lam, forces_cubic_lam_delta}},
    {{forces_wend, forces_wend_delta}, {forces_wend_lam, forces_wend_lam_delta}},
};

/* derivatives at the current state: a (Eq. 10 + body force), d rho/dt (Eq. 9 [+ delta]), max |mu| */
void forces_compute(Sim *s)
{
    eos_update(s);
    FORCES[s->sc.kernel][s->sc.visc == VISC_LAMINAR][s->sc.density == DENSITY_DELTA](s);
    Particles *P = &s->P;
    const int n = P->n;
    const double gx = s->sc.g[0], gy = s->sc.g[1];
#pragma omp parallel for schedule(static)
    for (int i = 0; i < n; i++)
        if (P->kind[i] == KIND_FLUID) P->ax[i] += gx, P->ay[i] += gy; /* body force S (Eq. 10) */
}
