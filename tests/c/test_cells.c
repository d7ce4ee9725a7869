/* test_cells.c: the cell list (cells >= 2h, particles sorted by cell, 3x3 stencil) finds exactly the
 * brute-force neighbour sets (r < 2h) on random particle sets, with clusters and empty regions. */
#include "testutil.h"

static int cmp_i64(const void *a, const void *b)
{
    int64_t x = *(const int64_t *)a, y = *(const int64_t *)b;
    return (x > y) - (x < y);
}

int main(void)
{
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
            particles_add(&s, x, y, 0, 0, 1000.0, KIND_FLUID, -1);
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
