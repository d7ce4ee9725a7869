/* forces.c: equation of state and the SPH right-hand sides (Eqs. 7-10, 13-14 and the chosen schemes). */
#include <omp.h>
#include <stdint.h>
#include <stdlib.h>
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

/* p, p/rho^2, 1/rho and c of the particles [i0, i1) */
static void eos_range(Sim *s, int i0, int i1)
{
    Particles *P = &s->P;
    const double rho0 = s->sc.rho0, B = s->B, c0 = s->c0, gam = s->sc.gamma;
    const int seven = gam == 7.0;
    for (int i = i0; i < i1; i++) {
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

void eos_update(Sim *s)
{
    const int n = s->P.n;
#pragma omp parallel
    {
        const int t = omp_get_thread_num(), nt = omp_get_num_threads();
        eos_range(s, (int)((long)n * t / nt), (int)((long)n * (t + 1) / nt));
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
    return y;
}

double sph_inv_sqrt(double x) { return inv_sqrt(x); }

/* constants and arrays of one force evaluation */
typedef struct {
    double h, invh, h2x4, eta2, alpha, beta, nu4, dcoef, gc2, D, r02, inv;
    const double *X, *Y, *VX, *VY, *RHO, *PR2, *C, *MS, *REP, *IRHO, *CELLD;
    const int *cell;
    const CellList *cl;
} PairCtx;

static void make_ctx(Sim *s, PairCtx *k)
{
    Particles *P = &s->P;
    const double h = s->h;
    k->h = h;
    k->invh = 1.0 / h;
    k->h2x4 = 4.0 * h * h;                          /* support radius^2 [m^2] */
    k->eta2 = 0.01 * h * h;                         /* Eq. 14 [m^2] */
    k->alpha = s->sc.alpha, k->beta = s->sc.beta;   /* Eq. 13 [-] */
    k->nu4 = 4.0 * s->sc.nu;                        /* Lo & Shao (2002) [m^2/s] */
    k->dcoef = 2.0 * s->sc.delta * h * s->c0;       /* delta-SPH [m^2/s] */
    k->gc2 = s->sc.rho0 * s->gnorm / (s->c0 * s->c0); /* hydrostatic correction [kg/m^4] */
    k->D = s->D, k->r02 = s->r0 * s->r0;            /* Monaghan (1994) [m^2/s^2], [m^2] */
    k->X = P->x, k->Y = P->y, k->VX = P->vx, k->VY = P->vy, k->RHO = P->rho, k->PR2 = P->pr2, k->C = P->c;
    k->MS = P->msph, k->REP = P->rep, k->IRHO = P->irho;
    k->cell = P->cell;
    k->CELLD = P->celld;
    k->cl = &s->cl;
    k->inv = 1.0 / s->cl.size;
}

#define FL_F cubic_F3
#define FL_SUFFIX cubic
#define FL_LAMINAR 0
#define FL_DELTA 0
#include "forces_instance.h"
#define FL_SUFFIX cubic_delta
#define FL_LAMINAR 0
#define FL_DELTA 1
#include "forces_instance.h"
#define FL_SUFFIX cubic_lam
#define FL_LAMINAR 1
#define FL_DELTA 0
#include "forces_instance.h"
#define FL_SUFFIX cubic_lam_delta
#define FL_LAMINAR 1
#define FL_DELTA 1
#include "forces_instance.h"
#undef FL_F
#define FL_F wendland_F3
#define FL_SUFFIX wend
#define FL_LAMINAR 0
#define FL_DELTA 0
#include "forces_instance.h"
#define FL_SUFFIX wend_delta
#define FL_LAMINAR 0
#define FL_DELTA 1
#include "forces_instance.h"
#define FL_SUFFIX wend_lam
#define FL_LAMINAR 1
#define FL_DELTA 0
#include "forces_instance.h"
#define FL_SUFFIX wend_lam_delta
#define FL_LAMINAR 1
#define FL_DELTA 1
#include "forces_instance.h"

typedef void (*ForceFn)(Sim *, const PairCtx *);
/* [kernel][laminar][delta] */
static const ForceFn GATHER[2][2][2] = {
    {{forces_cubic, forces_cubic_delta}, {forces_cubic_lam, forces_cubic_lam_delta}},
    {{forces_wend, forces_wend_delta}, {forces_wend_lam, forces_wend_lam_delta}},
};
static const ForceFn SYMMETRIC[2][2][2] = {
    {{sym_cubic, sym_cubic_delta}, {sym_cubic_lam, sym_cubic_lam_delta}},
    {{sym_wend, sym_wend_delta}, {sym_wend_lam, sym_wend_lam_delta}},
};

/* derivatives at the current state: a (Eq. 10 + body force), d rho/dt (Eq. 9 [+ delta]), max |mu|;
 * symmetric = 1: each pair once (default), 0: gather loop (each pair from both sides; tests compare them) */
void forces_compute_mode(Sim *s, int symmetric)
{
    particles_reserve(s, s->P.n);
    particles_pad(&s->P, s->sc.rho0);
    PairCtx k;
    make_ctx(s, &k);
    const int kern = s->sc.kernel, lam = s->sc.visc == VISC_LAMINAR, del = s->sc.density == DENSITY_DELTA;
    if (symmetric) {
        const int nt = omp_get_max_threads();
        if (s->tbuf_cap != s->P.cap || s->tbuf_threads < nt) { /* grows with the particle capacity only */
            free(s->tbuf);
            s->tbuf = sph_alloc(sizeof(double) * 4 * (size_t)s->P.cap * (size_t)nt, "the pair accumulators");
            s->tbuf_cap = s->P.cap, s->tbuf_threads = nt;
        }
        SYMMETRIC[kern][lam][del](s, &k); /* EOS, pairs, sums and body force in one parallel region */
        contact_forces(s);                /* the wall geometry at short range (boundary_contact.h) */
    } else {
        eos_update(s);
        GATHER[kern][lam][del](s, &k);
        Particles *P = &s->P;
        const int n = P->n;
        const double gx = s->sc.g[0], gy = s->sc.g[1];
#pragma omp parallel for schedule(static)
        for (int i = 0; i < n; i++)
            if (P->kind[i] == KIND_FLUID) P->ax[i] += gx, P->ay[i] += gy; /* body force S (Eq. 10) */
        contact_forces(s);
    }
}

void forces_compute(Sim *s)
{
    forces_compute_mode(s, 1);
}
