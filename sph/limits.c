/* limits.c: size limits checked on the resolved scene before anything is allocated.
 * A job that cannot fit in memory (particles, cells), that would take an absurd number of time steps or
 * outputs, or whose counts would overflow the int indices of the core, is refused here with the estimate in
 * the message: "scene.json: KEY: the scene needs about N ... (got VALUE)", exit status 2. The estimates are
 * upper bounds computed in double precision from the same rules as setup.c (lattice of each fluid polygon's
 * bounding box, wall samples per segment and layer, inlet buffers plus the inflow over t_end if nothing
 * left), so the int casts of setup.c, cells.c and walls.c stay in range for every accepted scene. */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <sys/resource.h>
#include <unistd.h>

#include "sph.h"

/* bytes per particle: two particle sets (the sort scratch, sph.h) of 21 doubles + kind, inlet, id, cell,
 * capacity doubling (x 2), the snapshot's float buffers and the pair loop's chunk bounds (an int per
 * FL_CHUNK_MIN particles); none of it grows with the thread count */
static double bytes_per_particle(void)
{
    const double set = 21 * 8 + 1 + 1 + 8 + 4;
    return 2.0 * (2.0 * set) + 48.0 + 4.0 / FL_CHUNK_MIN;
}

/* bytes per cell: start, count, segstart, the walls' count and fill lists (ints) and a mark byte */
#define BYTES_PER_CELL 21.0

double limits_memory_available(void)
{
    double mem = INFINITY;
    const long pages = sysconf(_SC_PHYS_PAGES), psz = sysconf(_SC_PAGESIZE);
    if (pages > 0 && psz > 0) mem = (double)pages * (double)psz;
    struct rlimit rl;
    if (getrlimit(RLIMIT_AS, &rl) == 0 && rl.rlim_cur != RLIM_INFINITY) mem = fmin(mem, (double)rl.rlim_cur);
    if (getrlimit(RLIMIT_DATA, &rl) == 0 && rl.rlim_cur != RLIM_INFINITY) mem = fmin(mem, (double)rl.rlim_cur);
    return 0.8 * mem; /* room for the code, cJSON, libgomp and the stacks */
}

static void fmt_bytes(double b, char *out, size_t len)
{
    if (b >= 1e9) snprintf(out, len, "%.3g GB", b / 1e9);
    else snprintf(out, len, "%.3g MB", b / 1e6);
}

int limits_check(const Scene *sc, const LimitOptions *lo, char *err, int errlen)
{
    const double dx = sc->dx, h = sc->h_over_dx * dx;
    const double size = 2.0 * h * 1.05; /* cell side, setup.c */
    /* refinement boxes (refine.c): at most every fluid particle of the fine level (four per coarse one), the
     * walls at the fine spacing (setup.c) */
    const double fine = sc->nrefine > 0 ? 4.0 : 1.0, wdx = sc->nrefine > 0 ? 0.5 * dx : dx;
    WallLayout wl; /* where the boundary treatment puts its wall particles */
    boundary_layout(sc->boundary, h, wdx, &wl);
    const double wl_layers = wl.layers, wl_ds = wl.ds;
    const double in_layers = ceil(2.0 * h / dx) + 1.0;
    /* geometry bounding box (domain, every vertex, wall layers and inlet buffers beside them) */
    double bx0 = sc->domain[0], by0 = sc->domain[1], bx1 = sc->domain[2], by1 = sc->domain[3];
    double verts = 0.0;
    double fluid = 0.0, work = 0.0, walls = 0.0, buffers = 0.0, inflow = 0.0;
    for (int f = 0; f < sc->nfluids; f++) {
        const FluidRegion *r = &sc->fluids[f];
        double bb[4];
        polygon_bbox(r->poly, r->nv, bb);
        const double x0 = bb[0], y0 = bb[1], x1 = bb[2], y1 = bb[3];
        const double cand = (floor((x1 - x0) / dx + 1e-9) + 1.0) * (floor((y1 - y0) / dx + 1e-9) + 1.0);
        fluid += fine * cand;
        work += fine * cand * r->nv; /* the point-in-polygon and edge-distance tests of every lattice point */
        verts += r->nv;
        bx0 = fmin(bx0, x0), by0 = fmin(by0, y0), bx1 = fmax(bx1, x1), by1 = fmax(by1, y1);
    }
    const double wall_off = 2.0 * (0.5 * dx + wl_layers * dx) + size; /* mitre <= 2 x the layer offset */
    double wall_samples = 0.0;                                        /* the crossing test's samples, dx/4 */
    for (int w = 0; w < sc->nwalls; w++) {
        const Wall *wl = &sc->walls[w];
        verts += wl->nv;
        for (int i = 0; i < wl->nv; i++) {
            const double x = wl->pts[2 * i], y = wl->pts[2 * i + 1];
            bx0 = fmin(bx0, x - wall_off), by0 = fmin(by0, y - wall_off);
            bx1 = fmax(bx1, x + wall_off), by1 = fmax(by1, y + wall_off);
        }
        for (int i = 0; i + 1 < wl->nv; i++) {
            const double L = hypot(wl->pts[2 * i + 2] - wl->pts[2 * i], wl->pts[2 * i + 3] - wl->pts[2 * i + 1]);
            /* per layer: the offset segment is at most L + 2 x 2 x the offset long (mitres), + the end point */
            walls += wl_layers * (floor((L + 4.0 * wall_off) / wl_ds + 0.5) + 2.0);
            wall_samples += ceil(L / (0.25 * dx)) + 1.0;
        }
    }
    double fluid_verts = 0.0;
    for (int f = 0; f < sc->nfluids; f++) fluid_verts += sc->fluids[f].nv;
    work += wall_samples * fluid_verts; /* setup.c: no wall may run through a fluid region */
    for (int k = 0; k < sc->ninlets; k++) {
        const Inlet *in = &sc->inlets[k];
        const double L = hypot(in->p1[0] - in->p0[0], in->p1[1] - in->p0[1]);
        buffers += in_layers * (floor(L / dx + 0.5) + 1.0);
        inflow += fine * in->q * sc->t_end / (dx * dx); /* every particle that can come in during t_end (split) */
        const double back = (in_layers + 1.0) * dx + size;
        bx0 = fmin(bx0, fmin(in->p0[0], in->p1[0]) - back), bx1 = fmax(bx1, fmax(in->p0[0], in->p1[0]) + back);
        by0 = fmin(by0, fmin(in->p0[1], in->p1[1]) - back), by1 = fmax(by1, fmax(in->p0[1], in->p1[1]) + back);
    }
    const double total = fluid + walls + buffers + inflow;
    const double cells = (ceil((bx1 - bx0) / size) + 4.0) * (ceil((by1 - by0) / size) + 4.0);
    const double bpp = bytes_per_particle();
    const double mem = total * bpp, cmem = cells * BYTES_PER_CELL;
    const double avail = lo->memory > 0 ? lo->memory : limits_memory_available();
    const double maxp = lo->max_particles > 0 ? fmin((double)lo->max_particles, SPH_MAX_PARTICLES) : SPH_MAX_PARTICLES;
    char mb[32], ab[32];
    fmt_bytes(mem, mb, sizeof mb);
    fmt_bytes(avail, ab, sizeof ab);

    if (verts > SPH_MAX_VERTICES) {
        snprintf(err, (size_t)errlen, "scene.json: walls: the fluid polygons and wall polylines have %.0f vertices, "
                 "more than the limit of %.0f (got %.0f)", verts, SPH_MAX_VERTICES, verts);
        return 2;
    }
    if (total > maxp || mem > avail) {
        /* the key to change: run.t_end when the scene itself would fit and the inflow over t_end does not */
        const double fixed = fluid + walls + buffers;
        const int by_time = fixed <= maxp && fixed * bpp <= avail;
        snprintf(err, (size_t)errlen,
                 "scene.json: %s: the scene needs up to %.3g particles (fluid lattice %.3g, walls %.3g, "
                 "inlet buffers %.3g, inflow over run.t_end %.3g) and about %s of memory; the limit is %.3g "
                 "particles%s and %s of memory (got %g)",
                 by_time ? "run.t_end" : "numerics.dx", total, fluid, walls, buffers, inflow, mb, maxp,
                 lo->max_particles > 0 ? " (--max-particles)" : "", ab, by_time ? sc->t_end : dx);
        return 2;
    }
    if (cells > SPH_MAX_CELLS || mem + cmem > avail) {
        fmt_bytes(cmem, mb, sizeof mb);
        snprintf(err, (size_t)errlen,
                 "scene.json: domain: the cell grid over the domain and the geometry (%.4g x %.4g m, cells of "
                 "%.3g m) needs %.3g cells (%s), the limit is %.3g cells and %s of memory with the particles; "
                 "shrink the domain or raise numerics.dx (got [%g, %g, %g, %g])",
                 bx1 - bx0, by1 - by0, size, cells, mb, SPH_MAX_CELLS, ab, sc->domain[0], sc->domain[1], sc->domain[2],
                 sc->domain[3]);
        return 2;
    }
    if (work > SPH_MAX_SETUP_WORK) {
        snprintf(err, (size_t)errlen,
                 "scene.json: fluid: setting up the lattice takes about %.3g point-in-polygon tests (lattice "
                 "points x polygon vertices, wall samples x polygon vertices), more than the limit of %.3g; "
                 "simplify the polygons or raise numerics.dx (got %.0f polygon vertices)",
                 work, SPH_MAX_SETUP_WORK, fluid_verts);
        return 2;
    }
    /* time steps: dt <= cfl h / c0 (Monaghan 1992; integrator.c), c0 as in setup.c (automatic or given) */
    const double gn = hypot(sc->g[0], sc->g[1]);
    double Hmax = 0.0;
    for (int f = 0; f < sc->nfluids; f++) {
        const FluidRegion *r = &sc->fluids[f];
        double ymin = INFINITY;
        for (int i = 0; i < r->nv; i++) ymin = fmin(ymin, r->poly[2 * i + 1]);
        Hmax = fmax(Hmax, r->free_surface - ymin);
    }
    for (int k = 0; k < sc->ninlets; k++)
        Hmax = fmax(Hmax, sc->inlets[k].free_surface - fmin(sc->inlets[k].p0[1], sc->inlets[k].p1[1]));
    const double c0 = sc->c0_in > 0 ? sc->c0_in : 10.0 * fmax(sc->c0_vmax, sqrt(2.0 * gn * Hmax));
    if (c0 > 0) {
        const double dt = sc->cfl * h / c0, steps = sc->t_end / dt;
        if (steps > SPH_MAX_STEPS) {
            snprintf(err, (size_t)errlen,
                     "scene.json: run.t_end: the run needs at least %.3g time steps (dt <= cfl h / c0 = %.3g s with "
                     "c0 = %.3g m/s), more than the limit of %.3g (got %g)",
                     steps, dt, c0, SPH_MAX_STEPS, sc->t_end);
            return 2;
        }
    }
    const double rows = sc->t_end / sc->probe_interval;
    if (rows > SPH_MAX_PROBE_ROWS) {
        snprintf(err, (size_t)errlen,
                 "scene.json: run.probe_interval: run.t_end / run.probe_interval = %.3g probes.csv rows, more than "
                 "the limit of %.3g (got %g)", rows, SPH_MAX_PROBE_ROWS, sc->probe_interval);
        return 2;
    }
    const double snaps = sc->t_end / sc->snapshot_interval;
    if (snaps > SPH_MAX_SNAPSHOTS) {
        snprintf(err, (size_t)errlen,
                 "scene.json: run.snapshot_interval: run.t_end / run.snapshot_interval = %.3g snapshots, more than "
                 "the limit of %.3g (got %g)", snaps, SPH_MAX_SNAPSHOTS, sc->snapshot_interval);
        return 2;
    }
    return 0;
}

/* After sim_setup (particles sorted by cell): two fluid particles closer than dx/2 mean overlapping fluid
 * regions (one region's lattice has spacing dx, and regions that share an edge keep dx/2 from it on each
 * side, so dx apart across it): the water there would be counted twice and the coincident particles make
 * the pair loops quadratic. The first such pair is reported (key `fluid`). */
int limits_check_overlap(const Sim *s, char *err, int errlen)
{
    const Particles *P = &s->P;
    const CellList *cl = &s->cl;
    const double lim2 = 0.25 * s->dx_fine * s->dx_fine; /* the finest lattice (refine.c; dx with one level) */
    for (int c = cl->nx; c < cl->nx * (cl->ny - 1); c++)
        for (int i = cl->start[c]; i < cl->start[c + 1]; i++) {
            if (P->kind[i] != KIND_FLUID) continue;
            for (int row = c - cl->nx; row <= c + cl->nx; row += cl->nx)
                for (int j = cl->start[row - 1]; j < cl->start[row + 2]; j++) {
                    if (j == i || P->kind[j] != KIND_FLUID) continue;
                    const double dx = P->x[i] - P->x[j], dy = P->y[i] - P->y[j];
                    if (dx * dx + dy * dy >= lim2) continue;
                    snprintf(err, (size_t)errlen,
                             "scene.json: fluid: fluid regions overlap: particles id %lld and %lld at (%.6g, %.6g) m "
                             "are %.3g m apart, less than dx/2; give each region its own area (got %d regions)",
                             (long long)P->id[i], (long long)P->id[j], P->x[i], P->y[i], sqrt(dx * dx + dy * dy),
                             s->sc.nfluids);
                    return 2;
                }
        }
    return 0;
}
