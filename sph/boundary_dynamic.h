/* boundary_dynamic.h: dynamic boundary particles (Crespo, Gomez-Gesteira & Dalrymple 2007).
 * Fixed particles in ceil(2h/dx) layers (spacing dx, at dx/2, 3dx/2, ... to the right of each wall polyline,
 * so that wall and fluid form one lattice with the wall line half-way) that enter the SPH sums like fluid
 * particles: their density obeys the continuity equation (Eq. 9, v_j = 0 for them) and their pressure the
 * Tait EOS (Eq. 7); they never move. When fluid approaches, their density and pressure rise and push it
 * back. Their density is kept >= rho0 (no suction from walls). Hooks: schemes.h. */
#if defined(SCHEME_HEADERS) && !defined(SPH_BOUNDARY_DYNAMIC_H)
#define SPH_BOUNDARY_DYNAMIC_H

/* no pair force of their own: they act through Eqs. 9-10 */
static inline double dynamic_force(const PairCtx *k, double ir2, double r2)
{
    (void)k, (void)ir2, (void)r2;
    return 0.0;
}

/* layers at dx/2, 3dx/2, ... to the right, covering the kernel support 2h */
static inline void dynamic_layout(double h, double dx, WallLayout *L)
{
    L->ds = dx, L->ldx = dx, L->off0 = 0.5 * dx, L->layers = (int)ceil(2.0 * h / dx);
}

static inline void dynamic_particle(const Sim *s, double *msph, double *rep)
{
    *msph = s->mass, *rep = 0.0;
}

static inline int dynamic_evolves(void) { return 1; }

static inline double dynamic_rho(double rho, double rho0)
{
    return rho < rho0 ? rho0 : rho;
}

/* The walls start at the hydrostatic density of the water beside them, so still water stays at rest: each
 * wall particle takes the nearest fluid particle within 2h, whose density gives its pressure and so the level
 * of its free surface, fs = y_f + p_f / (rho0 g); the wall particle gets the density of depth fs - y. Dry wall
 * parts (no fluid within 2h, e.g. below a nappe) keep rho0 and do not push the jet away. */
static inline void dynamic_init(Sim *s)
{
    cells_rebuild(s);
    Particles *P = &s->P;
    const CellList *cl = &s->cl;
    const double R2 = 4.0 * s->h * s->h;
    for (int i = 0; i < P->n; i++) {
        if (P->kind[i] != KIND_BOUNDARY) continue;
        const int c = P->cell[i];
        double best = R2;
        int jf = -1;
        for (int row = c - cl->nx; row <= c + cl->nx; row += cl->nx)
            for (int j = cl->start[row - 1]; j < cl->start[row + 2]; j++) {
                if (P->kind[j] != KIND_FLUID) continue;
                const double dx = P->x[i] - P->x[j], dy = P->y[i] - P->y[j], r2 = dx * dx + dy * dy;
                if (r2 < best) best = r2, jf = j;
            }
        if (jf < 0 || s->gnorm <= 0) continue;
        const double pf = eos_pressure(P->rho[jf], s->sc.rho0, s->B, s->sc.gamma); /* Eq. 7 */
        const double fs = P->y[jf] + pf / (s->sc.rho0 * s->gnorm);
        P->rho[i] = hydrostatic_density(s, fs - P->y[i]);
    }
}

/* their internal energy is counted with the fluid's (health.c); nothing else */
static inline double dynamic_energy(const Sim *s)
{
    (void)s;
    return 0.0;
}

static inline int dynamic_params(const Sim *s, SchemeParam out[SCHEME_MAX_PARAMS])
{
    (void)s, (void)out;
    return 0;
}

#endif
