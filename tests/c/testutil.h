/* testutil.h: tiny check macros and a programmatic scene for the C unit tests. */
#ifndef TESTUTIL_H
#define TESTUTIL_H

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "sph.h"

#define T_PI 3.14159265358979323846

static int t_pass = 0, t_fail = 0;

#define CHECK(cond, ...)                                                                                     \
    do {                                                                                                     \
        if (cond) {                                                                                          \
            t_pass++;                                                                                        \
        } else {                                                                                             \
            t_fail++;                                                                                        \
            printf("FAIL %s:%d: ", __FILE__, __LINE__);                                                      \
            printf(__VA_ARGS__);                                                                             \
            printf("\n");                                                                                    \
        }                                                                                                    \
    } while (0)

static inline int t_report(void)
{
    printf("%d passed, %d failed\n", t_pass, t_fail);
    return t_fail ? 1 : 0;
}

/* uniform random number in [0, 1) (fixed-seed LCG, reproducible) */
static unsigned long long t_seed = 12345ULL;
static inline double t_rand(void)
{
    t_seed = t_seed * 6364136223846793005ULL + 1442695040888963407ULL;
    return (double)(t_seed >> 11) / 9007199254740992.0;
}

/* a scene with one square fluid block [0, L]^2, no walls, a big domain; gravity g (y), c0 given */
static inline void t_scene(Scene *sc, double L, double dx, double g, double c0)
{
    memset(sc, 0, sizeof *sc);
    sc->rho0 = 1000.0, sc->g[1] = -g, sc->gamma = 7.0, sc->c0_in = c0, sc->nu = 1e-6;
    snprintf(sc->preset, sizeof sc->preset, "test");
    sc->dx = dx, sc->h_over_dx = 1.3, sc->cfl = 0.2;
    sc->kernel = KERNEL_CUBIC_SPLINE, sc->visc = VISC_ARTIFICIAL, sc->alpha = 0.1, sc->beta = 0.0;
    sc->boundary = BOUNDARY_REPULSIVE, sc->density = DENSITY_CONTINUITY, sc->delta = 0.1;
    sc->integrator = INTEGRATOR_RK2, sc->smoothing = SMOOTHING_CONSTANT;
    sc->chk_energy = 0.01, sc->chk_mach = 1.0, sc->chk_density = 0.2; /* SCENE.md defaults */
    sc->t_end = 1.0, sc->snapshot_interval = 1.0, sc->probe_interval = 1.0;
    sc->domain[0] = -20 * L, sc->domain[1] = -20 * L, sc->domain[2] = 20 * L, sc->domain[3] = 20 * L;
    sc->nfluids = 1;
    sc->fluids = calloc(1, sizeof(FluidRegion));
    sc->fluids[0].nv = 4;
    sc->fluids[0].poly = malloc(8 * sizeof(double));
    double v[8] = {0, 0, L, 0, L, L, 0, L};
    memcpy(sc->fluids[0].poly, v, sizeof v);
    sc->fluids[0].free_surface = L;
}

/* the derivatives of the gather loop and of the symmetric loop at the current state: their largest differences,
 * relative to the largest |a| and |d rho/dt| (ea, ed), and of max |mu| (em, absolute) */
static inline void t_sym_vs_gather(Sim *s, double *ea, double *ed, double *em)
{
    Particles *P = &s->P;
    const int n = P->n;
    double *a = malloc(sizeof(double) * 4 * (size_t)n);
    forces_compute_mode(s, 0);
    for (int i = 0; i < n; i++) a[4 * i] = P->ax[i], a[4 * i + 1] = P->ay[i], a[4 * i + 2] = P->drho[i], a[4 * i + 3] = P->mumax[i];
    forces_compute_mode(s, 1);
    double amax = 0, dmax = 0;
    *ea = *ed = *em = 0;
    for (int i = 0; i < n; i++) {
        amax = fmax(amax, hypot(a[4 * i], a[4 * i + 1])), dmax = fmax(dmax, fabs(a[4 * i + 2]));
        *ea = fmax(*ea, hypot(P->ax[i] - a[4 * i], P->ay[i] - a[4 * i + 1]));
        *ed = fmax(*ed, fabs(P->drho[i] - a[4 * i + 2]));
        *em = fmax(*em, fabs(P->mumax[i] - a[4 * i + 3]));
    }
    *ea /= amax, *ed /= dmax;
    free(a);
}

static inline int t_sim(Sim *s, const Scene *sc)
{
    memset(s, 0, sizeof *s);
    s->sc = *sc;
    s->threads = 1;
    particles_alloc(&s->P, 1024);
    particles_alloc(&s->S, 1024);
    char err[512];
    int r = sim_setup(s, err, sizeof err);
    if (r) printf("setup: %s\n", err);
    return r;
}

#endif
