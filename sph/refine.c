/* refine.c: two levels of particles. Inside the scene's refinement boxes the particles are of the fine level:
 * spacing dx / 2, mass rho0 dx^2 / 4, smoothing length h / 2, graded up to h across a band at the edge of the
 * boxes' union (refine_h, below); elsewhere of the coarse one (dx, rho0 dx^2, h). A particle's level is its mass.
 * The pair loops then take h_ij = (h_i + h_j) / 2 for each pair (forces_pairs.h, FL_VARH; the symmetric
 * mean keeps Eqs. 9-10 antisymmetric, so momentum and mass stay conserved; Vacondio et al. 2013, Sect. 2).
 * A coarse fluid particle that enters a box is split into four fine ones on the square of its own lattice
 * cell, at (+-dx/4, +-dx/4) from it, each with a quarter of its mass and its velocity, density and
 * derivatives (Feldman & Bonet 2007: the square pattern with separation dx / 2 is the lattice the fine level
 * starts on, so the split adds no gap and no overlap to a lattice-like neighbourhood). Mass and momentum are
 * kept exactly. Fine particles are never merged: the scenes this serves (a weir, a channel) carry the water
 * from the coarse reservoir through the boxes to an outlet. Wall particles are of the level where they lie
 * (setup.c): inside a box at the fine spacing, in as many layers as the coarse support needs, so that a
 * coarse particle beside a box sees a wall as deep as its kernel.
 * The boxes' edges are first moved to the nearest cell boundaries of the coarse lattice (refine_snap): the
 * fluid lattice decides a particle's level by the centre of its coarse cell, a wall particle by its own
 * position, and the two rules agree only where no edge runs through a cell. Where an edge ran between a
 * wall's fine and coarse rows, each pass dropped its own row of the cell (the plate's face, where the crest
 * zone ends above the floor: no wall over a quarter of the wall line, the kernel sum there 10 % short). */
#include <math.h>
#include <stdlib.h>

#include "sph.h"

int refine_inside(const Scene *sc, double x, double y)
{
    for (int k = 0; k < sc->nrefine; k++) {
        const double *b = sc->refine[k].box;
        if (x >= b[0] && x <= b[2] && y >= b[1] && y <= b[3]) return 1;
    }
    return 0;
}

/* the lattice's cell boundary nearest to e: origin o, spacing dx; a cell whose centre lies on the box's edge is
 * inside (refine_inside's >=): lo rounds such an edge down, hi up */
static double snap_edge(double e, double o, double dx, int hi)
{
    if (!isfinite(e)) return e;
    const double u = (e - o) / dx;
    return o + dx * (hi ? floor(u + 0.5) : ceil(u - 0.5));
}

void refine_snap(Sim *s)
{
    Scene *sc = &s->sc;
    if (!s->varh) return;
    double o[2] = {sc->domain[0], sc->domain[1]}; /* the first fluid region's lattice (setup.c), else the domain's */
    if (sc->nfluids > 0) {
        double bb[4];
        polygon_bbox(sc->fluids[0].poly, sc->fluids[0].nv, bb);
        o[0] = bb[0], o[1] = bb[1];
    }
    for (int k = 0; k < sc->nrefine; k++) {
        double *b = sc->refine[k].box;
        for (int q = 0; q < 4; q++) b[q] = snap_edge(b[q], o[q & 1], sc->dx, q >= 2);
    }
}

int refine_split(Sim *s)
{
    if (!s->varh) return 0;
    Particles *P = &s->P;
    const int n = P->n;
    const double off = 0.5 * s->dx_fine;
    int split = 0;
    for (int i = 0; i < n; i++) {
        if (P->kind[i] != KIND_FLUID || sph_fine(s, i) || !refine_inside(&s->sc, P->x[i], P->y[i])) continue;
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
            const int j = particles_add(s, xs[q], ys[q], vx, vy, rho, KIND_FLUID, -1, 1); /* h: refine_h */
            P = &s->P; /* particles_add may have moved the arrays */
            P->msph[j] = m; /* exactly a quarter of the parent's */
            P->ax[j] = ax, P->ay[j] = ay, P->drho[j] = dr;
            P->p[j] = P->p[i], P->pr2[j] = P->pr2[i], P->c[j] = P->c[i], P->irho[j] = P->irho[i];
        }
        P->x[i] = xs[0], P->y[i] = ys[0], P->x0[i] = xs[0], P->y0[i] = ys[0];
        P->msph[i] = m, P->hs[i] = refine_h(s, xs[0], ys[0]);
        P->xr[i] = P->yr[i] = HUGE_VAL; /* moved: the next cells_update rebuilds */
        split++;
    }
    s->n_split += split;
    return split;
}

/* The fine level's smoothing length, graded across a band inside the boxes. A sharp step from h to h / 2 at a
 * box's edge leaves the pressure term of a uniform pressure unbalanced there: with h_ij = (h_i + h_j) / 2 the
 * kernel gradients of the two sides' pairs no longer cancel (the boundary integral of W(h) on one side of the
 * edge against W(h / 2) on the other). Splitting then overpacks the water at the edge, and the crest zone sat
 * several kPa below its own hydrostatic pressure. With h graded smoothly the error of the constant-gradient
 * identity sum_j V_j grad W_ij = 0 vanishes to first order in grad h (the moment int r (x) grad W dr = -I does
 * not depend on h), and a coarse particle split at the edge hands its four daughters its own h, so that
 * their kernel sums start at its own. The fine particle's h rises from h / 2 deep in the boxes to h at the
 * edge of their union: h = h_f + (h - h_f) (1 - S(d / W)), S(t) = t^2 (3 - 2 t), d the depth inside the
 * union (the distance to the nearest point outside every box), W = REFINE_BAND h. */
#define REFINE_RASTER_MAX 2e7 /* raster nodes at most (80 MB) */
#ifndef REFINE_BAND
#define REFINE_BAND 4.0 /* width of the graded band [coarse h] */
#endif

/* the union's edge as segments: each face of each box, less the stretches that another box continues past
 * (those of the boxes whose extent holds the face's outer side); returns how many, (x0, y0, x1, y1) each */
static int edge_segments(const Scene *sc, double **out)
{
    const int nb = sc->nrefine;
    int n = 0;
    double *seg = malloc(sizeof(double) * 4 * (size_t)(4 * nb * (nb + 1))); /* a face splits into <= nb + 1 */
    double *cut = malloc(sizeof(double) * 2 * (size_t)(nb + 1));
    if (!seg || !cut) { free(seg); free(cut); return -1; }
    for (int k = 0; k < nb; k++) {
        const double *b = sc->refine[k].box;
        for (int f = 0; f < 4; f++) { /* x = b[0] (outer side -x), x = b[2] (+x), y = b[1] (-y), y = b[3] (+y) */
            const int vert = f < 2, hi_side = f & 1, ax = vert ? 0 : 1;
            const double c = b[ax + (hi_side ? 2 : 0)], lo = b[1 - ax], hi = b[3 - ax];
            int nc = 0;
            for (int j = 0; j < nb; j++) { /* box j holds the face's outer side over [its lo, its hi] */
                const double *o = sc->refine[j].box;
                const int holds = hi_side ? (o[ax] <= c && c < o[ax + 2]) : (o[ax] < c && c <= o[ax + 2]);
                if (j == k || !holds) continue;
                const double a0 = fmax(lo, o[1 - ax]), a1 = fmin(hi, o[3 - ax]);
                if (a1 > a0) cut[2 * nc] = a0, cut[2 * nc + 1] = a1, nc++;
            }
            for (int p = 1; p < nc; p++) /* by start (insertion sort: few boxes) */
                for (int q = p; q > 0 && cut[2 * q] < cut[2 * q - 2]; q--) {
                    double t0 = cut[2 * q], t1 = cut[2 * q + 1];
                    cut[2 * q] = cut[2 * q - 2], cut[2 * q + 1] = cut[2 * q - 1], cut[2 * q - 2] = t0, cut[2 * q - 1] = t1;
                }
            double t = lo;
            for (int p = 0; p <= nc; p++) {
                const double e = p < nc ? cut[2 * p] : hi;
                if (e > t) {
                    double *g = seg + 4 * n++;
                    g[0] = vert ? c : t, g[1] = vert ? t : c, g[2] = vert ? c : e, g[3] = vert ? e : c;
                }
                if (p < nc) t = fmax(t, cut[2 * p + 1]);
            }
        }
    }
    free(cut);
    *out = seg;
    return n;
}

/* the depth of (x, y) inside the union, clipped at W: 0 outside every box, W deep in one box (no face of the
 * union within W), else the distance to the nearest point of the union's edge segments (axis-aligned) */
static double depth(const Scene *sc, const double *seg, int ns, double W, double x, double y)
{
    if (!refine_inside(sc, x, y)) return 0.0;
    for (int k = 0; k < sc->nrefine; k++) {
        const double *b = sc->refine[k].box;
        if (fmin(fmin(x - b[0], b[2] - x), fmin(y - b[1], b[3] - y)) >= W) return W;
    }
    double d = W;
    for (int q = 0; q < ns; q++) {
        const double *e = seg + 4 * q;
        const double px = fmin(fmax(x, e[0]), e[2]), py = fmin(fmax(y, e[1]), e[3]);
        d = fmin(d, hypot(px - x, py - y));
    }
    return d;
}

int refine_prepare(Sim *s)
{
    const Scene *sc = &s->sc;
    free(s->hmap.d);
    s->hmap.d = NULL;
    if (!s->varh) return 0;
    const double W = REFINE_BAND * s->h;
    double bb[4] = {HUGE_VAL, HUGE_VAL, -HUGE_VAL, -HUGE_VAL};
    for (int k = 0; k < sc->nrefine; k++) {
        const double *b = sc->refine[k].box;
        bb[0] = fmin(bb[0], b[0]), bb[1] = fmin(bb[1], b[1]), bb[2] = fmax(bb[2], b[2]), bb[3] = fmax(bb[3], b[3]);
    }
    /* only where particles can be (the domain), at dx / 8, coarser where that would exceed REFINE_RASTER_MAX */
    bb[0] = fmax(bb[0], sc->domain[0]), bb[1] = fmax(bb[1], sc->domain[1]);
    bb[2] = fmin(bb[2], sc->domain[2]), bb[3] = fmin(bb[3], sc->domain[3]);
    if (!(bb[2] > bb[0] && bb[3] > bb[1])) bb[2] = bb[0] + s->dx_fine, bb[3] = bb[1] + s->dx_fine; /* none inside */
    const double ds = fmax(0.25 * s->dx_fine, sqrt((bb[2] - bb[0]) * (bb[3] - bb[1]) / REFINE_RASTER_MAX));
    HMap *g = &s->hmap;
    g->x0 = bb[0], g->y0 = bb[1], g->ds = ds, g->W = W;
    g->nx = (int)ceil((bb[2] - bb[0]) / ds) + 2, g->ny = (int)ceil((bb[3] - bb[1]) / ds) + 2;
    g->d = calloc((size_t)g->nx * (size_t)g->ny, sizeof(float));
    double *seg = NULL;
    const int ns = edge_segments(sc, &seg);
    if (!g->d || ns < 0) { free(seg); free(g->d); g->d = NULL; return -1; }
    for (int j = 0; j < g->ny; j++)
        for (int i = 0; i < g->nx; i++)
            g->d[(size_t)j * g->nx + i] = (float)depth(sc, seg, ns, W, g->x0 + i * ds, g->y0 + j * ds);
    free(seg);
    return 0;
}

double refine_h(const Sim *s, double x, double y)
{
    const HMap *g = &s->hmap;
    const double u = (x - g->x0) / g->ds, v = (y - g->y0) / g->ds;
    double d = 0.0;
    if (u >= 0.0 && v >= 0.0 && u < g->nx - 1 && v < g->ny - 1) { /* bilinear in the depth raster */
        const int i = (int)u, j = (int)v;
        const double a = u - i, b = v - j;
        const float *r0 = g->d + (size_t)j * g->nx + i, *r1 = r0 + g->nx;
        d = (1 - b) * ((1 - a) * r0[0] + a * r0[1]) + b * ((1 - a) * r1[0] + a * r1[1]);
    }
    const double t = d >= g->W ? 1.0 : d / g->W, S = t * t * (3.0 - 2.0 * t);
    return s->h_min + (s->h - s->h_min) * (1.0 - S);
}

void refine_grade(Sim *s)
{
    if (!s->varh) return;
    Particles *P = &s->P;
    const int n = P->n;
#pragma omp parallel for schedule(static)
    for (int i = 0; i < n; i++)
        if (P->kind[i] == KIND_FLUID && sph_fine(s, i)) P->hs[i] = refine_h(s, P->x[i], P->y[i]);
}
