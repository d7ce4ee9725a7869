/* boundary_repulsive.h: Monaghan (1994) Lennard-Jones boundary force (per unit mass of the fluid particle)
 * f = D [ (r0/r)^p1 - (r0/r)^p2 ] r_ij / r^2   for r < r0, else 0;   p1 = 12, p2 = 4,
 * r0 = boundary particle spacing [m] (dx/2), D ~ g H_max [m^2/s^2].
 * One layer of wall particles at spacing r0 along each wall polyline. They carry no SPH mass (they do not
 * enter Eqs. 9-10) and never move; their density does not evolve. Hooks: schemes.h. */
#if defined(SCHEME_HEADERS) && !defined(SPH_BOUNDARY_REPULSIVE_H)
#define SPH_BOUNDARY_REPULSIVE_H

/* the factor k such that f = k r_ij [1/s^2]; r2 = r^2 > 0, r02 = r0^2 */
static inline double repulsive_factor(double D, double r2, double r02)
{
    const double s = r02 / r2;   /* (r0/r)^2 */
    const double s2 = s * s;     /* (r0/r)^4 = (r0/r)^p2 */
    const double s6 = s2 * s2 * s2; /* (r0/r)^12 = (r0/r)^p1 */
    return r2 < r02 ? D * (s6 - s2) / r2 : 0.0;
}

/* the pair hook: the same with ir2 = 1/r^2 given (no division) */
static inline double repulsive_force(const PairCtx *k, double ir2, double r2)
{
    const double s = k->r02 * ir2, s2 = s * s, s6 = s2 * s2 * s2;
    const double v = k->D * (s6 - s2) * ir2;
    return r2 < k->r02 ? v : 0.0;
}

/* the potential of that force per unit mass, U(r) = int_r^r0 |f| dr
 * = D [ ((r0/r)^12 - 1) / 12 - ((r0/r)^4 - 1) / 4 ] for r < r0, else 0 (U >= 0, U(r0) = 0) [m^2/s^2] */
static inline double repulsive_potential(double D, double r2, double r02)
{
    const double s = r02 / r2, s2 = s * s, s6 = s2 * s2 * s2;
    return r2 < r02 ? D * ((s6 - 1.0) / 12.0 - (s2 - 1.0) / 4.0) : 0.0;
}

/* one layer on the polyline, spacing r0 = dx/2 */
static inline void repulsive_layout(double h, double dx, WallLayout *L)
{
    (void)h;
    L->ds = 0.5 * dx, L->ldx = 0.0, L->off0 = 0.0, L->layers = 1;
}

static inline void repulsive_particle(const Sim *s, double *msph, double *rep)
{
    (void)s;
    *msph = 0.0, *rep = 1.0;
}

static inline int repulsive_evolves(void) { return 0; }

static inline double repulsive_rho(double rho, double rho0)
{
    (void)rho0;
    return rho;
}

static inline void repulsive_init(Sim *s) { (void)s; }

/* Lennard-Jones energy stored between the fluid and the wall particles, sum m U(r_ib) [J/m], over the cell
 * list of the last rebuild (wall particles do not move; each fluid particle's cell is recomputed from its
 * position); 0 before the first build */
static inline double repulsive_energy(const Sim *s)
{
    const Particles *P = &s->P;
    const CellList *cl = &s->cl;
    const double r02 = s->r0 * s->r0;
    double e = 0.0;
    if (!cl->start) return 0.0;
    for (int i = 0; i < P->n; i++) {
        if (P->kind[i] != KIND_FLUID) continue;
        const int c = cells_index(cl, P->x[i], P->y[i]);
        if (c < 0) continue;
        for (int dy = -1; dy <= 1; dy++) {
            const int row = c + dy * cl->nx;
            for (int k = cl->start[row - 1]; k < cl->start[row + 2]; k++) {
                if (P->kind[k] != KIND_BOUNDARY || P->rep[k] == 0.0) continue;
                const double rx = P->x[i] - P->x[k], ry = P->y[i] - P->y[k], r2 = rx * rx + ry * ry;
                if (r2 > 0.0) e += s->mass * repulsive_potential(s->D, r2, r02);
            }
        }
    }
    return e;
}

static inline int repulsive_params(const Sim *s, SchemeParam out[SCHEME_MAX_PARAMS])
{
    out[0].name = "repulsive_D", out[0].value = s->D;
    out[1].name = "repulsive_r0", out[1].value = s->r0;
    return 2;
}

#endif
