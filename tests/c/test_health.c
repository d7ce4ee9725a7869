/* test_health.c: the health checks (health.c, SCENE.md "Health checks").
 * - tait_energy against brute-force quadrature of p / rho^2 (Eq. 7), gamma = 7 and 1;
 * - the total energy it measures is conserved by the core: an inviscid (alpha = 0) column collapsing under
 *   gravity keeps kinetic + potential + internal within 0.1 % of E_ref over 400 steps at cfl 0.2;
 * - each check fires on the state it is meant for and names the particle: a particle at 1.5 c0 (Mach),
 *   energy added to a closed scene (energy), a 30 % compressed particle (density: a warning, not a stop);
 * - the energy check is off where the scene has an outlet. */
#include "testutil.h"

static double quad_energy(double rho, double rho0, double B, double gamma)
{
    const int n = 20000; /* Simpson over [rho0, rho] of p(r) / r^2 */
    const double h = (rho - rho0) / n;
    double s = 0.0;
    for (int k = 0; k <= n; k++) {
        const double r = rho0 + k * h;
        const double f = B * (pow(r / rho0, gamma) - 1.0) / (r * r);
        s += f * (k == 0 || k == n ? 1.0 : (k % 2 ? 4.0 : 2.0));
    }
    return s * h / 3.0;
}

static void energy_formula(void)
{
    const double rho0 = 1000.0, B = 30.0 * 30.0 * rho0 / 7.0;
    for (int g = 0; g < 2; g++) {
        const double gamma = g ? 1.0 : 7.0;
        double worst = 0.0;
        const double as[] = {0.7, 0.9, 0.99, 0.999, 1.001, 1.01, 1.1, 1.3};
        for (int k = 0; k < 8; k++) {
            const double a = as[k];
            const double e = tait_energy(a * rho0, rho0, B, gamma), q = quad_energy(a * rho0, rho0, B, gamma);
            worst = fmax(worst, fabs(e - q) / q);
            CHECK(e >= 0.0, "e(%g rho0) = %g < 0", a, e);
        }
        printf("tait_energy vs quadrature, gamma %g: max relative difference %.2e\n", gamma, worst);
        CHECK(worst < 1e-9, "gamma %g: tait_energy differs from quadrature by %g", gamma, worst);
        CHECK(tait_energy(rho0, rho0, B, gamma) == 0.0, "e(rho0) must be 0");
    }
}

/* a column L x 2L on a repulsive floor and side walls, under gravity */
static void column(Scene *sc, double L, double dx)
{
    t_scene(sc, L, dx, 9.81, 0.0);
    double v[8] = {0, 0, L, 0, L, 2 * L, 0, 2 * L};
    memcpy(sc->fluids[0].poly, v, sizeof v);
    sc->fluids[0].free_surface = 2 * L;
    sc->nwalls = 1;
    sc->walls = calloc(1, sizeof(Wall));
    snprintf(sc->walls[0].name, sizeof sc->walls[0].name, "tank");
    sc->walls[0].nv = 4;
    sc->walls[0].pts = malloc(8 * sizeof(double));
    double w[8] = {0, 3 * L, 0, 0, 4 * L, 0, 4 * L, 3 * L};
    memcpy(sc->walls[0].pts, w, sizeof w);
}

static void conserved(BoundaryKind b, double tol)
{
    Scene sc;
    Sim s;
    column(&sc, 0.2, 0.02);
    sc.alpha = 0.0; /* no dissipation: the energy must stay */
    sc.boundary = b;
    CHECK(t_sim(&s, &sc) == 0, "setup");
    CHECK(s.energy_on && s.Eref > 0, "closed scene: energy check on (E_ref %g)", s.Eref);
    Diagnostics d;
    double worst = 0.0, ekin_max = 0.0;
    int bad = 0;
    for (int k = 0; k < 400 && !bad; k++) {
        bad = sim_step(&s);
        sim_diagnostics(&s, &d);
        worst = fmax(worst, fabs(d.energy - s.Eref) / s.Eref);
        ekin_max = fmax(ekin_max, d.ekin);
    }
    printf("inviscid column, %s walls, 400 steps to t = %.3f s: E_ref %.2f J/m, kinetic up to %.2f J/m, "
           "max |E - E0| / E_ref = %.2e\n", scheme_name(BOUNDARY_NAMES, b), s.t, s.Eref, ekin_max, worst);
    CHECK(!bad, "the run failed");
    CHECK(ekin_max > 0.05 * s.Eref, "the column did not collapse (kinetic %g of %g)", ekin_max, s.Eref);
    CHECK(worst < tol, "total energy drifts by %g of E_ref", worst);
    CHECK(health_check(&s, &d) == 0 && s.fail.kind == FAIL_NONE, "a healthy run passes");
    sim_free(&s);
}

static void fires(void)
{
    Scene sc;
    Sim s;
    Diagnostics d;
    /* Mach: one particle at 1.5 c0 */
    column(&sc, 0.2, 0.02);
    CHECK(t_sim(&s, &sc) == 0, "setup");
    int i = 0, nf = 0;
    for (int k = 0; k < s.P.n; k++) nf += s.P.kind[k] == KIND_FLUID;
    for (int k = 0, seen = 0; k < s.P.n; k++)
        if (s.P.kind[k] == KIND_FLUID && seen++ == nf / 2) i = k;
    s.P.vx[i] = 1.5 * s.c0;
    sim_diagnostics(&s, &d);
    CHECK(health_check(&s, &d) == 1 && s.fail.kind == FAIL_MACH && s.fail.index == i, "Mach check (kind %d, index %d)",
          s.fail.kind, s.fail.index);
    printf("Mach: %s\n", s.fail.what);
    sim_free(&s);
    /* energy: every fluid particle given 0.2 sqrt(g L): kinetic ~ 2 % of E_ref, in a closed scene */
    column(&sc, 0.2, 0.02);
    CHECK(t_sim(&s, &sc) == 0, "setup");
    sim_diagnostics(&s, &d);
    CHECK(health_check(&s, &d) == 0, "the initial state passes");
    for (int k = 0; k < s.P.n; k++)
        if (s.P.kind[k] == KIND_FLUID) s.P.vy[k] = 0.2 * sqrt(9.81 * 0.2);
    sim_diagnostics(&s, &d);
    CHECK(health_check(&s, &d) == 1 && s.fail.kind == FAIL_ENERGY, "energy check (kind %d)", s.fail.kind);
    printf("energy: %s\n", s.fail.what);
    sim_free(&s);
    /* density: a 30 % compressed particle warns (checks.density_error 0.2) and goes on */
    column(&sc, 0.2, 0.02);
    CHECK(t_sim(&s, &sc) == 0, "setup");
    s.P.rho[i] = 1.3 * sc.rho0;
    sim_diagnostics(&s, &d);
    CHECK(d.irho == i && fabs(d.rho_err - 0.3) < 1e-12, "rho_err %g at %d", d.rho_err, d.irho);
    s.Emin = d.energy; /* the compressed particle's internal energy is not a gain here */
    CHECK(health_check(&s, &d) == 0 && s.warned_density && strstr(s.warning, "physics.c0"),
          "density warning (warned %d)", s.warned_density);
    CHECK(fabs(s.rho_err_max - 0.3) < 1e-12, "peak recorded %g", s.rho_err_max);
    sim_free(&s);
    /* an outlet makes it an open scene: no energy check */
    column(&sc, 0.2, 0.02);
    sc.noutlets = 1;
    sc.outlets = calloc(1, sizeof(Outlet));
    double b[4] = {0.7, -0.1, 0.8, 0.0};
    memcpy(sc.outlets[0].box, b, sizeof b);
    CHECK(t_sim(&s, &sc) == 0, "setup");
    CHECK(!s.energy_on, "energy check must be off with an outlet");
    sim_free(&s);
}

int main(void)
{
    energy_formula();
    conserved(BOUNDARY_DYNAMIC, 1e-3);
    conserved(BOUNDARY_REPULSIVE, 1e-3); /* with the Lennard-Jones energy of the wall (boundary_repulsive.h) */
    fires();
    return t_report();
}
