/* probe.c: free-surface elevation at a station and whole-run diagnostics.
 * Method: the fluid particles in the strip |x_i - x| < dx are sorted by height; starting from the lowest,
 * the column is followed upwards while consecutive particles are less than 2 dx apart (a larger gap means
 * spray or a detached jet above the column); the surface is the top of that column plus dx/2 (a particle
 * stands for a dx x dx square). NaN if the strip holds no fluid particle (dry). */
#include <math.h>
#include <stdlib.h>

#include "sph.h"
#include "boundary_repulsive.h"

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

double probe_surface(const Sim *s, double x)
{
    const Particles *P = &s->P;
    const double dx = s->sc.dx;
    static double *buf = NULL; /* grows once to the strip size, reused */
    static int cap = 0;
    int m = 0;
    for (int i = 0; i < P->n; i++) {
        if (P->kind[i] != KIND_FLUID || fabs(P->x[i] - x) >= dx) continue;
        if (m == cap) {
            cap = cap ? 2 * cap : 1024;
            buf = realloc(buf, sizeof(double) * (size_t)cap);
        }
        buf[m++] = P->y[i];
    }
    if (m == 0) return NAN;
    qsort(buf, (size_t)m, sizeof(double), cmp_double);
    int k = 0;
    while (k + 1 < m && buf[k + 1] - buf[k] < 2.0 * dx) k++;
    return buf[k] + 0.5 * dx;
}

/* Lennard-Jones energy stored between the fluid and repulsive wall particles, sum m U(r_ib) [J/m], over the
 * cell list of the last rebuild (wall particles do not move; each fluid particle's cell is recomputed
 * from its position) */
static double repulsive_energy(const Sim *s)
{
    const Particles *P = &s->P;
    const CellList *cl = &s->cl;
    const double r02 = s->r0 * s->r0;
    double e = 0.0;
    for (int i = 0; i < P->n; i++) {
        if (P->kind[i] != KIND_FLUID) continue;
        const int c = cells_index(cl, P->x[i], P->y[i]);
        if (c < 0) continue;
        for (int dy = -1; dy <= 1; dy++) {
            const int row = c + dy * cl->nx;
            for (int k = cl->start[row - 1]; k < cl->start[row + 2]; k++) {
                if (P->kind[k] != KIND_BOUNDARY || P->rep[k] == 0.0) continue;
                const double rx = P->x[i] - P->x[k], ry = P->y[i] - P->y[k], r2 = rx * rx + ry * ry;
                if (r2 > 0.0) e += s->mass * repulsive_potential(s->D, r2, r02);
            }
        }
    }
    return e;
}

void sim_diagnostics(const Sim *s, Diagnostics *d)
{
    const Particles *P = &s->P;
    const double rho0 = s->sc.rho0, m = s->mass;
    const double gx = s->sc.g[0], gy = s->sc.g[1];
    int nf = 0, iv = -1, ir = -1;
    double ek = 0.0, ep = 0.0, ei = 0.0, v2 = -1.0, re = -1.0;
    for (int i = 0; i < P->n; i++) {
        const int k = P->kind[i];
        if (k == KIND_FLUID) {
            nf++;
            const double w2 = P->vx[i] * P->vx[i] + P->vy[i] * P->vy[i];
            ek += 0.5 * m * w2;
            ep += m * (-(gx * P->x[i] + gy * P->y[i]) - s->gnorm * s->z_ref); /* m |g| (z - z_ref) */
            const double e = fabs(P->rho[i] / rho0 - 1.0);
            if (w2 > v2) v2 = w2, iv = i;
            if (e > re) re = e, ir = i;
        }
        /* internal energy wherever the density evolves: fluid, and dynamic wall particles (fixed, so
         * their share of the pair work is stored there; Crespo et al. 2007) */
        if (k == KIND_FLUID || (k == KIND_BOUNDARY && P->rep[i] == 0.0 && s->sc.boundary == BOUNDARY_DYNAMIC))
            ei += m * tait_energy(P->rho[i], rho0, s->B, s->sc.gamma);
    }
    if (s->sc.boundary == BOUNDARY_REPULSIVE && s->cl.start) ei += repulsive_energy(s);
    ei += contact_energy(s); /* the wall-contact potential (boundary_contact.h) */
    d->nfluid = nf, d->ekin = ek, d->energy = ek + ep + ei;
    d->vmax = nf ? sqrt(v2) : 0.0, d->rho_err = nf ? re : 0.0;
    d->ivmax = iv, d->irho = ir;
}
