/* contact.c: the wall-contact force (boundary_contact.h) over the wall segments registered near each cell
 * (walls_index). Each polyline vertex belongs to the segment that ends there, so a particle beside a convex
 * corner is pushed once, radially from the vertex; beside a concave corner both faces push. */
#include <math.h>

#include "sph.h"
#include "boundary_contact.h"

/* segment q starts at the end of segment q - 1 of the same wall (its first vertex is owned there) */
static int has_predecessor(const Sim *s, int q)
{
    if (q > 0 && s->segw[q - 1] == s->segw[q]) return 1;
    const Wall *w = &s->sc.walls[s->segw[q]]; /* the first segment: owned only where the polyline closes */
    return w->nv > 2 && w->pts[0] == w->pts[2 * w->nv - 2] && w->pts[1] == w->pts[2 * w->nv - 1];
}

/* the force on fluid particle i, per unit mass; returns the contact potential per unit mass [m^2/s^2] */
static double contact_one(const Sim *s, int i, int c, double rc, double *fx, double *fy)
{
    const Particles *P = &s->P;
    const double hi = P->hs[i]; /* the particle's level (refine.c) */
    rc *= hi / s->h;            /* the range in the particle's own spacing */
    const double rc2 = rc * rc, kc = (s->c0 / hi) * (s->c0 / hi); /* boundary_contact.h */
    double ax = 0.0, ay = 0.0, u = 0.0;
    for (int k = s->segstart[c]; k < s->segstart[c + 1]; k++) {
        const int q = s->seglist[k];
        double ox, oy, side;
        const double t = contact_nearest(s->seg + 4 * q, P->x[i], P->y[i], &ox, &oy, &side);
        const double d2 = ox * ox + oy * oy;
        if (d2 >= rc2 || d2 <= 0.0) continue;
        if (t == 0.0 && has_predecessor(s, q)) continue; /* that vertex is the previous segment's */
        if (t > 0.0 && t < 1.0 && side < 0.0) continue;   /* on the solid side: crossed, not pushed */
        double U;
        const double kf = contact_factor(kc, d2, rc, &U);
        ax += kf * ox, ay += kf * oy;
        u += U;
    }
    *fx = ax, *fy = ay;
    return u;
}

void contact_forces(Sim *s)
{
    if (!(s->sc.wall_contact > 0.0) || !s->nseg) return;
    Particles *P = &s->P;
    const int n = P->n;
    const double rc = s->sc.wall_contact * s->sc.dx;
#pragma omp parallel for schedule(static)
    for (int i = 0; i < n; i++) {
        if (P->kind[i] != KIND_FLUID) continue;
        const int c = P->cell[i];
        if (s->segstart[c] == s->segstart[c + 1]) continue;
        double fx, fy;
        contact_one(s, i, c, rc, &fx, &fy);
        P->ax[i] += fx, P->ay[i] += fy;
    }
}

double contact_energy(const Sim *s)
{
    if (!(s->sc.wall_contact > 0.0) || !s->nseg || !s->cl.start) return 0.0;
    const Particles *P = &s->P;
    const double rc = s->sc.wall_contact * s->sc.dx;
    double e = 0.0;
    for (int i = 0; i < P->n; i++) {
        if (P->kind[i] != KIND_FLUID) continue;
        const int c = cells_index(&s->cl, P->x[i], P->y[i]);
        if (c < 0 || s->segstart[c] == s->segstart[c + 1]) continue;
        double fx, fy;
        e += P->msph[i] * contact_one(s, i, c, rc, &fx, &fy);
    }
    return e;
}
