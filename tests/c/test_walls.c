/* test_walls.c: a fluid particle whose step crosses a wall polyline is detected and named (the run stops
 * there); particles moving along the wall or towards it without crossing are left alone. */
#include "testutil.h"

int main(void)
{
    Scene sc;
    Sim s;
    t_scene(&sc, 0.2, 0.02, 9.81, 0.0);
    sc.nwalls = 1;
    sc.walls = calloc(1, sizeof(Wall));
    snprintf(sc.walls[0].name, sizeof sc.walls[0].name, "floor");
    sc.walls[0].nv = 3;
    sc.walls[0].pts = malloc(6 * sizeof(double));
    double w[6] = {-0.5, 0.0, 0.3, 0.0, 0.3, 0.5}; /* floor, then a vertical wall at x = 0.3 */
    memcpy(sc.walls[0].pts, w, sizeof w);
    CHECK(t_sim(&s, &sc) == 0, "setup");
    CHECK(s.nseg == 2, "segments %d", s.nseg);
    cells_rebuild(&s);
    Particles *P = &s.P;
    /* give every fluid particle a start position; move four of them */
    int a = -1, b = -1, c = -1, d = -1;
    for (int i = 0; i < P->n; i++) {
        P->x0[i] = P->x[i], P->y0[i] = P->y[i];
        if (P->kind[i] != KIND_FLUID) continue;
        if (a < 0 && P->y[i] < 0.02) a = i;                                /* bottom row: through the floor */
        else if (b < 0 && P->y[i] < 0.02) b = i;                           /* bottom row: along the floor */
        else if (c < 0 && P->x[i] > 0.18 && P->y[i] > 0.1) c = i;          /* right column: through x = 0.3? no */
        else if (d < 0 && P->y[i] > 0.1 && P->y[i] < 0.15 && P->x[i] < 0.05) d = i;
    }
    CHECK(a >= 0 && b >= 0 && c >= 0 && d >= 0, "picked particles");
    P->y[a] = -0.005;                       /* crossed the floor */
    P->x[b] += 0.005;                       /* moved along it */
    P->x[c] = 0.29;                         /* towards x = 0.3 but still inside */
    P->x[d] = P->x0[d] + 0.001;             /* plain motion */
    int64_t ida = P->id[a];
    int r = walls_check(&s);
    CHECK(r == a + 1 && s.n_crossed == 1, "first crossing reported as %d (expected %d), crossed %ld", r, a + 1,
          s.n_crossed);
    CHECK(s.fail.kind == FAIL_WALL && s.fail.index == a && P->id[a] == ida, "failure names the particle");
    CHECK(strstr(s.fail.what, "\"floor\"") != NULL, "failure names the wall: %s", s.fail.what);
    CHECK(P->kind[a] == KIND_FLUID && P->kind[b] == KIND_FLUID && P->kind[c] == KIND_FLUID &&
              P->kind[d] == KIND_FLUID, "nothing removed: the state stays as it was for the snapshot");
    /* put a back; a particle crossing the vertical part from the left */
    P->y[a] = P->y0[a];
    P->x0[c] = 0.29, P->x[c] = 0.31;
    P->cell[c] = cells_index(&s.cl, 0.29, P->y[c]); /* as after a cell-list build */
    r = walls_check(&s);
    CHECK(r == c + 1 && s.fail.index == c, "crossing x = 0.3 detected (%d, expected %d)", r, c + 1);
    /* moving back to where it was: no crossing */
    P->x[c] = P->x0[c] = 0.29;
    CHECK(walls_check(&s) == 0, "no crossing after the particle is back");
    sim_free(&s);
    return t_report();
}
