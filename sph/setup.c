/* setup.c: initial particles from the resolved scene: fluid lattices, wall particles, inlet buffers,
 * hydrostatic density, the automatic speed of sound and the Tait coefficient. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "sph.h"

/* Tait (Eq. 7) inverted for p = rho0 g depth; depth <= 0 gives rho0 */
double hydrostatic_density(const Sim *s, double depth)
{
    const double p = depth > 0.0 ? s->sc.rho0 * s->gnorm * depth : 0.0; /* [Pa] */
    return eos_density(p, s->sc.rho0, s->B, s->sc.gamma);
}

void polygon_bbox(const double *v, int n, double box[4])
{
    box[0] = box[1] = INFINITY, box[2] = box[3] = -INFINITY;
    for (int i = 0; i < n; i++) {
        box[0] = fmin(box[0], v[2 * i]), box[2] = fmax(box[2], v[2 * i]);
        box[1] = fmin(box[1], v[2 * i + 1]), box[3] = fmax(box[3], v[2 * i + 1]);
    }
}

static int inside_polygon(const double *v, int n, double x, double y)
{
    int in = 0;
    for (int i = 0, j = n - 1; i < n; j = i++) {
        double xi = v[2 * i], yi = v[2 * i + 1], xj = v[2 * j], yj = v[2 * j + 1];
        if (((yi > y) != (yj > y)) && (x < (xj - xi) * (y - yi) / (yj - yi) + xi)) in = !in;
    }
    return in;
}

/* distance from (x, y) to the polygon's edges */
static double edge_distance(const double *v, int n, double x, double y)
{
    double d = INFINITY;
    for (int i = 0, j = n - 1; i < n; j = i++) {
        double ax = v[2 * j], ay = v[2 * j + 1], bx = v[2 * i], by = v[2 * i + 1];
        double ex = bx - ax, ey = by - ay, l2 = ex * ex + ey * ey;
        double t = l2 > 0 ? ((x - ax) * ex + (y - ay) * ey) / l2 : 0.0;
        t = t < 0 ? 0 : (t > 1 ? 1 : t);
        double dd = hypot(x - ax - t * ex, y - ay - t * ey);
        if (dd < d) d = dd;
    }
    return d;
}

/* sample a polyline (and its offsets to the right, dynamic walls) at spacing ds; layer k lies at
 * off0 + k ldx to the right of the polyline. keep: 0 every sample (one level); 1 the samples inside the
 * refinement boxes, of the fine level; 2 those outside, of the coarse level (refine.c: each pass keeps the
 * particles of its own level, by their position; the boxes' edges lie on the coarse lattice, refine_snap) */
static void sample_wall(Sim *s, const Wall *w, double ds, int layers, double ldx, double off0, int keep)
{
    const int nv = w->nv;
    const double *v = w->pts;
    int closed = nv > 2 && hypot(v[0] - v[2 * nv - 2], v[1] - v[2 * nv - 1]) < 1e-9;
    for (int k = 0; k < layers; k++) {
        double off = off0 + k * ldx;
        /* offset vertices along the mitre of the right normals (clamped for sharp turns) */
        /* heap, any vertex count (a fixed array cut long walls) */
        double *ox = sph_alloc(sizeof(double) * 2 * (size_t)nv, "wall vertices"), *oy = ox + nv;
        int m = nv;
        for (int i = 0; i < m; i++) {
            double n1x = 0, n1y = 0, n2x = 0, n2y = 0;
            int has1 = i > 0 || closed, has2 = i < m - 1 || closed;
            if (has1) {
                int a = i > 0 ? i - 1 : m - 2;
                double ex = v[2 * i] - v[2 * a], ey = v[2 * i + 1] - v[2 * a + 1], l = hypot(ex, ey);
                if (l > 0) n1x = ey / l, n1y = -ex / l;
            }
            if (has2) {
                int b = i < m - 1 ? i + 1 : 1;
                double ex = v[2 * b] - v[2 * i], ey = v[2 * b + 1] - v[2 * i + 1], l = hypot(ex, ey);
                if (l > 0) n2x = ey / l, n2y = -ex / l;
            }
            if (!has1) n1x = n2x, n1y = n2y;
            if (!has2) n2x = n1x, n2y = n1y;
            double mx = n1x + n2x, my = n1y + n2y, dot = 1.0 + n1x * n2x + n1y * n2y;
            double fac = dot > 0.25 ? 1.0 / dot : 4.0; /* mitre length <= 2 off */
            ox[i] = v[2 * i] + off * mx * fac;
            oy[i] = v[2 * i + 1] + off * my * fac;
        }
        for (int i = 0; i + 1 < m; i++) {
            double ex = ox[i + 1] - ox[i], ey = oy[i + 1] - oy[i], L = hypot(ex, ey);
            int ns = sph_icount(floor(L / ds + 0.5)); /* in range: limits.c */
            if (ns < 1) ns = 1;
            int last = (i + 2 == m) && !closed; /* include the end point of an open polyline */
            for (int q = 0; q < ns + last; q++) {
                double t = (double)q / ns;
                double px = ox[i] + t * ex, py = oy[i] + t * ey;
                if (keep && (keep == 1) != refine_inside(&s->sc, px, py)) continue; /* the other level's */
                /* rho0 here; the boundary treatment sets its walls' initial state in its init hook (boundary_init) */
                particles_add(s, px, py, 0.0, 0.0, s->sc.rho0, KIND_BOUNDARY, -1, keep == 1);
            }
        }
        free(ox);
    }
}

int sim_setup(Sim *s, char *err, int errlen)
{
    Scene *sc = &s->sc;
    const double dx = sc->dx;
    s->h = sc->h_over_dx * dx;
    s->mass = sc->rho0 * dx * dx;
    s->varh = sc->nrefine > 0; /* refine.c: the fine level, spacing dx / 2, inside the boxes */
    s->h_min = s->varh ? 0.5 * s->h : s->h;
    s->dx_fine = s->varh ? 0.5 * dx : dx;
    s->mass_fine = s->varh ? 0.25 * s->mass : s->mass;
    refine_snap(s); /* the boxes' edges onto the coarse lattice's cell boundaries */
    if (refine_prepare(s)) {
        snprintf(err, (size_t)errlen, "out of memory for the refinement boxes' raster (refine.c)");
        return 2;
    }
    s->gnorm = hypot(sc->g[0], sc->g[1]);
    /* deepest fluid column: free_surface minus the lowest fluid point */
    s->Hmax = 0.0;
    for (int f = 0; f < sc->nfluids; f++) {
        const FluidRegion *r = &sc->fluids[f];
        double ymin = INFINITY;
        for (int i = 0; i < r->nv; i++) ymin = fmin(ymin, r->poly[2 * i + 1]);
        s->Hmax = fmax(s->Hmax, r->free_surface - ymin);
    }
    for (int i = 0; i < sc->ninlets; i++) {
        const Inlet *in = &sc->inlets[i];
        s->Hmax = fmax(s->Hmax, in->free_surface - fmin(in->p0[1], in->p1[1]));
    }
    /* automatic speed of sound (SCENE.md): c0 = 10 max(c0_vmax, sqrt(2 g H)) */
    if (sc->c0_in > 0) {
        s->c0 = sc->c0_in;
        snprintf(s->c0_rule, sizeof s->c0_rule, "given in scene.json (physics.c0)");
    } else {
        double vref = sqrt(2.0 * s->gnorm * s->Hmax);
        double v = fmax(sc->c0_vmax, vref);
        s->c0 = 10.0 * v;
        snprintf(s->c0_rule, sizeof s->c0_rule, "c0 = 10 max(c0_vmax = %g, sqrt(2 g H) = %g) with H = %g m",
                 sc->c0_vmax, vref, s->Hmax);
        if (!(s->c0 > 0)) {
            snprintf(err, (size_t)errlen,
                     "scene.json: physics.c0: automatic c0 is zero (no gravity, no depth and c0_vmax = 0); "
                     "give physics.c0 (got 0)");
            return 2;
        }
    }
    s->B = eos_B(s->c0, sc->rho0, sc->gamma);    /* Eq. 8 */
    s->D = s->gnorm * s->Hmax;                   /* Monaghan (1994): D ~ g H_max [m^2/s^2] */
    if (s->D <= 0) s->D = 0.01 * s->c0 * s->c0;  /* no gravity: scale with c0^2 */
    s->r0 = 0.5 * dx;                            /* repulsive walls: spacing and cut-off dx/2 */

    /* no wall may run through a fluid region: the lattice would fill both sides of it and overlap its
     * particles. Each wall is sampled every dx/4; a sample inside a region and more than dx/2 from the
     * region's edges is a crossing (a wall along an edge, as in a tank, is not) */
    for (int f = 0; f < sc->nfluids; f++) {
        const FluidRegion *r = &sc->fluids[f];
        for (int w = 0; w < sc->nwalls; w++) {
            const Wall *wl = &sc->walls[w];
            for (int k = 0; k + 1 < wl->nv; k++) {
                const double ax = wl->pts[2 * k], ay = wl->pts[2 * k + 1];
                const double ex = wl->pts[2 * k + 2] - ax, ey = wl->pts[2 * k + 3] - ay;
                const int ns = sph_icount(ceil(hypot(ex, ey) / (0.25 * dx)));
                for (int q = 0; q <= ns; q++) {
                    const double x = ax + ex * q / (ns ? ns : 1), y = ay + ey * q / (ns ? ns : 1);
                    if (!inside_polygon(r->poly, r->nv, x, y)) continue;
                    const double dd = edge_distance(r->poly, r->nv, x, y);
                    if (dd <= 0.5 * dx + 1e-9) continue;
                    snprintf(err, (size_t)errlen,
                             "scene.json: fluid[%d].polygon: lies across wall \"%s\" (walls[%d]), which passes "
                             "(%.4g, %.4g) m, %.3g m inside the region; give the water on each side of the wall "
                             "its own region (got region \"%s\")", f, wl->name, w, x, y, dd, r->name);
                    return 2;
                }
            }
        }
    }
    /* fluid lattice, spacing dx, offset dx/2 from the polygon edges */
    for (int f = 0; f < sc->nfluids; f++) {
        const FluidRegion *r = &sc->fluids[f];
        double bb[4];
        polygon_bbox(r->poly, r->nv, bb);
        const double x0 = bb[0], y0 = bb[1], x1 = bb[2], y1 = bb[3];
        int nx = sph_icount(floor((x1 - x0) / dx + 1e-9)), ny = sph_icount(floor((y1 - y0) / dx + 1e-9));
        int added = 0;
        for (int j = 0; j < ny; j++)
            for (int i = 0; i < nx; i++) {
                double x = x0 + (i + 0.5) * dx, y = y0 + (j + 0.5) * dx;
                if (s->varh && refine_inside(sc, x, y)) { /* the fine lattice: four points per coarse one */
                    const double d = s->dx_fine;
                    for (int q = 0; q < 4; q++) {
                        const double xf = x + ((q & 1) ? 0.5 : -0.5) * d, yf = y + ((q & 2) ? 0.5 : -0.5) * d;
                        if (!inside_polygon(r->poly, r->nv, xf, yf)) continue;
                        if (edge_distance(r->poly, r->nv, xf, yf) < 0.5 * d - 1e-9) continue;
                        particles_add(s, xf, yf, r->vel[0], r->vel[1], hydrostatic_density(s, r->free_surface - yf),
                                      KIND_FLUID, -1, 1); /* of the cell's level: a quarter of its mass */
                        added++;
                    }
                    continue;
                }
                if (!inside_polygon(r->poly, r->nv, x, y)) continue;
                if (edge_distance(r->poly, r->nv, x, y) < 0.5 * dx - 1e-9) continue;
                particles_add(s, x, y, r->vel[0], r->vel[1], hydrostatic_density(s, r->free_surface - y),
                              KIND_FLUID, -1, 0);
                added++;
            }
        if (!added) {
            snprintf(err, (size_t)errlen, "scene.json: fluid[%d].polygon: holds no particle at dx = %g (got %s)",
                     f, dx, r->name);
            return 2;
        }
    }
    /* walls, where the boundary treatment puts them */
    WallLayout wl;
    boundary_layout(sc->boundary, s->h, dx, &wl);
    for (int w = 0; w < sc->nwalls; w++)
        sample_wall(s, &sc->walls[w], wl.ds, wl.layers, wl.ldx, wl.off0, s->varh ? 2 : 0);
    if (s->varh) { /* refine.c: inside the boxes at the fine spacing, as deep as the coarse support (a coarse
                    * particle beside a box sees a wall as deep as its own kernel) */
        boundary_layout(sc->boundary, s->h, s->dx_fine, &wl);
        for (int w = 0; w < sc->nwalls; w++) sample_wall(s, &sc->walls[w], wl.ds, wl.layers, wl.ldx, wl.off0, 1);
    }
    /* inlet buffers: nlayers behind the segment at spacing dx, moving at q/|p1-p0| along the normal */
    for (int k = 0; k < sc->ninlets; k++) {
        Inlet *in = &sc->inlets[k];
        if (s->varh && (refine_inside(sc, in->p0[0], in->p0[1]) || refine_inside(sc, in->p1[0], in->p1[1]))) {
            snprintf(err, (size_t)errlen, "scene.json: inlets[%d]: lies in a refinement box; an inlet feeds the "
                     "coarse level (refine.c): end the boxes before it (got \"%s\")", k, in->name);
            return 2;
        }
        double ex = in->p1[0] - in->p0[0], ey = in->p1[1] - in->p0[1], L = hypot(ex, ey);
        int ns = sph_icount(floor(L / dx + 0.5));
        if (ns < 1) ns = 1;
        in->nlayers = (int)ceil(2.0 * s->h / dx) + 1;
        in->nrows = ns;
        if (in->follow_level) openbc_follow_level(s, in); /* the feeding rows and their speed at t = 0 */
        for (int l = 0; l < in->nlayers; l++)
            for (int q = 0; q < ns; q++) {
                double t = (q + 0.5) / ns;
                double x = in->p0[0] + t * ex - (l + 0.5) * dx * in->normal[0];
                double y = in->p0[1] + t * ey - (l + 0.5) * dx * in->normal[1];
                particles_add(s, x, y, in->speed * in->normal[0], in->speed * in->normal[1],
                              hydrostatic_density(s, in->free_surface - y), KIND_BUFFER, k, 0);
            }
    }
    /* cell list over the domain and every particle, cells of side 2h plus a skin for the motion between
     * builds (cells_update) */
    double bx0 = sc->domain[0], by0 = sc->domain[1], bx1 = sc->domain[2], by1 = sc->domain[3];
    for (int i = 0; i < s->P.n; i++) {
        bx0 = fmin(bx0, s->P.x[i]), bx1 = fmax(bx1, s->P.x[i]);
        by0 = fmin(by0, s->P.y[i]), by1 = fmax(by1, s->P.y[i]);
    }
    double size = 2.0 * s->h * (1.0 + SPH_CELL_SKIN);
    cells_init(&s->cl, bx0 - size, by0 - size, bx1 + size, by1 + size, size);
    walls_index(s);
    boundary_init(s); /* the walls' initial state (e.g. the hydrostatic density of dynamic walls) */
    cells_rebuild(s); /* sorted by cell, as every step starts; the health checks' wall energy needs it */
    health_init(s);
    return 0;
}

void sim_free(Sim *s)
{
    particles_free(&s->P);
    particles_free(&s->S);
    cells_free(&s->cl);
    free(s->chunk);
    s->chunk = NULL;
    s->chunk_cap = s->nchunk = 0;
    free(s->pl);
    free(s->pl_off);
    free(s->pl_len);
    s->pl = NULL, s->pl_off = NULL, s->pl_len = NULL;
    s->pl_cap = 0, s->pl_n = s->pl_off_cap = 0, s->pl_gen = 0;
    walls_free(s);
    free(s->hmap.d);
    s->hmap.d = NULL;
    scene_free(&s->sc);
}
