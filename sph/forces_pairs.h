/* forces_pairs.h: the symmetric pair loop (each pair once), instantiated per scheme combination by
 * forces_instance.h with FL_SYM (driver name), FL_SYM_I (per-particle name) and the hooks FL_KERN, FL_VISC,
 * FL_BOUND, FL_DENS (schemes.h); the physics is in the hooks, the loop does the neighbours and the sums.
 * For particle i in cell (cx, cy) it visits the half stencil: the rest of its own cell and the cell to
 * the right (one contiguous range, j > i), then the three cells of the row above (one contiguous range).
 * The pair terms go to i and, with the opposite sign where antisymmetric, to j. Each thread accumulates
 * into its own arrays (no races, no atomics), summed at the end: for 2 cores that costs far less than the
 * factor 2 of computing every pair twice in a gather loop.
 * Each range is run up to a multiple of 8 (the vector length) so no scalar remainder loop runs: the extra
 * lanes read the next entries of the sorted arrays (or the finite padding after the last particle,
 * particles_pad) with x replaced by 1e30: r >> 2h, so F, mu and the wall force are 0 and every term is
 * exactly 0 (a select on a loaded value, which keeps the loop vectorisable under -ftrapping-math). */
static void FL_SYM_I(const PairCtx *restrict k, int i, double *restrict TAX, double *restrict TAY,
                     double *restrict TDR, double *restrict TMU)
{
    const PairCtx kc = *k; /* the hooks' constants, loop-invariant */
    const double h = kc.h, eta2 = kc.eta2, r02 = kc.r02, invh = kc.invh;
    const double *restrict X = kc.X, *restrict Y = kc.Y, *restrict VX = kc.VX, *restrict VY = kc.VY;
    const double *restrict RHO = kc.RHO, *restrict PR2 = kc.PR2, *restrict C = kc.C;
    const double *restrict MS = kc.MS, *restrict REP = kc.REP, *restrict IRHO = kc.IRHO, *restrict CD = kc.CELLD;
    const CellList *cl = kc.cl;
    const int nx = cl->nx;
    const double xi = X[i], yi = Y[i], vxi = VX[i], vyi = VY[i], rhoi = RHO[i], pr2i = PR2[i], ci = C[i];
    const double mi = MS[i], repi = REP[i];
    const double Vi = mi * IRHO[i];
    const int c = kc.cell[i]; /* the cell of the last build, so every pair is met exactly once */
    double axi = 0.0, ayi = 0.0, dri = 0.0, mui = 0.0;
    for (int part = 0; part < 2; part++) {
        const int jb = part == 0 ? i + 1 : cl->start[c + nx - 1];
        const int je = part == 0 ? cl->start[c + 2] : cl->start[c + nx + 2];
        const double clast = part == 0 ? c + 1 : c + nx + 1; /* last cell of the range */
#pragma omp simd simdlen(8) reduction(+ : axi, ayi, dri) reduction(max : mui)
        for (int j = jb; j < jb + ((je - jb + 7) & ~7); j++) { /* padded to 8 lanes */
            /* lanes past the range are sent far away: r > 2h, so all their terms are exactly 0 */
            const double xl = X[j];
            const double dc = CD[j] - clast;                 /* > 0 past the range (cells are sorted) */
            const double xj = xl + (dc > 0.0 ? dc : 0.0) * 1e30; /* exactly xl in the range */
            const double dx = xi - xj, dy = yi - Y[j];
            const double r2 = dx * dx + dy * dy;
            const double r2s = r2 > 0.0 ? r2 : r02;          /* guard coincident particles (terms are 0) */
            const double rinv = inv_sqrt(r2s);               /* 1/r; gives 1/q and 1/r^2 too */
            const double q = r2 * rinv * invh;
            const double F = FL_KERN(F3)(q, h, h * rinv);   /* grad_i W_ij = F r_ij = -grad_j W_ji */
            const double dvx = vxi - VX[j], dvy = vyi - VY[j];
            const double vr = dvx * dx + dvy * dy;           /* v_ij . r_ij = v_ji . r_ji */
            const double ieta = 1.0 / (r2 + eta2);
            const double mu = FL_VISC(mu)(&kc, vr, r2, ieta);                  /* Eq. 14 */
            const double irs = 1.0 / (rhoi + RHO[j]);        /* 1 / (2 rho_ij) */
            const double Pi = FL_VISC(Pi)(&kc, mu, ci, C[j], irs);             /* Eq. 13 */
            const double mj = MS[j];
            const double pij = momentum_pair(pr2i, PR2[j], Pi, F);            /* Eq. 10, symmetric in i, j */
            const double kr = FL_BOUND(force)(&kc, rinv * rinv, r2);          /* wall force, e.g. Monaghan (1994) */
            const double fi = -mj * pij + REP[j] * kr;       /* a_i += fi r_ij */
            const double fj = mi * pij - repi * kr;          /* a_j += fj r_ij */
            double lvx = 0.0, lvy = 0.0;
            FL_VISC(vel)(&kc, F, r2, ieta, irs, dvx, dvy, &lvx, &lvy);        /* e.g. Lo & Shao (2002) */
            axi += fi * dx + mj * lvx;
            ayi += fi * dy + mj * lvy;
            TAX[j] += fj * dx - mi * lvx;
            TAY[j] += fj * dy - mi * lvy;
            double di, dj;
            FL_DENS(pair)(&kc, F, vr, mi, mj, rhoi, RHO[j], IRHO[j], Vi, dy, r2, ieta, &di, &dj); /* Eq. 9 [+ delta] */
            dri += di;
            TDR[j] += dj;
            const double am = mu < 0.0 ? -mu : mu;
            mui = am > mui ? am : mui;
            TMU[j] = am > TMU[j] ? am : TMU[j];
        }
    }
    TAX[i] += axi, TAY[i] += ayi, TDR[i] += dri;
    TMU[i] = mui > TMU[i] ? mui : TMU[i];
}

static void FL_SYM(Sim *s, const PairCtx *k)
{
    Particles *P = &s->P;
    const int n = P->n, cap = P->cap;
    const int evolves = FL_BOUND(evolves)(); /* wall particles need d rho/dt */
    double *restrict AX = P->ax, *restrict AY = P->ay, *restrict DR = P->drho, *restrict MU = P->mumax;
    const int8_t *restrict K = P->kind;
    double *buf = s->tbuf;
    const double gx = s->sc.g[0], gy = s->sc.g[1];
#pragma omp parallel
    {
        const int t = omp_get_thread_num(), nt = omp_get_num_threads();
        eos_range(s, (int)((long)n * t / nt), (int)((long)n * (t + 1) / nt)); /* Eqs. 7-8 */
        double *TAX = buf + (size_t)(4 * t) * (size_t)cap, *TAY = TAX + cap, *TDR = TAY + cap, *TMU = TDR + cap;
        memset(TAX, 0, sizeof(double) * (size_t)n);
        memset(TAY, 0, sizeof(double) * (size_t)n);
        memset(TDR, 0, sizeof(double) * (size_t)n);
        memset(TMU, 0, sizeof(double) * (size_t)n);
#pragma omp barrier
#pragma omp for schedule(static)
        for (int i = 0; i < n; i++) FL_SYM_I(k, i, TAX, TAY, TDR, TMU);
#pragma omp for schedule(static)
        for (int i = 0; i < n; i++) {
            double ax = 0.0, ay = 0.0, dr = 0.0, mu = 0.0;
            for (int u = 0; u < nt; u++) {
                const double *b = buf + (size_t)(4 * u) * (size_t)cap;
                ax += b[i], ay += b[cap + i], dr += b[2 * cap + i];
                mu = b[3 * cap + i] > mu ? b[3 * cap + i] : mu;
            }
            const int ki = K[i];
            const int need = ki == KIND_FLUID || (evolves && ki == KIND_BOUNDARY);
            const int fl = ki == KIND_FLUID;
            AX[i] = need ? ax + (fl ? gx : 0.0) : 0.0;   /* + body force S (Eq. 10) */
            AY[i] = need ? ay + (fl ? gy : 0.0) : 0.0;
            DR[i] = need ? dr : 0.0, MU[i] = need ? mu : 0.0;
        }
    }
}
