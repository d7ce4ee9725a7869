/* boundary_repulsive.h: Monaghan (1994) Lennard-Jones boundary force (per unit mass of the fluid particle)
 * f = D [ (r0/r)^p1 - (r0/r)^p2 ] r_ij / r^2   for r < r0, else 0;   p1 = 12, p2 = 4,
 * r0 = boundary particle spacing [m] (dx/2), D ~ g H_max [m^2/s^2].
 * Boundary particles of this scheme carry no SPH mass (they do not enter Eqs. 9-10). */
#ifndef SPH_BOUNDARY_REPULSIVE_H
#define SPH_BOUNDARY_REPULSIVE_H

/* returns the factor k such that f = k r_ij [1/s^2]; r2 = r^2 > 0, r02 = r0^2 */
static inline double repulsive_factor(double D, double r2, double r02)
{
    const double s = r02 / r2;   /* (r0/r)^2 */
    const double s2 = s * s;     /* (r0/r)^4 = (r0/r)^p2 */
    const double s6 = s2 * s2 * s2; /* (r0/r)^12 = (r0/r)^p1 */
    return r2 < r02 ? D * (s6 - s2) / r2 : 0.0;
}

/* the same with 1/r^2 given (no division) */
static inline double repulsive_factor_inv(double D, double ir2, double r2, double r02)
{
    const double s = r02 * ir2, s2 = s * s, s6 = s2 * s2 * s2;
    const double v = D * (s6 - s2) * ir2;
    return r2 < r02 ? v : 0.0;
}

/* the potential of that force per unit mass, U(r) = int_r^r0 |f| dr
 * = D [ ((r0/r)^12 - 1) / 12 - ((r0/r)^4 - 1) / 4 ] for r < r0, else 0 (U >= 0, U(r0) = 0) [m^2/s^2];
 * the health checks count it in the energy of a closed scene (health.c) */
static inline double repulsive_potential(double D, double r2, double r02)
{
    const double s = r02 / r2, s2 = s * s, s6 = s2 * s2 * s2;
    return r2 < r02 ? D * ((s6 - 1.0) / 12.0 - (s2 - 1.0) / 4.0) : 0.0;
}

#endif
