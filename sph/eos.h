/* eos.h: the equation of state, in one place: Tait (the paper's Eqs. 7-8), its inverse, the sound speed and
 * the internal energy. Units: rho, rho0 [kg/m^3], p, B [Pa], c0 [m/s], gamma [-]. */
#ifndef SPH_EOS_H
#define SPH_EOS_H

#include <math.h>

/* B = c0^2 rho0 / gamma [Pa] (Eq. 8) */
static inline double eos_B(double c0, double rho0, double gamma)
{
    return c0 * c0 * rho0 / gamma;
}

/* p = B ((rho/rho0)^gamma - 1) [Pa] (Eq. 7) */
static inline double eos_pressure(double rho, double rho0, double B, double gamma)
{
    return B * (pow(rho / rho0, gamma) - 1.0);
}

/* Eq. 7 inverted: rho = rho0 (1 + p/B)^(1/gamma) [kg/m^3] */
static inline double eos_density(double p, double rho0, double B, double gamma)
{
    return rho0 * pow(1.0 + p / B, 1.0 / gamma);
}

/* p (Eq. 7) and c = c0 (rho/rho0)^((gamma-1)/2) (from dp/drho) of one particle, as the pair loops need them;
 * seven = (gamma == 7): (rho/rho0)^7 by multiplications, no pow */
static inline void eos_state(double rho, double rho0, double B, double c0, double gamma, int seven, double *p,
                             double *c)
{
    const double x = rho / rho0;
    double xg;
    if (seven) {
        const double x2 = x * x, x3 = x2 * x;
        xg = x3 * x3 * x; /* (rho/rho0)^7 */
    } else {
        xg = pow(x, gamma);
    }
    *p = B * (xg - 1.0); /* Eq. 7 */
    *c = c0 * sqrt(xg / x);
}

/* Internal energy per unit mass of the Tait fluid, e(rho) = int_rho0^rho p(r) / r^2 dr with Eq. 7:
 * e = B/rho0 [((rho/rho0)^(gamma-1) - 1) / (gamma-1) + rho0/rho - 1]
 * (gamma = 1: B/rho0 [ln(rho/rho0) + rho0/rho - 1]). e >= 0, e(rho0) = 0. [J/kg] */
static inline double tait_energy(double rho, double rho0, double B, double gamma)
{
    const double a = rho / rho0;
    if (fabs(gamma - 1.0) < 1e-12) return B / rho0 * (log(a) + 1.0 / a - 1.0);
    return B / rho0 * ((pow(a, gamma - 1.0) - 1.0) / (gamma - 1.0) + 1.0 / a - 1.0);
}

#endif
