/* visc_artificial.h: Monaghan (1992) artificial viscosity, the paper's Eqs. 13-14.
 * mu_ij = h v_ij.r_ij / (r_ij^2 + eta^2), eta^2 = 0.01 h^2                                 (Eq. 14)
 * Pi_ij = (-alpha c_ij mu_ij + beta mu_ij^2) / rho_ij   if v_ij.r_ij < 0, else 0            (Eq. 13)
 * c_ij, rho_ij: means of the pair. Enters Eq. 10 beside p_i/rho_i^2 + p_j/rho_j^2. */
#ifndef SPH_VISC_ARTIFICIAL_H
#define SPH_VISC_ARTIFICIAL_H

/* mu_ij [m/s] (Eq. 14); vr = v_ij . r_ij [m^2/s], r2 = |r_ij|^2 [m^2], eta2 = 0.01 h^2 [m^2] */
static inline double visc_mu(double h, double vr, double r2, double eta2)
{
    return vr < 0.0 ? h * vr / (r2 + eta2) : 0.0;
}

/* Pi_ij [m^2/s^2] (Eq. 13) */
static inline double visc_Pi(double mu, double alpha, double beta, double cij, double rhoij)
{
    return (-alpha * cij * mu + beta * mu * mu) / rhoij;
}

#endif
