/* cells.c: cell list with cells of side 2h + m (the kernel support plus a skin m); particles are physically
 * reordered by cell at every rebuild (counting sort, O(N)), so each row of 3 neighbour cells is one
 * contiguous range. A build is kept while it still holds every pair (a Verlet skin: Verlet 1967; LAMMPS'
 * neighbor skin): two particles within 2h of each other, each within m/2 of its position at the build, were
 * within 2h + m at the build, so in each other's 3 x 3 cells. Between builds the particles keep their order
 * and their cell of the build (the pair loops, the wall lists and contacts use it); removed particles stay in
 * place, moved out of every support, until the next build drops them. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "sph.h"

void cells_init(CellList *cl, double x0, double y0, double x1, double y1, double size)
{
    cl->x0 = x0, cl->y0 = y0, cl->size = size;
    /* in range for every scene limits.c accepted (cells <= SPH_MAX_CELLS) */
    cl->nx = sph_icount(ceil((x1 - x0) / size)) + 1;
    cl->ny = sph_icount(ceil((y1 - y0) / size)) + 1;
    size_t nc = (size_t)cl->nx * (size_t)cl->ny;
    cl->start = sph_calloc(nc + 1, sizeof(int), "the cell list");
    cl->count = sph_calloc(nc + 1, sizeof(int), "the cell list");
}

void cells_free(CellList *cl)
{
    free(cl->start);
    free(cl->count);
    memset(cl, 0, sizeof *cl);
}

/* cell of a point, -1 outside the box (never for the rows/cols 0 and n-1: they stay empty margins) */
int cells_index(const CellList *cl, double x, double y)
{
    double fx = (x - cl->x0) / cl->size, fy = (y - cl->y0) / cl->size;
    if (!(fx >= 1.0 && fy >= 1.0 && fx < cl->nx - 1 && fy < cl->ny - 1)) return -1;
    return (int)fy * cl->nx + (int)fx;
}

int cells_rebuild(Sim *s)
{
    Particles *P = &s->P, *S = &s->S;
    CellList *cl = &s->cl;
    const int nc = cl->nx * cl->ny;
    const int n = P->n;
    int dropped = 0;
    memset(cl->count, 0, sizeof(int) * (size_t)(nc + 1));
    for (int i = 0; i < n; i++) {
        int c = P->kind[i] == KIND_REMOVED ? -1 : cells_index(cl, P->x[i], P->y[i]);
        if (c < 0 && P->kind[i] != KIND_REMOVED) dropped++;
        P->cell[i] = c;
        if (c >= 0) cl->count[c]++;
    }
    int acc = 0;
    for (int c = 0; c < nc; c++) {
        cl->start[c] = acc;
        acc += cl->count[c];
        cl->count[c] = cl->start[c];
    }
    cl->start[nc] = acc;
    /* destination of each particle (stable); removed ones go past the end and are dropped */
    int *perm = S->cell; /* scratch */
    int tail = acc;
    for (int i = 0; i < n; i++) perm[i] = P->cell[i] >= 0 ? cl->count[P->cell[i]]++ : tail++;
    /* one parallel loop moves every array (few barriers: they are costly on a shared machine); the
     * derivatives travel too, for the symplectic scheme that reuses the accelerations of the last step */
#pragma omp parallel for schedule(static)
    for (int k = 0; k < n; k++) {
        const int d = perm[k];
        S->x[d] = P->x[k], S->y[d] = P->y[k], S->vx[d] = P->vx[k], S->vy[d] = P->vy[k], S->rho[d] = P->rho[k];
        S->msph[d] = P->msph[k], S->rep[d] = P->rep[k], S->kind[d] = P->kind[k], S->inlet[d] = P->inlet[k];
        S->hs[d] = P->hs[k];
        S->id[d] = P->id[k], S->ax[d] = P->ax[k], S->ay[d] = P->ay[k], S->drho[d] = P->drho[k];
        S->xr[d] = P->x[k], S->yr[d] = P->y[k]; /* the build position */
    }
    /* swap every array except the scratch cell index */
    int *keep = P->cell;
    Particles tmp = *P;
    *P = *S;
    *S = tmp;
    S->cell = P->cell;
    P->cell = keep;
    P->n = acc;
    S->n = 0;
    cl->gen++; /* the pair list of the last build is stale (forces.c) */
    P->cap = S->cap = tmp.cap;
    /* the cell of each sorted particle: the pair loops use it (not the moving position) */
    for (int c = 0; c < nc; c++)
        for (int k = cl->start[c]; k < cl->start[c + 1]; k++) P->cell[k] = c, P->celld[k] = c;
    return dropped;
}

/* Rebuild when a particle (not a removed one) is more than SPH_CELL_REBUILD m from its build position, or was
 * added since. The time step keeps a particle within 0.4 m / 2 = 0.2 m of its start-of-step position up to
 * the last force evaluation of a step (rk2's midpoint, integrator.c), so 0.3 m + 0.2 m stays within m / 2. */
int cells_update(Sim *s)
{
    const Particles *P = &s->P;
    const int n = P->n;
    const double m = s->cl.size - 2.0 * s->h; /* the skin [m] */
    const double lim = SPH_CELL_REBUILD * m, lim2 = lim * lim;
    int stale = 0;
#pragma omp parallel for schedule(static) reduction(| : stale)
    for (int i = 0; i < n; i++) {
        const double dx = P->x[i] - P->xr[i], dy = P->y[i] - P->yr[i];
        stale |= P->kind[i] != KIND_REMOVED && !(dx * dx + dy * dy <= lim2); /* NaN and HUGE_VAL: stale */
    }
    if (!stale) return 0;
    cells_rebuild(s);
    s->cell_builds++;
    return 1;
}
