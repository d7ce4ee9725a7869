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
    t_sim_free(&s);
}

int main(void)
{
    run(INTEGRATOR_RK2, KERNEL_CUBIC_SPLINE, VISC_ARTIFICIAL, DENSITY_CONTINUITY);
    run(INTEGRATOR_SYMPLECTIC, KERNEL_CUBIC_SPLINE, VISC_ARTIFICIAL, DENSITY_CONTINUITY);
    run(INTEGRATOR_RK2, KERNEL_WENDLAND_C2, VISC_LAMINAR, DENSITY_DELTA);
    run(INTEGRATOR_SYMPLECTIC, KERNEL_WENDLAND_C2, VISC_LAMINAR, DENSITY_DELTA);
    return t_report();
}
