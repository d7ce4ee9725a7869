/* volume.c: periodic volume correction of the continuity density (numerics.volume_relax).
 * The continuity density (Eq. 9) does not see the particles' spacing: in a long weir run the particles of
 * the reservoir pack a few per cent closer than their density says (counted: +4 % in 16 s at dx = 0.04 m,
 * B1), so the discrete water has lost that much volume and its free surface stands lower than its own
 * pressure field says. Every VOLUME_EVERY steps this pulls the density of each fluid particle whose kernel
 * support is full (not within about h of a free surface: sum_j V_j W_ij >= VOLUME_FULL) towards the particle
 * number density rho0 sum_j W_ij / C (C: the same sum on the initial lattice, so an undisturbed lattice is
 * left alone), by the fraction omega = VOLUME_EVERY dt / tau of the ratio, smoothed over the neighbours
 * (Shepard average) so that the particle-scale scatter of the kernel sum does not enter the pressure:
 *     rho_i <- rho_i [1 + omega (<rho_sum / rho>_i - 1)],  tau = numerics.volume_relax [s].
 * A periodic partial re-initialisation (Colagrossi & Landrini 2003 re-initialise fully with an MLS/Shepard
 * density, which keeps the volume error); it keeps no state between steps. */
#include <math.h>
#include <stdlib.h>

#include "sph.h"

#define VOLUME_EVERY 10   /* steps between corrections */
#define VOLUME_FULL 0.97  /* sum_j V_j W_ij of a particle with a full support [-] */

static double volume_W(const Sim *s, double r)
{
    return kernel_W(s->sc.kernel, r / s->h, s->h);
}

/* the kernel sum of an undisturbed lattice of spacing dx, sum_j W_ij dx^2 [-] (about 1) */
double volume_lattice_sum(const Sim *s)
{
    const double dx = s->sc.dx;
    const int n = (int)ceil(2.0 * s->h / dx) + 1;
    double sum = 0.0;
    for (int i = -n; i <= n; i++)
        for (int j = -n; j <= n; j++) sum += volume_W(s, dx * hypot(i, j));
    return sum * dx * dx;
}

void volume_correct(Sim *s)
{
    if (!(s->sc.volume_relax > 0.0) || s->step % VOLUME_EVERY != 0 || s->step == 0) return;
    Particles *P = &s->P;
    const CellList *cl = &s->cl;
    const int n = P->n, nx = cl->nx;
    const double R2 = 4.0 * s->h * s->h;
    const double C = s->lattice_sum, omega = fmin(1.0, VOLUME_EVERY * s->dt / s->sc.volume_relax);
    double *ratio = malloc(sizeof(double) * (size_t)(n + 1)), *full = malloc(sizeof(double) * (size_t)(n + 1));
    double *smooth = malloc(sizeof(double) * (size_t)(n + 1));
    if (!ratio || !full || !smooth) {
        free(ratio), free(full), free(smooth);
        return; /* no memory for the correction: skip it this time (it is a correction, not the state) */
    }
    /* pass 1: number density and support of each fluid particle (cells of the last build, sorted) */
#pragma omp parallel for schedule(static)
    for (int i = 0; i < n; i++) {
        ratio[i] = 1.0, full[i] = 0.0;
        if (P->kind[i] != KIND_FLUID) continue;
        const int c = P->cell[i];
        double sw = 0.0, sv = 0.0;
        for (int row = c - nx; row <= c + nx; row += nx)
            for (int j = cl->start[row - 1]; j < cl->start[row + 2]; j++) {
                if (P->msph[j] <= 0.0) continue; /* repulsive walls carry no SPH mass */
                const double dx = P->x[i] - P->x[j], dy = P->y[i] - P->y[j], r2 = dx * dx + dy * dy;
                if (r2 >= R2) continue;
                const double w = volume_W(s, sqrt(r2));
                sw += P->msph[j] * w;
                sv += P->msph[j] / P->rho[j] * w;
            }
        if (sv >= VOLUME_FULL) full[i] = 1.0, ratio[i] = sw / (C * P->rho[i]);
    }
    /* pass 2: Shepard average of the ratio over the full-support neighbours, then the partial reset */
#pragma omp parallel for schedule(static)
    for (int i = 0; i < n; i++) {
        smooth[i] = 1.0;
        if (full[i] == 0.0) continue;
        const int c = P->cell[i];
        double sr = 0.0, sv = 0.0;
        for (int row = c - nx; row <= c + nx; row += nx)
            for (int j = cl->start[row - 1]; j < cl->start[row + 2]; j++) {
                if (full[j] == 0.0) continue;
                const double dx = P->x[i] - P->x[j], dy = P->y[i] - P->y[j], r2 = dx * dx + dy * dy;
                if (r2 >= R2) continue;
                const double v = P->msph[j] / P->rho[j] * volume_W(s, sqrt(r2));
                sr += v * ratio[j], sv += v;
            }
        if (sv > 0.0) smooth[i] = sr / sv;
    }
#pragma omp parallel for schedule(static)
    for (int i = 0; i < n; i++)
        if (full[i] != 0.0) P->rho[i] *= 1.0 + omega * (smooth[i] - 1.0);
    free(ratio), free(full), free(smooth);
}
