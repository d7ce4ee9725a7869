/* refine.c: two levels of particles. Inside the scene's refinement boxes the particles are of the fine level:
 * spacing dx / 2, mass rho0 dx^2 / 4, smoothing length h / 2; elsewhere of the coarse one (dx, rho0 dx^2, h).
 * The pair loops then take h_ij = (h_i + h_j) / 2 for each pair (forces_pairs.h, FL_VARH; the symmetric
 * mean keeps Eqs. 9-10 antisymmetric, so momentum and mass stay conserved; Vacondio et al. 2013, Sect. 2).
 * A coarse fluid particle that enters a box is split into four fine ones on the square of its own lattice
 * cell, at (+-dx/4, +-dx/4) from it, each with a quarter of its mass and its velocity, density and
 * derivatives (Feldman & Bonet 2007: the square pattern with separation dx / 2 is the lattice the fine level
 * starts on, so the split adds no gap and no overlap to a lattice-like neighbourhood). Mass and momentum are
 * kept exactly. Fine particles are never merged: the scenes this serves (a weir, a channel) carry the water
 * from the coarse reservoir through the boxes to an outlet. Wall particles are of the level where they lie
 * (setup.c): inside a box at the fine spacing, in as many layers as the coarse support needs, so that a
 * coarse particle beside a box sees a wall as deep as its kernel. */
#include <math.h>

#include "sph.h"

int refine_inside(const Scene *sc, double x, double y)
{
    for (int k = 0; k < sc->nrefine; k++) {
        const double *b = sc->refine[k].box;
        if (x >= b[0] && x <= b[2] && y >= b[1] && y <= b[3]) return 1;
    }
    return 0;
}

int refine_split(Sim *s)
{
    if (!s->varh) return 0;
    Particles *P = &s->P;
    const int n = P->n;
    const double hc = s->h, off = 0.5 * s->dx_fine;
    int split = 0;
    for (int i = 0; i < n; i++) {
        if (P->kind[i] != KIND_FLUID || !(P->hs[i] >= hc) || !refine_inside(&s->sc, P->x[i], P->y[i])) continue;
        const double x = P->x[i], y = P->y[i];
        double xs[4], ys[4];
        int blocked = 0;
        for (int q = 0; q < 4; q++) {
            xs[q] = x + ((q & 1) ? off : -off), ys[q] = y + ((q & 2) ? off : -off);
            blocked |= walls_path_crosses(s, x, y, xs[q], ys[q]);
        }
        if (blocked) continue; /* beside a wall corner: it splits once it has moved clear (next steps) */
        const double m = 0.25 * P->msph[i];
        const double vx = P->vx[i], vy = P->vy[i], rho = P->rho[i];
        const double ax = P->ax[i], ay = P->ay[i], dr = P->drho[i];
        for (int q = 1; q < 4; q++) {
            const int j = particles_add(s, xs[q], ys[q], vx, vy, rho, KIND_FLUID, -1);
            P = &s->P; /* particles_add may have moved the arrays */
            P->msph[j] = m, P->hs[j] = s->h_min;
            P->ax[j] = ax, P->ay[j] = ay, P->drho[j] = dr;
            P->p[j] = P->p[i], P->pr2[j] = P->pr2[i], P->c[j] = P->c[i], P->irho[j] = P->irho[i];
        }
        P->x[i] = xs[0], P->y[i] = ys[0], P->x0[i] = xs[0], P->y0[i] = ys[0];
        P->msph[i] = m, P->hs[i] = s->h_min;
        P->xr[i] = P->yr[i] = HUGE_VAL; /* moved: the next cells_update rebuilds */
        split++;
    }
    s->n_split += split;
    return split;
}
