/* density_continuity.h: the SPH continuity equation, the paper's Eq. 9:
 * d rho_i / dt = sum_j m_j v_ij . grad_i W_ij = sum_j m_j F (v_ij . r_ij) */
#ifndef SPH_DENSITY_CONTINUITY_H
#define SPH_DENSITY_CONTINUITY_H

static inline double continuity_term(double mj, double F, double vr)
{
    return mj * F * vr;
}

#endif
