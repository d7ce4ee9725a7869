/* forces_loop.h: the gather pair loop, instantiated once per (kernel, laminar, delta) by forces.c with
 *   FL_NAME     function name
 *   FL_F(q, h)  the kernel's F = (dW/dr)/r (kernel_*.h)
 *   FL_LAMINAR  1: add the laminar viscous term (visc_laminar.h)
 *   FL_DELTA    1: add the delta-SPH diffusion term (density_delta.h)
 * For each particle i (fluid; and dynamic walls, which only need d rho/dt) it visits the 3 rows of 3
 * neighbour cells, each one contiguous range of the cell-sorted arrays, with a branch-free body
 * (F = 0 beyond the support) that the compiler vectorises (omp simd). No writes to j: no races, and the
 * pair terms are exactly antisymmetric, so momentum is conserved to round-off. */
/* the sums for one particle i; a plain function (not inside the OpenMP region) so that the file's
 * `#pragma GCC optimize` applies to it and the inner loop vectorises */
static void FL_NAME_I(const PairCtx *restrict k, int i, double out[4])
{
    const double h = k->h, h2x4 = k->h2x4, eta2 = k->eta2, alpha = k->alpha, beta = k->beta;
    const double nu4 = k->nu4, dcoef = k->dcoef, gc2 = k->gc2, D = k->D, r02 = k->r02, invh = k->invh;
    const double *restrict X = k->X, *restrict Y = k->Y, *restrict VX = k->VX, *restrict VY = k->VY;
    const double *restrict RHO = k->RHO, *restrict PR2 = k->PR2, *restrict C = k->C;
    const double *restrict MS = k->MS, *restrict REP = k->REP, *restrict IRHO = k->IRHO, *restrict CD = k->CELLD;
    const CellList *cl = k->cl;
    const int nx = cl->nx;
    (void)nu4, (void)dcoef, (void)gc2, (void)IRHO;
    const double xi = X[i], yi = Y[i], vxi = VX[i], vyi = VY[i], rhoi = RHO[i], pr2i = PR2[i], ci = C[i];
    const int c = k->cell[i]; /* the cell of the last build */
    double axi = 0.0, ayi = 0.0, dri = 0.0, mui = 0.0;
    for (int row = c - nx; row <= c + nx; row += nx) {
        const int jb = cl->start[row - 1], je = cl->start[row + 2];
        const double clast = row + 1; /* last cell of the range */
#pragma omp simd simdlen(8) reduction(+ : axi, ayi, dri) reduction(max : mui)
        for (int j = jb; j < jb + ((je - jb + 7) & ~7); j++) { /* padded to 8 lanes */
            /* lanes past the range are sent far away: r > 2h, so all their terms are exactly 0 */
            const double xl = X[j];
            const double dc = CD[j] - clast;                 /* > 0 past the range (cells are sorted) */
            const double xj = xl + (dc > 0.0 ? dc : 0.0) * 1e30; /* exactly xl in the range */
            const double dx = xi - xj, dy = yi - Y[j];
            const double r2 = dx * dx + dy * dy;
            const double r2s = r2 > 0.0 ? r2 : r02;          /* guard the self pair (its terms are 0) */
            const double rinv = inv_sqrt(r2s);               /* 1/r; gives 1/q and 1/r^2 too */
            const double q = r2 * rinv * invh;
            const double F = FL_F(q, h, h * rinv);           /* grad_i W_ij = F r_ij; 0 for q >= 2 */
            const double dvx = vxi - VX[j], dvy = vyi - VY[j];
            const double vr = dvx * dx + dvy * dy;           /* v_ij . r_ij */
            const double ieta = 1.0 / (r2 + eta2);
            const double mur = h * vr * ieta;
            const double mu = (r2 < h2x4) & (vr < 0.0) ? mur : 0.0;                  /* Eq. 14 */
            const double irs = 1.0 / (rhoi + RHO[j]);        /* 1 / (2 rho_ij) */
            const double Pi = (-alpha * 0.5 * (ci + C[j]) * mu + beta * mu * mu) * 2.0 * irs; /* Eq. 13 */
            const double mj = MS[j];
            double fp = -mj * (pr2i + PR2[j] + Pi) * F;      /* Eq. 10 */
            double fv = 0.0;
#if FL_LAMINAR
            fv = mj * visc_laminar_coef_inv(nu4, F, r2, ieta, irs); /* Lo & Shao (2002) */
#endif
            fp += REP[j] * repulsive_factor_inv(D, rinv * rinv, r2, r02); /* Monaghan (1994) */
            axi += fp * dx + fv * dvx;
            ayi += fp * dy + fv * dvy;
            double d = continuity_term(mj, F, vr);           /* Eq. 9 */
#if FL_DELTA
            d += delta_term_v(dcoef, rhoi, RHO[j], gc2, dy, F, r2, ieta, mj * IRHO[j]); /* Molteni & Colagrossi (2009) */
#endif
            dri += d;
            const double am = mu < 0.0 ? -mu : mu;
            mui = am > mui ? am : mui;
        }
    }
    out[0] = axi, out[1] = ayi, out[2] = dri, out[3] = mui;
}

static void FL_NAME(Sim *s, const PairCtx *kp)
{
    Particles *P = &s->P;
    const int n = P->n;
    const PairCtx k = *kp;
    const int dyn = s->sc.boundary == BOUNDARY_DYNAMIC;
    const int8_t *restrict K = P->kind;
    double *restrict AX = P->ax, *restrict AY = P->ay, *restrict DR = P->drho, *restrict MU = P->mumax;
#pragma omp parallel for schedule(static)
    for (int i = 0; i < n; i++) {
        const int ki = K[i];
        if (!(ki == KIND_FLUID || (dyn && ki == KIND_BOUNDARY))) {
            AX[i] = AY[i] = DR[i] = MU[i] = 0.0;
            continue;
        }
        double o[4];
        FL_NAME_I(&k, i, o);
        AX[i] = o[0], AY[i] = o[1], DR[i] = o[2], MU[i] = o[3];
    }
}
