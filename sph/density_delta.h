/* density_delta.h: delta-SPH density diffusion (Molteni & Colagrossi 2009), added to Eq. 9:
 * D_i = 2 delta h c0 sum_j (rho_j - rho_i - (rho_j^H - rho_i^H)) (r_ji . grad_i W_ij) / (r^2 + eta^2) V_j
 * with V_j = m_j / rho_j and r_ji . grad_i W_ij = -F r2. The hydrostatic part rho^H (Fourtakas et al. 2019,
 * as in DualSPHysics) is removed so still water keeps its hydrostatic density gradient:
 * rho_j^H - rho_i^H = rho0 [ (1 + rho0 g (y_i - y_j) / B)^(1/gamma) - 1 ], linearised here as
 * rho0^2 g (y_i - y_j) / (gamma B) = rho0 g (y_i - y_j) / c0^2 (|g| [m/s^2], y up). */
#ifndef SPH_DENSITY_DELTA_H
#define SPH_DENSITY_DELTA_H

/* dcoef = 2 delta h c0 [m^2/s]; gc2 = rho0 |g| / c0^2 [kg/m^4]; dy = y_i - y_j [m] */
static inline double delta_term(double dcoef, double rhoi, double rhoj, double gc2, double dy, double F,
                                double r2, double eta2, double mj)
{
    const double drho = (rhoj - rhoi) - gc2 * dy;
    return dcoef * drho * (-F * r2) / (r2 + eta2) * mj / rhoj;
}

/* the same with ieta = 1/(r2 + eta2) and the volume Vj = m_j / rho_j given */
static inline double delta_term_v(double dcoef, double rhoi, double rhoj, double gc2, double dy, double F,
                                  double r2, double ieta, double Vj)
{
    return dcoef * ((rhoj - rhoi) - gc2 * dy) * (-F * r2) * ieta * Vj;
}

#endif
