/* visc_laminar.h: laminar viscosity of Lo & Shao (2002) (Morris et al. 1997 form):
 * (dv_i/dt)_visc = sum_j m_j 4 nu r_ij.grad_i W_ij / ((rho_i + rho_j)(r_ij^2 + eta^2)) v_ij
 * nu [m^2/s] the kinematic viscosity; with grad_i W_ij = F r_ij, r_ij.grad_i W_ij = F r2. The artificial
 * term of Eqs. 13-14 (visc_artificial.h) is kept beside it (0 with alpha = beta = 0).
 * The time step is also limited by 0.125 h^2 / nu (Morris et al. 1997). Hooks: schemes.h. */
#if defined(SCHEME_HEADERS) && !defined(SPH_VISC_LAMINAR_H)
#define SPH_VISC_LAMINAR_H

#include <math.h>

static inline double laminar_mu(const PairCtx *k, double h, double vr, double r2, double ieta)
{
    return artificial_mu(k, h, vr, r2, ieta); /* Eq. 14 */
}

static inline double laminar_Pi(const PairCtx *k, double mu, double ci, double cj, double irs)
{
    return artificial_Pi(k, mu, ci, cj, irs); /* Eq. 13 */
}

/* l = 4 nu F r2 / ((rho_i + rho_j)(r2 + eta^2)) v_ij, per unit mass of the other particle [m^2/(kg s)] */
static inline void laminar_vel(const PairCtx *k, double F, double r2, double ieta, double irs, double dvx,
                               double dvy, double *lx, double *ly)
{
    const double lam = k->nu4 * F * r2 * ieta * irs; /* Lo & Shao (2002) */
    *lx = lam * dvx, *ly = lam * dvy;
}

/* 0.125 h^2 / nu [s] (Morris et al. 1997) */
static inline double laminar_dt(const Sim *s)
{
    return s->sc.nu > 0 ? 0.125 * s->h * s->h / s->sc.nu : INFINITY;
}

#endif
