/* forces_loop.h: the gather pair loop, instantiated per scheme combination by forces_instance.h with
 * FL_NAME, FL_NAME_I and the hooks FL_KERN, FL_VISC, FL_BOUND, FL_DENS (schemes.h): the same pair terms as
 * forces_pairs.h, each pair met from both sides and only i's share kept.
 * For each particle i (fluid; and wall particles whose density evolves, which only need d rho/dt) it visits
 * the 3 rows of 3 neighbour cells, each one contiguous range of the cell-sorted arrays, with a branch-free
 * body (F = 0 beyond the support) that the compiler vectorises (omp simd). No writes to j: no races. It is
 * the reference the symmetric loop is tested against (tests/c/test_momentum.c). */
static void FL_NAME_I(const PairCtx *restrict k, int i, double out[4])
{
    const PairCtx kc = *k; /* the hooks' constants, loop-invariant */
    const double h = kc.h, eta2 = kc.eta2, r02 = kc.r02, invh = kc.invh;
    (void)h, (void)eta2, (void)invh; /* the refined loops (FL_VARH) take the pair's own */
    const double *restrict X = kc.X, *restrict Y = kc.Y, *restrict VX = kc.VX, *restrict VY = kc.VY;
    const double *restrict RHO = kc.RHO, *restrict PR2 = kc.PR2, *restrict C = kc.C;
    const double *restrict MS = kc.MS, *restrict REP = kc.REP, *restrict IRHO = kc.IRHO, *restrict CD = kc.CELLD;
    const CellList *cl = kc.cl;
    const int nx = cl->nx;
    const double xi = X[i], yi = Y[i], vxi = VX[i], vyi = VY[i], rhoi = RHO[i], pr2i = PR2[i], ci = C[i];
    const double mi = MS[i];
    const double Vi = mi * IRHO[i];
#if FL_VARH
    const double *restrict H = kc.H;
    const double hi = H[i];
#endif
    const int c = kc.cell[i]; /* the cell of the last build */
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
            FL_PAIR_H(H[j]);                                 /* hij, invhij, eta2ij: the pair's h, 1/h, eta^2 */
            const double q = r2 * rinv * invhij;
            const double F = FL_KERN(F3)(q, hij, hij * rinv); /* grad_i W_ij = F r_ij; 0 for q >= 2 */
            const double dvx = vxi - VX[j], dvy = vyi - VY[j];
            const double vr = dvx * dx + dvy * dy;           /* v_ij . r_ij */
            const double ieta = 1.0 / (r2 + eta2ij);
            const double mu = FL_VISC(mu)(&kc, hij, vr, r2, ieta);                   /* Eq. 14 */
            const double irs = 1.0 / (rhoi + RHO[j]);        /* 1 / (2 rho_ij) */
            const double Pi = FL_VISC(Pi)(&kc, mu, ci, C[j], irs);              /* Eq. 13 */
            const double mj = MS[j];
            const double kr = FL_BOUND(force)(&kc, rinv * rinv, r2);           /* wall force */
            const double pij = momentum_pair(pr2i, PR2[j], Pi, F);            /* Eq. 10 */
            const double fi = -mj * pij + REP[j] * kr;
            double lvx = 0.0, lvy = 0.0;
            FL_VISC(vel)(&kc, F, r2, ieta, irs, dvx, dvy, &lvx, &lvy);
            axi += fi * dx + mj * lvx;
            ayi += fi * dy + mj * lvy;
            double di, dj;
            FL_DENS(pair)(&kc, hij, F, vr, mi, mj, rhoi, RHO[j], IRHO[j], Vi, dy, r2, ieta, &di, &dj); /* Eq. 9 [+ delta] */
            (void)dj;
            dri += di;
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
    const int evolves = FL_BOUND(evolves)();
    const int8_t *restrict K = P->kind;
    double *restrict AX = P->ax, *restrict AY = P->ay, *restrict DR = P->drho, *restrict MU = P->mumax;
#pragma omp parallel for schedule(static)
    for (int i = 0; i < n; i++) {
        const int ki = K[i];
        if (!(ki == KIND_FLUID || (evolves && ki == KIND_BOUNDARY))) {
            AX[i] = AY[i] = DR[i] = MU[i] = 0.0;
            continue;
        }
        double o[4];
        FL_NAME_I(&k, i, o);
        AX[i] = o[0], AY[i] = o[1], DR[i] = o[2], MU[i] = o[3];
    }
}
