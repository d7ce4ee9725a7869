/* walls.c: detection of fluid particles that crossed a wall polyline during a step.
 * Every wall segment is registered in the cells it passes through and their 8 neighbours (CSR lists over
 * the cell grid, built once). After each step, the path of each fluid particle from its position at the
 * start of the step to its new one is tested against the segments registered in its cell; a proper
 * intersection means the particle went through the wall: the run stops there (fluid that crosses
 * a wall is detected at once; run.c writes the step, time, particle, wall and a hint). Cost: one look-up per
 * fluid particle; the segment tests happen only in the cells next to walls. */
#include <stdio.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "sph.h"

void walls_index(Sim *s)
{
    const CellList *cl = &s->cl;
    const int nc = cl->nx * cl->ny;
    int nseg = 0;
    for (int w = 0; w < s->sc.nwalls; w++) nseg += s->sc.walls[w].nv - 1;
    s->nseg = nseg;
    s->seg = sph_alloc(sizeof(double) * 4 * (size_t)(nseg + 1), "the wall segments");
    s->segw = sph_alloc(sizeof(int) * (size_t)(nseg + 1), "the wall segments");
    int k = 0;
    for (int w = 0; w < s->sc.nwalls; w++)
        for (int i = 0; i + 1 < s->sc.walls[w].nv; i++, k++) {
            memcpy(s->seg + 4 * k, s->sc.walls[w].pts + 2 * i, 4 * sizeof(double));
            s->segw[k] = w;
        }
    /* two passes: count, then fill; each segment marks the cells along it (steps of size/4) and neighbours */
    int *cnt = sph_calloc((size_t)nc + 1, sizeof(int), "the wall cell lists");
    unsigned char *mark = sph_calloc((size_t)nc, 1, "the wall cell lists");
    int *list = NULL;
    int *touched = NULL, tcap = 0; /* cells marked by the current segment (grows: any segment length) */
    for (int pass = 0; pass < 2; pass++) {
        int *fill = pass ? sph_calloc((size_t)nc + 1, sizeof(int), "the wall cell lists") : NULL;
        for (int q = 0; q < nseg; q++) {
            const double *g = s->seg + 4 * q;
            const double L = hypot(g[2] - g[0], g[3] - g[1]);
            const int ns = sph_icount(ceil(4.0 * L / cl->size)) + 1; /* in range: limits.c */
            int nt = 0;
            for (int t = 0; t <= ns; t++) {
                double x = g[0] + (g[2] - g[0]) * t / ns, y = g[1] + (g[3] - g[1]) * t / ns;
                /* the cell of the sample, clamped just outside the grid before the cast (segments lie in the
                 * grid; a NaN or far point must not overflow the int) */
                double fx = floor((x - cl->x0) / cl->size), fy = floor((y - cl->y0) / cl->size);
                fx = fx > -2.0 ? (fx < cl->nx + 1.0 ? fx : cl->nx + 1.0) : -2.0;
                fy = fy > -2.0 ? (fy < cl->ny + 1.0 ? fy : cl->ny + 1.0) : -2.0;
                int cx = (int)fx, cy = (int)fy;
                for (int dy = -1; dy <= 1; dy++)
                    for (int dx = -1; dx <= 1; dx++) {
                        int X = cx + dx, Y = cy + dy;
                        if (X < 0 || Y < 0 || X >= cl->nx || Y >= cl->ny) continue;
                        int c = Y * cl->nx + X;
                        if (mark[c]) continue;
                        mark[c] = 1;
                        if (pass == 0) cnt[c]++;
                        else list[s->segstart[c] + fill[c]++] = q;
                        if (nt == tcap) {
                            tcap = tcap ? 2 * tcap : 4096;
                            touched = sph_realloc(touched, sizeof(int) * (size_t)tcap, "the wall cell lists");
                        }
                        touched[nt++] = c;
                    }
            }
            for (int t = 0; t < nt; t++) mark[touched[t]] = 0;
        }
        if (pass == 0) {
            s->segstart = sph_alloc(sizeof(int) * ((size_t)nc + 1), "the wall cell lists");
            int acc = 0;
            for (int c = 0; c < nc; c++) s->segstart[c] = acc, acc += cnt[c];
            s->segstart[nc] = acc;
            list = sph_alloc(sizeof(int) * ((size_t)acc + 1), "the wall cell lists");
        }
        free(fill);
    }
    s->seglist = list;
    free(touched);
    free(cnt);
    free(mark);
}

/* proper intersection of segments p0-p1 (the path) and a-b (the wall) */
static int crosses(double p0x, double p0y, double p1x, double p1y, const double *g)
{
    const double rx = p1x - p0x, ry = p1y - p0y, sx = g[2] - g[0], sy = g[3] - g[1];
    const double den = rx * sy - ry * sx;
    if (den == 0.0) return 0;
    const double qx = g[0] - p0x, qy = g[1] - p0y;
    const double t = (qx * sy - qy * sx) / den, u = (qx * ry - qy * rx) / den;
    return t > 0.0 && t <= 1.0 && u >= 0.0 && u <= 1.0;
}

int walls_path_crosses(const Sim *s, double x0, double y0, double x1, double y1)
{
    const int cc = cells_index(&s->cl, x0, y0); /* the segments near the start point (they list 3 x 3 cells) */
    if (cc < 0) return 1;
    for (int k = s->segstart[cc]; k < s->segstart[cc + 1]; k++)
        if (crosses(x0, y0, x1, y1, s->seg + 4 * s->seglist[k])) return 1;
    return 0;
}

/* x0, y0: positions at the start of the step. Returns 0, or 1 + the index of the first (lowest index)
 * fluid particle whose path crossed a wall; s->fail then names the particle, the wall and the path. */
int walls_check(Sim *s)
{
    if (!s->nseg) return 0;
    const Particles *P = &s->P;
    const int n = P->n;
    int first = n; /* the lowest index that crossed: the same particle on any thread count */
#pragma omp parallel for schedule(static) reduction(min : first)
    for (int i = 0; i < n; i++) {
        if (P->kind[i] != KIND_FLUID || i >= first) continue;
        const int c = P->cell[i];
        for (int k = s->segstart[c]; k < s->segstart[c + 1]; k++)
            if (crosses(P->x0[i], P->y0[i], P->x[i], P->y[i], s->seg + 4 * s->seglist[k])) {
                first = i;
                break;
            }
    }
    if (first == n) return 0;
    const int i = first, c = P->cell[i];
    for (int k = s->segstart[c]; k < s->segstart[c + 1]; k++) {
        if (!crosses(P->x0[i], P->y0[i], P->x[i], P->y[i], s->seg + 4 * s->seglist[k])) continue;
        s->n_crossed++;
        s->fail.kind = FAIL_WALL;
        s->fail.index = i;
        snprintf(s->fail.what, sizeof s->fail.what,
                 "fluid particle id %lld crossed wall \"%s\" from (%g, %g) to (%g, %g) m in this step",
                 (long long)P->id[i], s->sc.walls[s->segw[s->seglist[k]]].name, P->x0[i], P->y0[i], P->x[i],
                 P->y[i]);
        break;
    }
    return i + 1;
}

void walls_free(Sim *s)
{
    free(s->seg), free(s->segw), free(s->segstart), free(s->seglist);
    s->seg = NULL, s->segw = NULL, s->segstart = NULL, s->seglist = NULL;
    s->nseg = 0;
}
