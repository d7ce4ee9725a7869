/* test_contact.c: the wall-contact force (boundary_contact.h, contact.c) against its definition, brute force:
 * zero beyond r_c and for a particle in its lattice place, f = k (r_c - d) along the offset from the nearest
 * point of the polyline, one push (radial) beside a convex corner and two beside a concave one, none on the
 * solid side, and the force is minus the gradient of the potential that the health checks count. */
#include "testutil.h"

static void place(Sim *s, int i, double x, double y)
{
    s->P.x[i] = x, s->P.y[i] = y;
    s->P.cell[i] = cells_index(&s->cl, x, y);
}

/* contact acceleration of particle i alone (the others far away) */
static void accel(Sim *s, int i, double *ax, double *ay)
{
    for (int j = 0; j < s->P.n; j++) s->P.ax[j] = s->P.ay[j] = 0.0;
    contact_forces(s);
    *ax = s->P.ax[i], *ay = s->P.ay[i];
}

int main(void)
{
    Scene sc;
    Sim s;
    t_scene(&sc, 0.2, 0.02, 9.81, 0.0);
    sc.boundary = BOUNDARY_DYNAMIC;
    sc.wall_contact = 0.25;
    sc.nwalls = 1;
    sc.walls = calloc(1, sizeof(Wall));
    snprintf(sc.walls[0].name, sizeof sc.walls[0].name, "step");
    /* floor y = 0 from x = -0.5 to 0.3, up the face x = 0.3 to y = 0.5 (a concave corner at (0.3, 0)), then
     * across to x = 0.4 (a convex corner at (0.3, 0.5)): the fluid is on the left, above the floor and
     * upstream of the face, as at the weir's crest */
    double w[8] = {-0.5, 0.0, 0.3, 0.0, 0.3, 0.5, 0.4, 0.5};
    sc.walls[0].nv = 4;
    sc.walls[0].pts = malloc(sizeof w);
    memcpy(sc.walls[0].pts, w, sizeof w);
    CHECK(t_sim(&s, &sc) == 0, "setup");
    cells_rebuild(&s);
    const double dx = sc.dx, rc = 0.25 * dx, k = (s.c0 / s.h) * (s.c0 / s.h);
    int i = -1;
    for (int j = 0; j < s.P.n; j++)
        if (s.P.kind[j] == KIND_FLUID) {
            if (i < 0) i = j;
            else place(&s, j, -0.45, 0.15); /* the others out of reach of every wall */
        }
    CHECK(i >= 0, "a fluid particle");
    double ax, ay;
    place(&s, i, 0.0, 0.5 * dx); /* its lattice place above the floor */
    accel(&s, i, &ax, &ay);
    CHECK(ax == 0.0 && ay == 0.0, "no force at d = dx/2 (%g, %g)", ax, ay);
    const double d = 0.1 * dx;
    place(&s, i, 0.0, d); /* above the floor's interior */
    accel(&s, i, &ax, &ay);
    CHECK(fabs(ax) < 1e-12 * k * rc && fabs(ay - k * (rc - d)) < 1e-9 * k * rc, "floor: f = k (r_c - d) up: (%g, %g)"
          " expected (0, %g)", ax, ay, k * (rc - d));
    place(&s, i, 0.0, -d); /* below the floor: it has crossed, no force (walls_check stops the run) */
    accel(&s, i, &ax, &ay);
    CHECK(ax == 0.0 && ay == 0.0, "solid side: no force (%g, %g)", ax, ay);
    place(&s, i, 0.3 - d, 0.25); /* beside the face */
    accel(&s, i, &ax, &ay);
    CHECK(fabs(ax + k * (rc - d)) < 1e-9 * k * rc && fabs(ay) < 1e-12 * k * rc, "face: f = -k (r_c - d) x");
    place(&s, i, 0.3 - d, d); /* in the concave corner: both faces push */
    accel(&s, i, &ax, &ay);
    CHECK(fabs(ax + k * (rc - d)) < 1e-9 * k * rc && fabs(ay - k * (rc - d)) < 1e-9 * k * rc,
          "concave corner: both faces (%g, %g)", ax, ay);
    const double e = d / sqrt(2.0);
    place(&s, i, 0.3 - e, 0.5 + e); /* beside the convex corner: once, radially from the vertex */
    accel(&s, i, &ax, &ay);
    CHECK(fabs(ax + k * (rc - d) / sqrt(2.0)) < 1e-9 * k * rc && fabs(ay - k * (rc - d) / sqrt(2.0)) < 1e-9 * k * rc,
          "convex corner: one radial push (%g, %g), expected (%g, %g)", ax, ay, -k * (rc - d) / sqrt(2.0),
          k * (rc - d) / sqrt(2.0));
    /* the force is minus the gradient of the potential: central differences of contact_energy / m */
    const double x0 = 0.3 - 0.6 * rc, y0 = 0.5 + 0.3 * rc, hh = 1e-6 * dx;
    place(&s, i, x0, y0);
    accel(&s, i, &ax, &ay);
    place(&s, i, x0 + hh, y0);
    const double exp_ = contact_energy(&s) / s.mass;
    place(&s, i, x0 - hh, y0);
    const double exm = contact_energy(&s) / s.mass;
    place(&s, i, x0, y0 + hh);
    const double eyp = contact_energy(&s) / s.mass;
    place(&s, i, x0, y0 - hh);
    const double eym = contact_energy(&s) / s.mass;
    const double gx = -(exp_ - exm) / (2 * hh), gy = -(eyp - eym) / (2 * hh);
    CHECK(fabs(gx - ax) < 1e-5 * k * rc && fabs(gy - ay) < 1e-5 * k * rc, "f = -grad U: (%g, %g) vs (%g, %g)", ax,
          ay, gx, gy);
    sim_free(&s);
    return t_report();
}
