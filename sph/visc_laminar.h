/* visc_laminar.h: laminar viscosity of Lo & Shao (2002) (Morris et al. 1997 form):
 * (dv_i/dt)_visc = sum_j m_j 4 nu r_ij.grad_i W_ij / ((rho_i + rho_j)(r_ij^2 + eta^2)) v_ij
 * nu [m^2/s] the kinematic viscosity; with grad_i W_ij = F r_ij, r_ij.grad_i W_ij = F r2.
 * The time step is also limited by 0.125 h^2 / nu (Morris et al. 1997). */
#ifndef SPH_VISC_LAMINAR_H
#define SPH_VISC_LAMINAR_H

/* coefficient multiplying v_ij in the acceleration of i, per unit mass of j [1/(kg s)] * kg */
static inline double visc_laminar_coef(double nu4, double F, double r2, double eta2, double rhoi, double rhoj)
{
    return nu4 * F * r2 / ((rhoi + rhoj) * (r2 + eta2));
}

/* the same with ieta = 1/(r2 + eta2) and irs = 1/(rho_i + rho_j) given */
static inline double visc_laminar_coef_inv(double nu4, double F, double r2, double ieta, double irs)
{
    return nu4 * F * r2 * ieta * irs;
}

#endif
