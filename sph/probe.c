/* probe.c: free-surface elevation at a station.
 * Method: the fluid particles in the strip |x_i - x| < dx are sorted by height; starting from the lowest,
 * the column is followed upwards while consecutive particles are less than 2 dx apart (a larger gap means
 * spray or a detached jet above the column); the surface is the top of that column plus dx/2 (a particle
 * stands for a dx x dx square). NaN if the strip holds no fluid particle (dry). */
#include <math.h>
#include <stdlib.h>

#include "sph.h"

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
