/* visc_artificial.h: Monaghan (1992) artificial viscosity, the paper's Eqs. 13-14.
 * mu_ij = h v_ij.r_ij / (r_ij^2 + eta^2), eta^2 = 0.01 h^2                                 (Eq. 14)
 * Pi_ij = (-alpha c_ij mu_ij + beta mu_ij^2) / rho_ij   if v_ij.r_ij < 0, else 0            (Eq. 13)
 * c_ij, rho_ij: means of the pair. Enters Eq. 10 beside p_i/rho_i^2 + p_j/rho_j^2. Hooks: schemes.h. */
#if defined(SCHEME_HEADERS) && !defined(SPH_VISC_ARTIFICIAL_H)
#define SPH_VISC_ARTIFICIAL_H

#include <math.h>

/* mu_ij [m/s] (Eq. 14) for an approaching pair inside the support, else 0; h = the pair's smoothing length
 * [m], vr = v_ij . r_ij [m^2/s], r2 = |r_ij|^2 [m^2], ieta = 1 / (r2 + eta^2) [1/m^2] */
static inline double artificial_mu(const PairCtx *k, double h, double vr, double r2, double ieta)
{
    (void)k;
    const double mur = h * vr * ieta;
    return (r2 < 4.0 * h * h) & (vr < 0.0) ? mur : 0.0;
}

/* Pi_ij [m^2/s^2] (Eq. 13) with c_ij = (c_i + c_j)/2 and 1/rho_ij = 2 irs, irs = 1 / (rho_i + rho_j) */
static inline double artificial_Pi(const PairCtx *k, double mu, double ci, double cj, double irs)
{
    return (-k->alpha * 0.5 * (ci + cj) * mu + k->beta * mu * mu) * 2.0 * irs;
}

/* no velocity term */
static inline void artificial_vel(const PairCtx *k, double F, double r2, double ieta, double irs, double dvx,
                                  double dvy, double *lx, double *ly)
{
    (void)k, (void)F, (void)r2, (void)ieta, (void)irs, (void)dvx, (void)dvy, (void)lx, (void)ly;
}

/* no limit of its own: the Courant condition has max |mu_ij| in it (integrator.c) */
static inline double artificial_dt(const Sim *s)
{
    (void)s;
    return INFINITY;
}

#endif
