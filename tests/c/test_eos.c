/* test_eos.c: Tait equation of state (Eqs. 7-8): p(rho0) = 0, inverse, hydrostatic initial density. */
#include "testutil.h"

int main(void)
{
    const double rho0 = 1000.0, gam = 7.0, c0 = 40.0, B = c0 * c0 * rho0 / gam; /* Eq. 8 */
    CHECK(eos_pressure(rho0, rho0, B, gam) == 0.0, "p(rho0) = %g", eos_pressure(rho0, rho0, B, gam));
    double worst = 0.0;
    for (int k = 0; k < 1000; k++) {
        double rho = rho0 * (0.95 + 0.1 * t_rand());
        double p = eos_pressure(rho, rho0, B, gam);
        worst = fmax(worst, fabs(eos_density(p, rho0, B, gam) / rho - 1.0));
        CHECK((p > 0) == (rho > rho0), "sign of p at rho %g", rho);
    }
    CHECK(worst < 1e-14, "inverse relative error %g", worst);
    /* sound speed: dp/drho at rho0 = c0^2 */
    double e = 1e-4;
    double dpdr = (eos_pressure(rho0 + e, rho0, B, gam) - eos_pressure(rho0 - e, rho0, B, gam)) / (2 * e);
    CHECK(fabs(dpdr / (c0 * c0) - 1.0) < 1e-6, "dp/drho(rho0) = %g, c0^2 = %g", dpdr, c0 * c0);
    /* hydrostatic initial density of a scene: p(rho(depth)) = rho0 g depth */
    Scene sc;
    Sim s;
    t_scene(&sc, 1.0, 0.1, 9.81, 0.0);
    CHECK(t_sim(&s, &sc) == 0, "setup");
    printf("automatic c0 = %g m/s (%s)\n", s.c0, s.c0_rule);
    CHECK(fabs(s.c0 - 10.0 * sqrt(2 * 9.81 * 1.0)) < 1e-9, "automatic c0 %g", s.c0);
    for (double d = 0.0; d <= 1.0; d += 0.25) {
        double p = eos_pressure(hydrostatic_density(&s, d), rho0, s.B, gam);
        CHECK(fabs(p - rho0 * 9.81 * d) < 1e-9 * (1 + p), "hydrostatic p at depth %g: %g vs %g", d, p, rho0 * 9.81 * d);
    }
    sim_free(&s);
    return t_report();
}
