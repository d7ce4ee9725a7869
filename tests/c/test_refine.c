/* test_refine.c: two levels of particles (refine.c). The set-up lays four fine particles for each coarse
 * lattice point inside a box and keeps the mass, and the walls' particles tile a wall across a box's edge; the
 * refined pair loops (h_ij per pair) give the same derivatives from both loops and conserve momentum in a
 * closed, force-free system; a split keeps mass and momentum exactly and lands the daughters on the fine lattice;
 * a still tank with a box stays at rest. */
#include <omp.h>

#include "testutil.h"

/* a square tank of side L and spacing dx, the right half (x > L/2 + edge) refined */
static void two_levels_at(Scene *sc, double L, double dx, double g, double c0, double edge)
{
    t_scene(sc, L, dx, g, c0);
    sc->boundary = BOUNDARY_DYNAMIC, sc->kernel = KERNEL_WENDLAND_C2, sc->visc = VISC_LAMINAR;
    sc->density = DENSITY_DELTA, sc->integrator = INTEGRATOR_SYMPLECTIC, sc->nu = 1e-6;
    sc->nrefine = 1;
    sc->refine = calloc(1, sizeof(Refine));
    snprintf(sc->refine[0].name, sizeof sc->refine[0].name, "right");
    const double b[4] = {0.5 * L + edge, -L, 2.0 * L, 2.0 * L};
    memcpy(sc->refine[0].box, b, sizeof b);
}

static void two_levels(Scene *sc, double L, double dx, double g, double c0)
{
    two_levels_at(sc, L, dx, g, c0, 0.0);
}

static void tank_walls(Scene *sc, double L)
{
    sc->nwalls = 1;
    sc->walls = calloc(1, sizeof(Wall));
    sc->walls[0].nv = 4;
    sc->walls[0].pts = malloc(8 * sizeof(double));
    const double w[8] = {0, 2 * L, 0, 0, L, 0, L, 2 * L}; /* fluid on the left of the polyline: inside */
    memcpy(sc->walls[0].pts, w, sizeof w);
}

/* edge: the box's edge past L / 2 [m]; at 3 dx / 8 it runs between the left fine points and the centres of the
 * coarse cells beside it, whose centres lie inside: all four quarters of such a cell are of the fine level, none
 * of coarse mass (the edge moves to the cells' boundary at L / 2, refine_snap) */
static void lattice_and_mass(double edge)
{
    Scene sc;
    Sim s;
    const double L = 0.4, dx = 0.02;
    two_levels_at(&sc, L, dx, 0.0, 20.0, edge);
    CHECK(t_sim(&s, &sc) == 0, "setup");
    const Particles *P = &s.P;
    int nc = 0, nf = 0, bad = 0;
    double mass = 0.0;
    for (int i = 0; i < P->n; i++) {
        if (P->kind[i] != KIND_FLUID) continue;
        const int fine = P->x[i] > 0.5 * L; /* the cells right of L / 2: their centres lie inside the box */
        nc += !fine, nf += fine;
        mass += P->msph[i];
        bad += fine ? !(P->hs[i] == refine_h(&s, P->x[i], P->y[i]) && P->msph[i] == s.mass_fine)
                    : !(P->hs[i] == s.h && P->msph[i] == s.mass);
    }
    const int side = (int)(L / dx + 0.5);
    printf("two levels, edge at L/2 + %g m: %d coarse + %d fine fluid particles (side %d), mass %.6f kg/m (rho0 L^2 "
           "= %.6f)\n", edge, nc, nf, side, mass, 1000.0 * L * L);
    CHECK(nc == side * side / 2 && nf == 2 * side * side, "lattice: %d coarse, %d fine", nc, nf);
    CHECK(bad == 0, "%d particles with the other level's h or mass", bad);
    CHECK(fabs(mass - 1000.0 * L * L) < 1e-9, "mass %g", mass);
    CHECK(s.h_min == 0.5 * s.h && s.dx_fine == 0.5 * dx, "fine level h %g, dx %g", s.h_min, s.dx_fine);
    sim_free(&s);
}

/* the tank's floor crosses the box's edge at L / 2 + edge: its wall particles tile the floor across the level
 * change, as the fluid's do. Each stretch dx of the floor carries the same wall mass, ceil(2 h / dx) coarse rows
 * or twice as many fine rows of two (before the edges were moved onto the lattice, a stretch where the edge ran
 * between a cell's fine and coarse wall rows carried half of it: each pass dropped its own row), and the wall
 * and the fluid change level at the same boundary of the coarse lattice */
static void wall_tiles(double edge)
{
    Scene sc;
    Sim s;
    const double L = 0.4, dx = 0.02;
    two_levels_at(&sc, L, dx, 0.0, 20.0, edge);
    tank_walls(&sc, L);
    CHECK(t_sim(&s, &sc) == 0, "setup");
    const Particles *P = &s.P;
    const int nb = (int)(L / dx + 0.5), rows = (int)ceil(2.0 * s.h / dx);
    double bin[64] = {0}, wall_f = HUGE_VAL, wall_c = -HUGE_VAL, fluid_f = HUGE_VAL, fluid_c = -HUGE_VAL;
    for (int i = 0; i < P->n; i++) {
        const double x = P->x[i];
        if (P->kind[i] == KIND_BOUNDARY && P->y[i] < 0.0 && x >= 0.0 && x < L) {
            bin[(int)floor(x / dx)] += P->msph[i];
            if (sph_fine(&s, i)) wall_f = fmin(wall_f, x); else wall_c = fmax(wall_c, x);
        }
        if (P->kind[i] == KIND_FLUID) {
            if (sph_fine(&s, i)) fluid_f = fmin(fluid_f, x); else fluid_c = fmax(fluid_c, x);
        }
    }
    const double b = sc.refine[0].box[0], due = rows * s.mass;
    int bad = 0, worst = 0;
    for (int k = 0; k < nb; k++)
        if (fabs(bin[k] - due) > 1e-9) bad++, worst = fabs(bin[k] - due) > fabs(bin[worst] - due) ? k : worst;
    printf("two levels, edge at L/2 + %g m (on the lattice: %g m): floor wall mass per dx %g kg/m (%d of %d "
           "stretches off, worst %g); level change of the wall at %g-%g m, of the fluid at %g-%g m\n", edge, b, due,
           bad, nb, bin[worst], wall_c, wall_f, fluid_c, fluid_f);
    CHECK(fabs(remainder(b, dx)) < 1e-12, "box edge %g m not on the coarse lattice's cell boundaries", b);
    CHECK(fabs(b - (0.5 * L + edge)) <= 0.5 * dx + 1e-12, "box edge moved from %g to %g m", 0.5 * L + edge, b);
    CHECK(bad == 0, "%d stretches of the floor with wall mass %g kg/m, %g due", bad, bin[worst], due);
    CHECK(wall_c < b && wall_f >= b && fluid_c < b && fluid_f >= b && wall_f - wall_c <= dx && fluid_f - fluid_c <= dx,
          "level change of the wall (%g-%g m) or the fluid (%g-%g m) not at the box's edge %g m", wall_c, wall_f,
          fluid_c, fluid_f, b);
    sim_free(&s);
}

/* jittered, moving two-level block beside walls, its cells built */
static void jittered_two_levels(Sim *s, Scene *sc, double dx)
{
    const double L = 0.5;
    two_levels(sc, L, dx, 9.81, 0.0);
    tank_walls(sc, L);
    CHECK(t_sim(s, sc) == 0, "setup");
    Particles *P = &s->P;
    for (int i = 0; i < P->n; i++)
        if (P->kind[i] == KIND_FLUID) {
            const double d = sph_fine(s, i) ? s->dx_fine : dx;
            P->vx[i] = t_rand() - 0.5, P->vy[i] = t_rand() - 0.5;
            P->x[i] += 0.3 * d * (t_rand() - 0.5), P->y[i] += 0.3 * d * (t_rand() - 0.5);
            P->rho[i] *= 1.0 + 0.01 * (t_rand() - 0.5);
        }
    cells_rebuild(s);
}

/* brute force over every pair: d rho/dt of the continuity equation at particle i (Eq. 9 with h_ij; the
 * loops' delta = 0); *pairs counts its pairs */
static double brute_drho(const Particles *P, int i, long *pairs)
{
    double dr = 0.0;
    for (int j = 0; j < P->n; j++) {
        if (j == i || P->kind[j] == KIND_REMOVED) continue;
        const double dx = P->x[i] - P->x[j], dy = P->y[i] - P->y[j], r = hypot(dx, dy);
        const double hij = 0.5 * (P->hs[i] + P->hs[j]);
        if (r >= 2.0 * hij) continue;
        const double F = kernel_F(KERNEL_WENDLAND_C2, r / hij, hij);
        dr += P->msph[j] * F * ((P->vx[i] - P->vx[j]) * dx + (P->vy[i] - P->vy[j]) * dy); /* Eq. 9 */
        ++*pairs;
    }
    return dr;
}

/* the symmetric and the gather refined loops agree, and the pairs across the two levels are met: brute force
 * over all pairs of d rho/dt of the continuity equation (Eq. 9 with h_ij) at the particles beside the level
 * change */
static void sym_vs_gather_and_brute(void)
{
    Scene sc;
    Sim s;
    jittered_two_levels(&s, &sc, 0.02);
    Particles *P = &s.P;
    const int n = P->n;
    double ea, ed, em;
    t_sym_vs_gather(&s, &ea, &ed, &em);
    printf("refined: symmetric vs gather: max |da| / max|a| = %.1e, max |d drho| / max|drho| = %.1e, mu %.1e\n",
           ea, ed, em);
    CHECK(ea < 1e-12 && ed < 1e-12 && em < 1e-12, "symmetric and gather refined loops differ");
    /* brute force: the continuity part with delta = 0, every pair */
    s.sc.delta = 0.0;
    forces_compute_mode(&s, 1);
    double worst = 0.0, scale = 0.0;
    int checked = 0;
    for (int i = 0; i < n; i++) {
        if (P->kind[i] != KIND_FLUID || fabs(P->x[i] - 0.25) > 0.06) continue; /* beside the level change */
        long pairs = 0;
        const double dr = brute_drho(P, i, &pairs);
        worst = fmax(worst, fabs(dr - P->drho[i]));
        scale = fmax(scale, fabs(dr));
        checked++;
    }
    printf("refined: d rho/dt beside the level change vs brute force over all pairs: %d particles, max error %.1e "
           "of %.1e\n", checked, worst, scale);
    CHECK(checked > 50 && worst < 1e-10 * scale, "the refined loop misses or miscounts pairs (%g of %g)", worst, scale);
    sim_free(&s);
}

/* the pair list (forces.c) of a cell build serves until the next: after every particle has moved m / 2 (m the
 * skin, the most the cell list allows before it rebuilds) in a random direction and the fine ones have taken
 * the graded h of where they are, the symmetric loop, on the list of the build, still meets every pair:
 * brute force over all pairs of d rho/dt (Eq. 9 with h_ij, delta = 0) at every fluid particle */
static void pairs_after_motion(void)
{
    Scene sc;
    Sim s;
    jittered_two_levels(&s, &sc, 0.02);
    s.sc.delta = 0.0;
    forces_compute_mode(&s, 1); /* builds the list */
    Particles *P = &s.P;
    const int n = P->n;
    const long gen = s.cl.gen;
    const double m = s.cl.size - 2.0 * s.h;
    for (int i = 0; i < n; i++) {
        const double a = 2.0 * T_PI * t_rand();
        P->x[i] += 0.4999 * m * cos(a), P->y[i] += 0.4999 * m * sin(a);
    }
    refine_grade(&s);
    forces_compute_mode(&s, 1);
    CHECK(s.cl.gen == gen && s.pl_gen == gen, "the list was rebuilt");
    double worst = 0.0, scale = 0.0;
    int checked = 0;
    long pairs = 0;
    for (int i = 0; i < n; i++) {
        if (P->kind[i] != KIND_FLUID) continue;
        const double dr = brute_drho(P, i, &pairs);
        worst = fmax(worst, fabs(dr - P->drho[i]));
        scale = fmax(scale, fabs(dr));
        checked++;
    }
    int listed = 0;
    for (int i = 0; i < s.pl_n; i++) listed += s.pl_len[i];
    printf("pair list after every particle moved m/2 = %.4f m: %d fluid particles, max error of d rho/dt %.1e of %.1e "
           "(brute force); %d listed candidates (of every kind) for %ld pairs of fluid particles counted from both sides\n",
           0.5 * m, checked, worst, scale, listed, pairs);
    CHECK(checked > 500 && worst < 1e-10 * scale, "the pair list misses pairs after the motion (%g of %g)", worst,
          scale);
    sim_free(&s);
}

/* closed, force-free, random velocities: momentum conserved over many steps across the two levels */
static void momentum(void)
{
    Scene sc;
    Sim s;
    two_levels(&sc, 0.5, 0.02, 0.0, 20.0);
    CHECK(t_sim(&s, &sc) == 0, "setup");
    Particles *P = &s.P;
    for (int i = 0; i < P->n; i++) {
        P->vx[i] = 0.5 * (t_rand() - 0.5), P->vy[i] = 0.5 * (t_rand() - 0.5);
        P->rho[i] = 1000.0 * (1.0 + 0.002 * (t_rand() - 0.5));
    }
    double px0 = 0, py0 = 0, pabs = 0;
    for (int i = 0; i < P->n; i++)
        px0 += P->msph[i] * P->vx[i], py0 += P->msph[i] * P->vy[i], pabs += P->msph[i] * hypot(P->vx[i], P->vy[i]);
    int bad = 0;
    for (int k = 0; k < 300 && !bad; k++) bad = sim_step(&s);
    CHECK(!bad, "non-finite particle");
    double px = 0, py = 0;
    for (int i = 0; i < P->n; i++) px += P->msph[i] * P->vx[i], py += P->msph[i] * P->vy[i];
    const double rel = hypot(px - px0, py - py0) / pabs;
    printf("refined: %d particles, 300 steps, t = %.4f s: |dP| / sum m|v| = %.2e\n", P->n, s.t, rel);
    CHECK(rel < 1e-12, "momentum drift %g", rel);
    sim_free(&s);
}

/* the depth inside the union of the boxes, by brute force: the nearest point of the union's edge (each face
 * sampled every 1e-4 m where no box continues past it) */
static double depth_brute(const Scene *sc, double x, double y)
{
    if (!refine_inside(sc, x, y)) return 0.0;
    double d = HUGE_VAL;
    for (int k = 0; k < sc->nrefine; k++) {
        const double *b = sc->refine[k].box;
        for (int f = 0; f < 4; f++) {
            const int vert = f & 1; /* faces x = b[0], x = b[2] (vert), y = b[1], y = b[3] */
            const double c = vert ? (f == 1 ? b[0] : b[2]) : (f == 0 ? b[1] : b[3]);
            const double lo = vert ? b[1] : b[0], hi = vert ? b[3] : b[2], out = (f >= 2) ? 1e-9 : -1e-9;
            for (double t = lo; t <= hi; t += 1e-4) {
                const double px = vert ? c : t, py = vert ? t : c;
                if (refine_inside(sc, px + (vert ? out : 0.0), py + (vert ? 0.0 : out))) continue;
                d = fmin(d, hypot(px - x, py - y));
            }
        }
    }
    return d;
}

/* the fine level's h is graded across a band at the edge of the boxes' union: h at the edge, h / 2 deeper than
 * the band, smooth in between (refine.c), with no rise at a face that another box continues past; checked
 * against the depth by brute force over an L-shaped union with a concave corner and two boxes that touch */
static void graded_h(void)
{
    Scene sc;
    Sim s;
    const double L = 0.4, dx = 0.02;
    two_levels(&sc, L, dx, 0.0, 20.0);
    free(sc.refine);
    sc.nrefine = 3;
    sc.refine = calloc(3, sizeof(Refine));
    const double b[3][4] = {{0.2, -0.4, 0.8, 0.8}, {0.1, 0.3, 0.3, 0.8}, {0.8, -0.4, 1.2, 0.8}};
    for (int k = 0; k < 3; k++) memcpy(sc.refine[k].box, b[k], sizeof b[k]);
    CHECK(t_sim(&s, &sc) == 0, "setup");
    const double W = s.hmap.W, dh = s.h - s.h_min;
    double err = 0.0, slope = 0.0;
    int n = 0;
    for (double y = -0.45; y < 0.85; y += 0.0037)
        for (double x = 0.05; x < 1.25; x += 0.0041) {
            if (!refine_inside(&sc, x, y)) continue;
            const double t = fmin(depth_brute(&sc, x, y) / W, 1.0);
            const double h = refine_h(&s, x, y), hb = s.h_min + dh * (1.0 - t * t * (3.0 - 2.0 * t));
            err = fmax(err, fabs(h - hb) / dh);
            slope = fmax(slope, fabs(refine_h(&s, x + 1e-3, y) - h) / 1e-3 * W / dh);
            n++;
        }
    const double h_shared = refine_h(&s, 0.8, 0.2), h_corner = refine_h(&s, 0.2 + 1e-6, 0.3 + 1e-6);
    const double h_edge = refine_h(&s, 0.2 + 1e-6, 0.0);
    printf("graded h: %d points of the union, max |h - h(brute-force depth)| = %.3f of h - h_fine, max slope %.2f "
           "(h - h_fine) / W (W = %.3f m); h at the outer edge %.6f, at the concave corner %.6f, at the shared face "
           "%.6f (h %.6f, h_fine %.6f)\n", n, err, slope, W, h_edge, h_corner, h_shared, s.h, s.h_min);
    CHECK(n > 10000 && err < 0.02, "the graded h misses the brute-force depth by %.3f of h - h_fine", err);
    CHECK(slope < 1.5 * 1.05, "the graded h is steeper than its smooth step: %.2f (h - h_fine) / W", slope);
    CHECK(fabs(h_edge - s.h) < 1e-3 * s.h && fabs(h_corner - s.h) < 1e-3 * s.h, "h at the union's edge");
    CHECK(h_shared == s.h_min, "h rises at a face that another box continues past: %g", h_shared);
    sim_free(&s);
    /* a box far larger than the domain: the raster covers the domain only, at a spacing that bounds its size */
    two_levels(&sc, L, dx, 0.0, 20.0);
    const double big[4] = {-1e4, -1e4, 1e4, 1e4};
    memcpy(sc.refine[0].box, big, sizeof big);
    CHECK(t_sim(&s, &sc) == 0, "setup with a box larger than the domain");
    const double nodes = (double)s.hmap.nx * s.hmap.ny;
    printf("graded h, a box of 2e4 m in a domain of %g m: raster %d x %d at %.4f m, h %.4f at the domain's corner\n",
           sc.domain[2] - sc.domain[0], s.hmap.nx, s.hmap.ny, s.hmap.ds, refine_h(&s, sc.domain[0], sc.domain[1]));
    CHECK(nodes <= 2.01e7 && refine_h(&s, 0.5 * L, 0.5 * L) == s.h_min
          && refine_h(&s, sc.domain[0] + 1e-3, sc.domain[1] + 1e-3) == s.h_min, "raster of a box beyond the domain");
    sim_free(&s);
}

/* a coarse particle moved into the box splits into four on the fine lattice, mass and momentum kept */
static void split(void)
{
    Scene sc;
    Sim s;
    const double L = 0.4, dx = 0.02;
    two_levels(&sc, L, dx, 0.0, 20.0);
    CHECK(t_sim(&s, &sc) == 0, "setup");
    Particles *P = &s.P;
    int i = -1;
    for (int k = 0; k < P->n; k++)
        if (P->kind[k] == KIND_FLUID && !sph_fine(&s, k) && (i < 0 || P->x[k] > P->x[i])) i = k;
    const int n0 = P->n;
    const double x = 0.6 * L, y = P->y[i], vx = 0.3, vy = -0.1, m = P->msph[i];
    P->x[i] = x, P->vx[i] = vx, P->vy[i] = vy;
    double M0 = 0, PX0 = 0, PY0 = 0;
    for (int k = 0; k < P->n; k++) M0 += P->msph[k], PX0 += P->msph[k] * P->vx[k], PY0 += P->msph[k] * P->vy[k];
    const int ns = refine_split(&s);
    P = &s.P;
    double M = 0, PX = 0, PY = 0, cx = 0, cy = 0;
    int on_lattice = 0;
    for (int k = 0; k < P->n; k++) M += P->msph[k], PX += P->msph[k] * P->vx[k], PY += P->msph[k] * P->vy[k];
    for (int k = 0; k < P->n; k++) {
        if (!(k == i || k >= n0)) continue;
        cx += 0.25 * P->x[k], cy += 0.25 * P->y[k];
        on_lattice += fabs(fabs(P->x[k] - x) - 0.25 * dx) < 1e-12 && fabs(fabs(P->y[k] - y) - 0.25 * dx) < 1e-12
                      && P->msph[k] == 0.25 * m && P->hs[k] == refine_h(&s, P->x[k], P->y[k]) && P->vx[k] == vx
                      && P->vy[k] == vy;
    }
    printf("split: %d split, %d -> %d particles, daughters on the fine lattice %d / 4, centre moved %.1e m, mass "
           "%.1e, momentum %.1e (relative)\n", ns, n0, P->n, on_lattice, hypot(cx - x, cy - y), fabs(M - M0) / M0,
           hypot(PX - PX0, PY - PY0) / fabs(PX0));
    CHECK(ns == 1 && P->n == n0 + 3 && s.n_split == 1, "split %d, n %d -> %d", ns, n0, P->n);
    CHECK(on_lattice == 4 && hypot(cx - x, cy - y) < 1e-12, "daughters not on the fine lattice (%d)", on_lattice);
    CHECK(fabs(M - M0) < 1e-12 * M0 && hypot(PX - PX0, PY - PY0) < 1e-12 * fabs(PX0), "mass or momentum changed");
    CHECK(refine_split(&s) == 0, "a fine particle split again");
    sim_free(&s);
}

/* a still tank of side L run to t_end: max |v| of its fluid at 0.5 s (the start-up motion of the lattice) */
static double still_vmax(Scene *sc, double t_end, long *split, long *lost)
{
    Sim s;
    CHECK(t_sim(&s, sc) == 0, "setup");
    int bad = 0;
    double vmax = 0.0;
    while (s.t < t_end && !bad) {
        bad = sim_step(&s);
        if (s.t >= 0.5 && vmax == 0.0)
            for (int i = 0; i < s.P.n; i++)
                if (s.P.kind[i] == KIND_FLUID) vmax = fmax(vmax, hypot(s.P.vx[i], s.P.vy[i]));
    }
    CHECK(!bad, "the still tank stopped at t = %.3f s (%s)", s.t, s.fail.what);
    *split = s.n_split, *lost = s.n_lost + s.n_crossed;
    sim_free(&s);
    return vmax;
}

/* still water in a tank whose right half is refined stays at rest: the level change drives no flow beyond the
 * start-up motion of a tank at the fine spacing throughout, and the water beside the level change holds the
 * floor (with a sharp step of h, or a band of 2 h, a fine particle there crept through the floor before 1 s) */
static void still_tank(void)
{
    Scene sc, fine;
    const double L = 0.4, dx = 0.02, t_end = 1.5;
    two_levels(&sc, L, dx, 9.81, 0.0);
    tank_walls(&sc, L);
    two_levels(&fine, L, 0.5 * dx, 9.81, 0.0);
    fine.nrefine = 0;
    tank_walls(&fine, L);
    long split, lost, split_f, lost_f;
    const double v = still_vmax(&sc, t_end, &split, &lost), vf = still_vmax(&fine, 0.5, &split_f, &lost_f);
    const double vref = sqrt(9.81 * L);
    printf("still tank, t = 0.5 s: max |v| = %.4f m/s = %.3f sqrt(g L) with the right half refined, %.4f m/s at the "
           "fine spacing throughout; refined tank to t = %g s: %ld split, %ld lost or through a wall\n", v,
           v / vref, vf, t_end, split, lost);
    CHECK(v < 2.0 * vf && v < 0.05 * vref, "the refined still tank moves: max |v| = %g m/s (fine: %g)", v, vf);
    CHECK(lost == 0 && lost_f == 0, "particles lost or through a wall in a still tank");
    CHECK(split <= 4, "a still tank split %ld particles", split);
}

int main(void)
{
    omp_set_num_threads(1);
    lattice_and_mass(0.0);
    lattice_and_mass(0.375 * 0.02); /* between the centres and the left fine points of the cells beside it */
    wall_tiles(0.0);
    wall_tiles(0.375 * 0.02);  /* moves back to L / 2 */
    wall_tiles(0.625 * 0.02);  /* moves on to L / 2 + dx */
    sym_vs_gather_and_brute();
    pairs_after_motion();
    momentum();
    graded_h();
    split();
    still_tank();
    return t_report();
}
