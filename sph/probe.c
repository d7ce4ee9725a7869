/* probe.c: free-surface elevation at a station.
 * Method: the fluid particles in the strip |x_i - x| < dx are sorted by height; starting from the lowest,
 * the column is followed upwards while consecutive particles are less than 2 dx apart (a larger gap means
 * spray or a detached jet above the column); the surface is the top of that column plus dx/2 (a particle
 * stands for a dx x dx square). NaN if the strip holds no fluid particle (dry). With refinement boxes
 * (refine.c) the strip and the gaps keep the coarse dx; a fine top particle adds dx / 4. */
#include <math.h>
#include <stdlib.h>

#include "sph.h"

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* the fluid heights of the strip into buf (grown as needed); returns how many */
static int strip_add(const Particles *P, int i0, int i1, double x, double dx, double **buf, int *cap, int m)
{
    for (int i = i0; i < i1; i++) {
        if (P->kind[i] != KIND_FLUID || fabs(P->x[i] - x) >= dx) continue;
        if (m == *cap) {
            *cap = *cap ? 2 * *cap : 1024;
            *buf = sph_realloc(*buf, sizeof(double) * (size_t)*cap, "the probe strip");
        }
        (*buf)[m++] = P->y[i];
    }
    return m;
}

/* the height of the top particle of the column of heights buf (m of them) that starts at the lowest */
static double probe_column(double *buf, int m, double dx)
{
    qsort(buf, (size_t)m, sizeof(double), cmp_double);
    int k = 0;
    while (k + 1 < m && buf[k + 1] - buf[k] < 2.0 * dx) k++;
    return buf[k];
}

double probe_surface(const Sim *s, double x)
{
    const Particles *P = &s->P;
    const CellList *cl = &s->cl;
    const double dx = s->sc.dx;
    static double *buf = NULL; /* grows once to the strip size, reused */
    static int cap = 0;
    int m = 0;
    const int nc = cl->nx * cl->ny, built = cl->start ? cl->start[nc] : 0;
    /* the particles of the last cell build lie in the cell columns of the strip widened by one cell (none has
     * moved half the skin since: cells.c), the ones added since after them: the strip's particles, found
     * without visiting every particle; sorted below, so the order they are found in does not matter */
    if (built > 0 && built <= P->n) {
        int c0 = (int)floor((x - dx - cl->size - cl->x0) / cl->size), c1 = (int)floor((x + dx + cl->size - cl->x0) / cl->size);
        c0 = c0 < 0 ? 0 : c0, c1 = c1 > cl->nx - 1 ? cl->nx - 1 : c1;
        for (int row = 0; row < cl->ny && c0 <= c1; row++)
            m = strip_add(P, cl->start[row * cl->nx + c0], cl->start[row * cl->nx + c1 + 1], x, dx, &buf, &cap, m);
        m = strip_add(P, built, P->n, x, dx, &buf, &cap, m);
    } else {
        m = strip_add(P, 0, P->n, x, dx, &buf, &cap, m);
    }
    if (m == 0) return NAN;
    const double top = probe_column(buf, m, dx);
    if (s->varh) /* the top particle's own spacing (refine.c): a fine one stands for a square of dx / 2 */
        for (int i = 0; i < P->n; i++)
            if (P->kind[i] == KIND_FLUID && P->y[i] == top && fabs(P->x[i] - x) < dx && sph_fine(s, i))
                return top + 0.5 * s->dx_fine;
    return top + 0.5 * dx;
}

