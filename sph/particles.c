/* particles.c: structure-of-arrays storage. Growth (inlets) doubles the capacity, outside the pair loops. */
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "sph.h"

static void out_of_memory(size_t bytes, const char *what)
{
    fprintf(stderr, "sph: out of memory: %zu bytes for %s\n", bytes, what);
    exit(1);
}

void *sph_alloc(size_t bytes, const char *what)
{
    void *p = malloc(bytes ? bytes : 1);
    if (!p) out_of_memory(bytes, what);
    return p;
}

void *sph_calloc(size_t n, size_t size, const char *what)
{
    void *p = calloc(n ? n : 1, size ? size : 1);
    if (!p) out_of_memory(n * size, what);
    return p;
}

void *sph_realloc(void *p, size_t bytes, const char *what)
{
    void *q = realloc(p, bytes ? bytes : 1);
    if (!q) out_of_memory(bytes, what);
    return q;
}

int sph_icount(double v)
{
    if (!(v > 0.0)) return 0;
    if (v >= (double)INT_MAX) return INT_MAX;
    return (int)v;
}

#define DARRAYS(P) &P->x, &P->y, &P->vx, &P->vy, &P->rho, &P->x0, &P->y0, &P->vx0, &P->vy0, &P->rho0s, \
    &P->ax, &P->ay, &P->drho, &P->p, &P->pr2, &P->c, &P->msph, &P->rep, &P->mumax, &P->irho, &P->celld, \
    &P->xr, &P->yr, &P->hs
#define NDARRAYS 24

static void *grow(void *p, size_t n)
{
    return sph_realloc(p, n, "the particle arrays");
}

static void resize(Particles *P, int cap)
{
    double **d[NDARRAYS] = {DARRAYS(P)};
    for (int k = 0; k < NDARRAYS; k++) *d[k] = grow(*d[k], sizeof(double) * (size_t)cap);
    P->kind = grow(P->kind, (size_t)cap);
    P->inlet = grow(P->inlet, (size_t)cap);
    P->id = grow(P->id, sizeof(int64_t) * (size_t)cap);
    P->cell = grow(P->cell, sizeof(int) * (size_t)cap);
    P->cap = cap;
}

void particles_alloc(Particles *P, int cap)
{
    memset(P, 0, sizeof *P);
    resize(P, cap < 16 ? 16 : cap);
}

void particles_free(Particles *P)
{
    double **d[NDARRAYS] = {DARRAYS(P)};
    for (int k = 0; k < NDARRAYS; k++) free(*d[k]);
    free(P->kind);
    free(P->inlet);
    free(P->id);
    free(P->cell);
    memset(P, 0, sizeof *P);
}

void particles_reserve(Sim *s, int need)
{
    need += SPH_PAD; /* room for the padding read by the pair loops */
    if (need <= s->P.cap) return;
    int cap = s->P.cap;
    /* doubling stops at the largest int capacity (limits.c refuses scenes anywhere near it) */
    while (cap < need) cap = cap > INT_MAX / 2 ? INT_MAX : 2 * cap;
    resize(&s->P, cap);
    resize(&s->S, cap);
}

void particles_set_capacity(Sim *s, int cap)
{
    resize(&s->P, cap);
    resize(&s->S, cap);
}

int particles_add(Sim *s, double x, double y, double vx, double vy, double rho, int kind, int inlet, int fine)
{
    particles_reserve(s, s->P.n + 1);
    Particles *P = &s->P;
    int i = P->n++;
    P->x[i] = x, P->y[i] = y, P->vx[i] = vx, P->vy[i] = vy, P->rho[i] = rho;
    P->x0[i] = x, P->y0[i] = y, P->vx0[i] = vx, P->vy0[i] = vy, P->rho0s[i] = rho;
    P->xr[i] = P->yr[i] = HUGE_VAL; /* in no cell yet: the next cells_update rebuilds */
    P->ax[i] = P->ay[i] = P->drho[i] = 0.0;
    P->p[i] = P->pr2[i] = 0.0, P->c[i] = s->c0, P->mumax[i] = 0.0;
    P->kind[i] = (int8_t)kind;
    P->inlet[i] = (int8_t)inlet;
    P->id[i] = s->next_id++;
    double msph = s->mass, rep = 0.0;
    if (kind == KIND_BOUNDARY) boundary_particle(s, &msph, &rep); /* the boundary treatment's wall particle */
    double hs = s->h;
    if (s->varh && fine) hs = refine_h(s, x, y), msph *= 0.25; /* refine.c: the fine level */
    P->hs[i] = hs;
    P->msph[i] = msph;
    P->rep[i] = rep;
    P->cell[i] = 0;
    return i;
}

/* Fill the SPH_PAD entries after the last particle with harmless values (far away, no mass): the pair loops
 * run their contiguous ranges up to a multiple of the vector length and may read them. */
void particles_pad(Particles *P, double rho0)
{
    for (int i = P->n; i < P->n + SPH_PAD && i < P->cap; i++) {
        P->x[i] = P->y[i] = 1e30;
        P->vx[i] = P->vy[i] = 0.0;
        P->rho[i] = rho0, P->irho[i] = 1.0 / rho0;
        P->p[i] = P->pr2[i] = P->c[i] = P->msph[i] = P->rep[i] = 0.0;
        P->hs[i] = 0.0; /* with r > 1e29 its pairs are outside every support */
        P->celld[i] = 1e30;
        P->kind[i] = KIND_REMOVED;
    }
}
