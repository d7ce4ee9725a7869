/* density_delta.h: delta-SPH density diffusion (Molteni & Colagrossi 2009), added to Eq. 9:
 * D_i = 2 delta h c0 sum_j (rho_j - rho_i - (rho_j^H - rho_i^H)) (r_ji . grad_i W_ij) / (r^2 + eta^2) V_j
 * with V_j = m_j / rho_j and r_ji . grad_i W_ij = -F r2. The hydrostatic part rho^H (Fourtakas et al. 2019,
 * as in DualSPHysics) is removed so still water keeps its hydrostatic density gradient:
 * rho_j^H - rho_i^H = rho0 [ (1 + rho0 g (y_i - y_j) / B)^(1/gamma) - 1 ], linearised here as
 * rho0^2 g (y_i - y_j) / (gamma B) = rho0 g (y_i - y_j) / c0^2 (|g| [m/s^2], y up). Hooks: schemes.h. */
#if defined(SCHEME_HEADERS) && !defined(SPH_DENSITY_DELTA_H)
#define SPH_DENSITY_DELTA_H

/* the diffusion of the pair per unit volume of the other particle [kg/m^3/s per m^2/m^2]: dcoef = 2 delta h c0
 * [m^2/s]; gc2 = rho0 |g| / c0^2 [kg/m^4]; dy = y_i - y_j [m]; ieta = 1 / (r2 + eta^2) */
static inline double delta_diffusion(double dcoef, double rhoi, double rhoj, double gc2, double dy, double F,
                                     double r2, double ieta)
{
    return dcoef * ((rhoj - rhoi) - gc2 * dy) * (-F * r2) * ieta;
}

/* Eq. 9 plus the diffusion, antisymmetric in i, j: i gets base V_j, j gets -base V_i; h = the pair's smoothing
 * length [m] (dcoef = 2 delta h c0 = dcoef1 h) */
static inline void delta_pair(const PairCtx *k, double h, double F, double vr, double mi, double mj, double rhoi,
                              double rhoj, double irhoj, double Vi, double dy, double r2, double ieta, double *di,
                              double *dj)
{
    continuity_pair(k, h, F, vr, mi, mj, rhoi, rhoj, irhoj, Vi, dy, r2, ieta, di, dj); /* Eq. 9 */
    const double base = delta_diffusion(k->dcoef1 * h, rhoi, rhoj, k->gc2, dy, F, r2, ieta);
    *di += base * mj * irhoj; /* Molteni & Colagrossi (2009) */
    *dj -= base * Vi;
}

#endif
