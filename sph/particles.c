/* particles.c: structure-of-arrays storage. Growth (inlets) doubles the capacity, outside the pair loops. */
#include <stdlib.h>
#include <string.h>

#include "sph.h"

#define DARRAYS(P) &P->x, &P->y, &P->vx, &P->vy, &P->rho, &P->x0, &P->y0, &P->vx0, &P->vy0, &P->rho0s, \
    &P->ax, &P->ay, &P->drho, &P->p, &P->pr2, &P->c, &P->msph, &P->rep, &P->mumax, &P->irho, &P->celld
#define NDARRAYS 21

static void *grow(void *p, size_t n)
{
    void *q = realloc(p, n ? n : 1);
    if (!q) abort();
    return q;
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
    while (cap < need) cap *= 2;
    resize(&s->P, cap);
    resize(&s->S, cap);
}

int particles_add(Sim *s, double x, double y, double vx, double vy, double rho, int kind, int inlet)
{
    particles_reserve(s, s->P.n + 1);
    Particles *P = &s->P;
    int i = P->n++;
    P->x[i] = x, P->y[i] = y, P->vx[i] = vx, P->vy[i] = vy, P->rho[i] = rho;
    P->x0[i] = x, P->y0[i] = y, P->vx0[i] = vx, P->vy0[i] = vy, P->rho0s[i] = rho;
    P->ax[i] = P->ay[i] = P->drho[i] = 0.0;
    P->p[i] = P->pr2[i] = 0.0, P->c[i] = s->c0, P->mumax[i] = 0.0;
    P->kind[i] = (int8_t)kind;
    P->inlet[i] = (int8_t)inlet;
    P->id[i] = s->next_id++;
    int repwall = kind == KIND_BOUNDARY && s->sc.boundary == BOUNDARY_REPULSIVE;
    P->msph[i] = repwall ? 0.0 : s->mass;
    P->rep[i] = repwall ? 1.0 : 0.0;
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
        P->celld[i] = 1e30;
        P->kind[i] = KIND_REMOVED;
    }
}
