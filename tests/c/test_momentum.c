/* test_momentum.c: in a closed, force-free system (no gravity, no walls, random velocities) the pair forces
 * are antisymmetric, so total momentum is conserved to round-off over many steps, for every integrator,
 * kernel, viscosity and density scheme. Also total mass (constant particle masses) and the particle count. */
#include "testutil.h"

static void run(IntegratorKind integ, KernelKind kern, ViscKind visc, DensityKind dens)
{
    Scene sc;
    Sim s;
    t_scene(&sc, 0.5, 0.02, 0.0, 20.0);
    sc.integrator = integ, sc.kernel = kern, sc.visc = visc, sc.density = dens;
    sc.nu = 1e-3;
    CHECK(t_sim(&s, &sc) == 0, "setup");
    Particles *P = &s.P;
    for (int i = 0; i < P->n; i++) {
        P->vx[i] = 0.5 * (t_rand() - 0.5), P->vy[i] = 0.5 * (t_rand() - 0.5);
        P->rho[i] = 1000.0 * (1.0 + 0.002 * (t_rand() - 0.5));
        P->x[i] += 0.002 * (t_rand() - 0.5), P->y[i] += 0.002 * (t_rand() - 0.5);
    }
    double px0 = 0, py0 = 0, pabs = 0;
    for (int i = 0; i < P->n; i++) px0 += s.mass * P->vx[i], py0 += s.mass * P->vy[i], pabs += s.mass * hypot(P->vx[i], P->vy[i]);
    int n0 = P->n, bad = 0;
    for (int k = 0; k < 300 && !bad; k++) bad = sim_step(&s);
    CHECK(!bad, "non-finite particle");
    double px = 0, py = 0;
    for (int i = 0; i < P->n; i++) px += s.mass * P->vx[i], py += s.mass * P->vy[i];
    double rel = hypot(px - px0, py - py0) / pabs;
    printf("%s/%s/%s/%s: %d particles, 300 steps, t = %.4f s: |dP| / sum m|v| = %.2e\n",
           scheme_name(INTEGRATOR_NAMES, integ), scheme_name(KERNEL_NAMES, kern), scheme_name(VISC_NAMES, visc),
           scheme_name(DENSITY_NAMES, dens), P->n, s.t, rel);
    CHECK(P->n == n0 && s.n_lost == 0, "particles %d -> %d", n0, P->n);
    CHECK(rel < 1e-12, "momentum drift %g", rel);
    sim_free(&s);
}

/* a non-finite state is detected at once and the particle is named */
static void nonfinite(void)
{
    Scene sc;
    Sim s;
    t_scene(&sc, 0.5, 0.05, 9.81, 0.0);
    CHECK(t_sim(&s, &sc) == 0, "setup");
    CHECK(sim_step(&s) == 0, "a first normal step");
    s.P.vx[7] = NAN;
    int r = sim_step(&s);
    /* the NaN spreads to the neighbours within the step: any of them may be the first one reported */
    CHECK(r > 0 && !(isfinite(s.P.vx[r - 1]) && isfinite(s.P.rho[r - 1])), "non-finite velocity not reported (%d)", r);
    sim_free(&s);
}

/* the symmetric pair loop (each pair once, per-thread accumulators) and the gather loop (each pair from
 * both sides) give the same derivatives to round-off, with walls of both kinds in range */
static void sym_vs_gather(BoundaryKind b, KernelKind kern, ViscKind visc, DensityKind dens)
{
    Scene sc;
    Sim s;
    t_scene(&sc, 0.5, 0.02, 9.81, 0.0);
    sc.boundary = b, sc.kernel = kern, sc.visc = visc, sc.density = dens, sc.nu = 1e-3;
    sc.nwalls = 1;
    sc.walls = calloc(1, sizeof(Wall));
    sc.walls[0].nv = 4;
    sc.walls[0].pts = malloc(8 * sizeof(double));
    double w[8] = {0, 1, 0, 0, 0.5, 0, 0.5, 1};
    memcpy(sc.walls[0].pts, w, sizeof w);
    CHECK(t_sim(&s, &sc) == 0, "setup");
    Particles *P = &s.P;
    for (int i = 0; i < P->n; i++)
        if (P->kind[i] == KIND_FLUID) {
            P->vx[i] = t_rand() - 0.5, P->vy[i] = t_rand() - 0.5;
            P->x[i] += 0.01 * (t_rand() - 0.5), P->y[i] += 0.01 * (t_rand() - 0.5);
            P->rho[i] *= 1.0 + 0.01 * (t_rand() - 0.5);
        }
    cells_rebuild(&s);
    int n = P->n;
    double *a = malloc(sizeof(double) * 4 * (size_t)n);
    forces_compute_mode(&s, 0);
    for (int i = 0; i < n; i++) a[4 * i] = P->ax[i], a[4 * i + 1] = P->ay[i], a[4 * i + 2] = P->drho[i], a[4 * i + 3] = P->mumax[i];
    forces_compute_mode(&s, 1);
    double amax = 0, dmax = 0, ea = 0, ed = 0, em = 0;
    for (int i = 0; i < n; i++) {
        amax = fmax(amax, hypot(a[4 * i], a[4 * i + 1])), dmax = fmax(dmax, fabs(a[4 * i + 2]));
        ea = fmax(ea, hypot(P->ax[i] - a[4 * i], P->ay[i] - a[4 * i + 1]));
        ed = fmax(ed, fabs(P->drho[i] - a[4 * i + 2]));
        em = fmax(em, fabs(P->mumax[i] - a[4 * i + 3]));
    }
    printf("symmetric vs gather (%s, %s, %s, %s): max |da| / max|a| = %.1e, max |d drho| / max|drho| = %.1e, mu %.1e\n",
           scheme_name(BOUNDARY_NAMES, b), scheme_name(KERNEL_NAMES, kern), scheme_name(VISC_NAMES, visc),
           scheme_name(DENSITY_NAMES, dens), ea / amax, ed / dmax, em);
    CHECK(ea < 1e-12 * amax && ed < 1e-12 * dmax && em < 1e-12, "symmetric and gather loops differ");
    free(a);
    sim_free(&s);
}

int main(void)
{
    sym_vs_gather(BOUNDARY_REPULSIVE, KERNEL_CUBIC_SPLINE, VISC_ARTIFICIAL, DENSITY_CONTINUITY);
    sym_vs_gather(BOUNDARY_DYNAMIC, KERNEL_WENDLAND_C2, VISC_LAMINAR, DENSITY_DELTA);
    sym_vs_gather(BOUNDARY_REPULSIVE, KERNEL_CUBIC_SPLINE, VISC_ARTIFICIAL, DENSITY_DELTA);
    sym_vs_gather(BOUNDARY_DYNAMIC, KERNEL_CUBIC_SPLINE, VISC_ARTIFICIAL, DENSITY_CONTINUITY);
    sym_vs_gather(BOUNDARY_DYNAMIC, KERNEL_CUBIC_SPLINE, VISC_ARTIFICIAL, DENSITY_DELTA);
    nonfinite();
    run(INTEGRATOR_RK2, KERNEL_CUBIC_SPLINE, VISC_ARTIFICIAL, DENSITY_CONTINUITY);
    run(INTEGRATOR_SYMPLECTIC, KERNEL_CUBIC_SPLINE, VISC_ARTIFICIAL, DENSITY_CONTINUITY);
    run(INTEGRATOR_RK2, KERNEL_WENDLAND_C2, VISC_LAMINAR, DENSITY_DELTA);
    run(INTEGRATOR_SYMPLECTIC, KERNEL_WENDLAND_C2, VISC_LAMINAR, DENSITY_DELTA);
    return t_report();
}
