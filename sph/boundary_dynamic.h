/* boundary_dynamic.h: dynamic boundary particles (Crespo, Gomez-Gesteira & Dalrymple 2007).
 * Fixed particles in several layers (spacing dx, extra layers to the right of each wall polyline) that enter
 * the SPH sums like fluid particles: their density obeys the continuity equation (Eq. 9, v_j = 0 for them)
 * and their pressure the Tait EOS (Eq. 7); they never move. When fluid approaches, their density and
 * pressure rise and push it back. Their density is kept >= rho0 (no suction from walls). */
#ifndef SPH_BOUNDARY_DYNAMIC_H
#define SPH_BOUNDARY_DYNAMIC_H

static inline double dynamic_boundary_clamp(double rho, double rho0)
{
    return rho < rho0 ? rho0 : rho;
}

#endif
