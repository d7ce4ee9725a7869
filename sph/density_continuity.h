/* density_continuity.h: the SPH continuity equation, the paper's Eq. 9:
 * d rho_i / dt = sum_j m_j v_ij . grad_i W_ij = sum_j m_j F (v_ij . r_ij), and the same for j (v_ji . r_ji =
 * v_ij . r_ij). Hooks: schemes.h. */
#if defined(SCHEME_HEADERS) && !defined(SPH_DENSITY_CONTINUITY_H)
#define SPH_DENSITY_CONTINUITY_H

static inline void continuity_pair(const PairCtx *k, double h, double F, double vr, double mi, double mj, double rhoi,
                                   double rhoj, double irhoj, double Vi, double dy, double r2, double ieta,
                                   double *di, double *dj)
{
    (void)k, (void)h, (void)rhoi, (void)rhoj, (void)irhoj, (void)Vi, (void)dy, (void)r2, (void)ieta;
    const double cont = F * vr; /* Eq. 9, per unit mass of the other */
    *di = mj * cont, *dj = mi * cont;
}

#endif
