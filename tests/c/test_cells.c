/* test_cells.c: the cell list (cells >= 2h, particles sorted by cell, 3x3 stencil) finds exactly the
 * brute-force neighbour sets (r < 2h) on random particle sets, with clusters and empty regions; and the
 * skin (cells_update): while particles move, added and removed, the cells of the last build still hold every
 * brute-force pair (r < 2h at the current positions), also at rk2's midpoint (0.2 skin further). */
#include "testutil.h"

static int cmp_i64(const void *a, const void *b)
{
    int64_t x = *(const int64_t *)a, y = *(const int64_t *)b;
    return (x > y) - (x < y);
}

/* the 3x3 cells of i's build cell hold every j within 2h of i at positions (x, y); returns the misses */
static long missed_pairs(const Sim *s, const double *x, const double *y)
{
    const CellList *cl = &s->cl;
    const double R2 = 4.0 * s->h * s->h;
    long miss = 0;
    for (int i = 0; i < s->P.n; i++) {
        if (s->P.kind[i] == KIND_REMOVED) continue;
        const int c = s->P.cell[i];
        for (int j = 0; j < s->P.n; j++) {
            if (j == i || s->P.kind[j] == KIND_REMOVED) continue;
            const double dx = x[i] - x[j], dy = y[i] - y[j];
            if (dx * dx + dy * dy >= R2) continue;
            int found = 0;
            for (int row = c - cl->nx; row <= c + cl->nx && !found; row += cl->nx)
                found = j >= cl->start[row - 1] && j < cl->start[row + 2];
            miss += !found;
        }
    }
    return miss;
}

static void skin_test(void)
{
    Scene sc;
    Sim s;
    t_scene(&sc, 1.0, 0.05, 0.0, 10.0);
    CHECK(t_sim(&s, &sc) == 0, "setup");
    const int n0 = s.P.n;
    /* velocities by id, midpoints by index; room for the n0 particles that may be added */
    double *vx = malloc(sizeof(double) * 8 * (size_t)n0), *vy = vx + 2 * n0, *mx = vy + 2 * n0, *my = mx + 2 * n0;
    const double skin = s.cl.size - 2.0 * s.h;
    CHECK(fabs(skin - SPH_CELL_SKIN * 2.0 * s.h) < 1e-12 * s.h, "skin %g, expected %g", skin, SPH_CELL_SKIN * 2.0 * s.h);
    /* each particle gets its own velocity (up to 1 m/s, random direction); a step moves the fastest 0.05 skin,
     * and the midpoint check puts every particle as far along its velocity as the time step lets rk2's midpoint
     * be (0.2 skin for the fastest: dt <= 0.4 skin / |v|_max, integrator.c) */
    for (int i = 0; i < 2 * n0; i++) {
        const double a = 2.0 * T_PI * t_rand(), u = t_rand();
        vx[i] = u * cos(a), vy[i] = u * sin(a);
    }
    const double dt = 0.05 * skin / 1.0, dmid = 0.2 * skin / 1.0;
    long miss = 0, miss_mid = 0;
    int builds = 0, steps = 120, added = 0, removed = 0;
    for (int k = 0; k < steps; k++) {
        builds += cells_update(&s);
        Particles *P = &s.P;
        for (int i = 0; i < P->n; i++) mx[i] = P->x[i] + dmid * vx[P->id[i]], my[i] = P->y[i] + dmid * vy[P->id[i]];
        miss += missed_pairs(&s, P->x, P->y);
        miss_mid += missed_pairs(&s, mx, my);
        for (int i = 0; i < P->n; i++)
            if (P->kind[i] != KIND_REMOVED) P->x[i] += dt * vx[P->id[i]], P->y[i] += dt * vy[P->id[i]];
        if (k % 40 == 3 && added < n0) { /* an inflow: a new particle beside the block */
            particles_add(&s, -0.1, 0.5, 0.0, 0.0, 1000.0, KIND_FLUID, -1, 0);
            added++;
        }
        if (k % 10 == 6) { /* an outflow: removed as openbc.c does, out of every support */
            const int i = (int)(t_rand() * P->n);
            if (P->kind[i] == KIND_FLUID) {
                P->kind[i] = KIND_REMOVED, P->msph[i] = 0.0, P->x[i] = P->y[i] = 1e30;
                removed++;
            }
        }
    }
    printf("skin: %d particles (%d added, %d removed), %d steps, %d builds\n", s.P.n, added, removed, steps, builds);
    CHECK(miss == 0, "skin: %ld pairs within 2h outside the build's 3x3 cells", miss);
    CHECK(miss_mid == 0, "skin: %ld pairs within 2h at the midpoint outside the build's 3x3 cells", miss_mid);
    CHECK(builds > 3 && builds < steps / 2, "skin: %d builds in %d steps (the skin should both serve and expire)", builds, steps);
    free(vx);
    sim_free(&s);
}

int main(void)
{
    skin_test();
    for (int set = 0; set < 4; set++) {
        Scene sc;
        Sim s;
        t_scene(&sc, 1.0, 0.05, 0.0, 10.0);
        CHECK(t_sim(&s, &sc) == 0, "setup");
        /* replace the lattice by random points (uniform + a dense cluster) */
        int n = 3000 + 1000 * set;
        s.P.n = 0;
        for (int i = 0; i < n; i++) {
            double x, y;
            if (i % 3 == 0) x = 0.3 + 0.05 * t_rand(), y = 0.6 + 0.05 * t_rand();
            else x = -0.5 + 2.0 * t_rand(), y = -0.5 + 2.0 * t_rand();
            particles_add(&s, x, y, 0, 0, 1000.0, KIND_FLUID, -1, 0);
        }
        cells_rebuild(&s);
        CHECK(s.P.n == n, "rebuild kept %d of %d", s.P.n, n);
        const double R2 = 4.0 * s.h * s.h;
        const CellList *cl = &s.cl;
        int64_t *a = malloc(sizeof(int64_t) * (size_t)n), *b = malloc(sizeof(int64_t) * (size_t)n);
        long mism = 0, pairs = 0, sorted_bad = 0;
        for (int i = 0; i < n; i++) {
            if (i > 0 && cells_index(cl, s.P.x[i], s.P.y[i]) < cells_index(cl, s.P.x[i - 1], s.P.y[i - 1])) sorted_bad++;
            int na = 0, nb = 0;
            int gx = (int)((s.P.x[i] - cl->x0) / cl->size), gy = (int)((s.P.y[i] - cl->y0) / cl->size);
            for (int row = gy - 1; row <= gy + 1; row++)
                for (int j = cl->start[row * cl->nx + gx - 1]; j < cl->start[row * cl->nx + gx + 2]; j++) {
                    double dx = s.P.x[i] - s.P.x[j], dy = s.P.y[i] - s.P.y[j];
                    if (j != i && dx * dx + dy * dy < R2) a[na++] = s.P.id[j];
                }
            for (int j = 0; j < n; j++) {
                double dx = s.P.x[i] - s.P.x[j], dy = s.P.y[i] - s.P.y[j];
                if (j != i && dx * dx + dy * dy < R2) b[nb++] = s.P.id[j];
            }
            qsort(a, (size_t)na, sizeof *a, cmp_i64);
            qsort(b, (size_t)nb, sizeof *b, cmp_i64);
            if (na != nb || memcmp(a, b, sizeof *a * (size_t)na)) mism++;
            pairs += nb;
        }
        printf("set %d: %d particles, %ld neighbour pairs, %ld mismatching particles\n", set, n, pairs, mism);
        CHECK(mism == 0, "set %d: %ld particles with a different neighbour set", set, mism);
        CHECK(sorted_bad == 0, "set %d: %ld particles out of cell order", set, sorted_bad);
        free(a), free(b);
        sim_free(&s);
    }
    return t_report();
}
