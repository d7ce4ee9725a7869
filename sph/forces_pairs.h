/* forces_pairs.h: the symmetric pair loop (each pair once), instantiated per scheme combination by
 * forces_instance.h with FL_SYM (driver name), FL_SYM_I (per-particle name) and the hooks FL_KERN, FL_VISC,
 * FL_BOUND, FL_DENS (schemes.h); the physics is in the hooks, the loop does the neighbours and the sums.
 * For particle i it visits its pair list (forces.c, pairlist_build): the particles of its half stencil (the
 * rest of its own cell and the cell to the right, then the three cells of the row above; j > i) that lay
 * within reach of it at the last cell build.
 * The pair terms go to i and, with the opposite sign where antisymmetric, to j (j > i), straight into the
 * shared derivative arrays: the particles are cut into chunks (forces_chunks) such that every j of a chunk's
 * i lies in that chunk or the next one, so the even chunks never write where another even chunk writes, nor
 * the odd ones; the even chunks run first (any thread takes the next one: dynamic, it follows a core that
 * is slowed by another job), then the odd ones. No races, no atomics, no per-thread copies, and each j
 * receives its terms in one fixed order (its even chunk's i in increasing order, then its odd chunk's),
 * whichever thread computes them: the sums are the same, bit for bit, on any thread count
 * (tests/c/test_momentum.c). That costs far less than computing every pair twice in a gather loop.
 * A scalar, branch-free pass over the list keeps the indices of the candidates within 2h (about 10 pairs per
 * particle in 2D), in one list of up to FL_CHUNK. The list is padded to a multiple of FL_SIMD with the padding particle (particles_pad: far
 * beyond every support, so each of its terms is exactly 0), and the vectorised pass (omp simd, gathers)
 * computes the pair terms for it with no scalar remainder loop: with two lists of about 5 pairs each, the
 * remainder loops took most of the time. i's share is summed in registers and j's stored per pair; a last
 * scalar pass adds j's shares (the j of a list are distinct; the padding is skipped). The terms are those of
 * a loop over every candidate, where a pair outside the support contributes exactly 0. */
static void FL_SYM_I(const PairCtx *restrict k, int i, double *restrict TAX, double *restrict TAY,
                     double *restrict TDR, double *restrict TMU)
{
    const PairCtx kc = *k; /* the hooks' constants, loop-invariant */
    const double h = kc.h, h2x4 = kc.h2x4, eta2 = kc.eta2, r02 = kc.r02, invh = kc.invh;
    (void)h, (void)h2x4, (void)eta2, (void)invh; /* the refined loops (FL_VARH) take the pair's own */
    const double *restrict X = kc.X, *restrict Y = kc.Y, *restrict VX = kc.VX, *restrict VY = kc.VY;
    const double *restrict RHO = kc.RHO, *restrict PR2 = kc.PR2, *restrict C = kc.C;
    const double *restrict MS = kc.MS, *restrict REP = kc.REP, *restrict IRHO = kc.IRHO;
    const double xi = X[i], yi = Y[i], vxi = VX[i], vyi = VY[i], rhoi = RHO[i], pr2i = PR2[i], ci = C[i];
    const double mi = MS[i], repi = REP[i];
    const double Vi = mi * IRHO[i];
#if FL_VARH
    const double *restrict H = kc.H;
    const double hi = H[i];
#endif
    double axi = 0.0, ayi = 0.0, dri = 0.0, mui = 0.0;
    long L[FL_CHUNK]; /* the neighbours within 2h, padded; 64-bit so that the gathers' index vectors are as
                       * wide as the doubles: GCC then runs the 4 lanes in 32-byte vectors (with int indices,
                       * in pairs of 16-byte ones) */
    double JX[FL_CHUNK], JY[FL_CHUNK], JD[FL_CHUNK], JM[FL_CHUNK]; /* their shares, scattered after */
    /* the candidates: i's pair list (forces.c; none for a particle added since the cell build) */
    const int *restrict PL = kc.PL;
    long t0 = i < kc.pl_n ? kc.PLS[i] : 0;
    const long t1 = i < kc.pl_n ? t0 + kc.PLN[i] : 0;
    for (;;) {
        int m = 0;
        /* compaction, branch-free: only pairs inside the support; at most room - m candidates at a time, so
         * that a block of pairs ends full (room pairs) or with the list, wherever the list's extra candidates
         * lie: the pairs' blocks, and so the sums, do not depend on the list's reach */
        while (t0 < t1 && m < FL_CHUNK - FL_SIMD) {
            const int room = FL_CHUNK - FL_SIMD - m; /* room for the padding stays */
            const long t1b = t1 - t0 < room ? t1 : t0 + room;
            for (long t = t0; t < t1b; t++) {
                const int j = PL[t];
                const double dx = xi - X[j], dy = yi - Y[j];
                L[m] = j;
#if FL_VARH
                const double hs = hi + H[j]; /* 2 h_ij */
                m += dx * dx + dy * dy < hs * hs;
#else
                m += dx * dx + dy * dy < h2x4;
#endif
            }
            t0 = t1b;
        }
        const int mp = (m + FL_SIMD - 1) / FL_SIMD * FL_SIMD;
        for (int t = m; t < mp; t++) L[t] = kc.pad; /* its terms are exactly 0 */
#pragma omp simd simdlen(FL_SIMD) reduction(+ : axi, ayi, dri) reduction(max : mui)
        for (int t = 0; t < mp; t++) {
            const long j = L[t];
            const double dx = xi - X[j], dy = yi - Y[j];
            const double r2 = dx * dx + dy * dy;
            const double r2s = r2 > 0.0 ? r2 : r02;      /* guard coincident particles (terms are 0) */
            const double rinv = inv_sqrt(r2s);           /* 1/r; gives 1/q and 1/r^2 too */
            FL_PAIR_H(H[j]);                             /* hij, invhij, eta2ij: the pair's h, 1/h, eta^2 */
            const double q = r2 * rinv * invhij;
            const double F = FL_KERN(F3)(q, hij, hij * rinv); /* grad_i W_ij = F r_ij = -grad_j W_ji */
            const double dvx = vxi - VX[j], dvy = vyi - VY[j];
            const double vr = dvx * dx + dvy * dy;       /* v_ij . r_ij = v_ji . r_ji */
            const double ieta = 1.0 / (r2 + eta2ij);
            const double mu = FL_VISC(mu)(&kc, hij, vr, r2, ieta);               /* Eq. 14 */
            const double irs = 1.0 / (rhoi + RHO[j]);    /* 1 / (2 rho_ij) */
            const double Pi = FL_VISC(Pi)(&kc, mu, ci, C[j], irs);          /* Eq. 13 */
            const double mj = MS[j];
            const double kr = FL_BOUND(force)(&kc, rinv * rinv, r2);       /* wall force, e.g. Monaghan (1994) */
            const double pij = momentum_pair(pr2i, PR2[j], Pi, F);        /* Eq. 10, symmetric in i, j */
            const double fi = -mj * pij + REP[j] * kr;   /* a_i += fi r_ij */
            const double fj = mi * pij - repi * kr;      /* a_j += fj r_ij */
            double lvx = 0.0, lvy = 0.0;
            FL_VISC(vel)(&kc, F, r2, ieta, irs, dvx, dvy, &lvx, &lvy);     /* e.g. Lo & Shao (2002) */
            axi += fi * dx + mj * lvx;
            ayi += fi * dy + mj * lvy;
            JX[t] = fj * dx - mi * lvx;
            JY[t] = fj * dy - mi * lvy;
            double di, dj;
            FL_DENS(pair)(&kc, hij, F, vr, mi, mj, rhoi, RHO[j], IRHO[j], Vi, dy, r2, ieta, &di, &dj); /* Eq. 9 [+ delta] */
            dri += di;
            JD[t] = dj;
            const double am = mu < 0.0 ? -mu : mu;
            mui = am > mui ? am : mui;
            JM[t] = am;
        }
        for (int t = 0; t < m; t++) { /* the j shares (distinct j: no conflicts; not the padding) */
            const long j = L[t];
            TAX[j] += JX[t], TAY[j] += JY[t], TDR[j] += JD[t];
            TMU[j] = JM[t] > TMU[j] ? JM[t] : TMU[j];
        }
        if (t0 >= t1) break;
    }
    TAX[i] += axi, TAY[i] += ayi, TDR[i] += dri;
    TMU[i] = mui > TMU[i] ? mui : TMU[i];
}

static void FL_SYM(Sim *s, const PairCtx *k)
{
    Particles *P = &s->P;
    const int n = P->n;
    const int evolves = FL_BOUND(evolves)(); /* wall particles need d rho/dt */
    double *restrict AX = P->ax, *restrict AY = P->ay, *restrict DR = P->drho, *restrict MU = P->mumax;
    const int8_t *restrict K = P->kind;
    const int *restrict B = s->chunk, nch = s->nchunk;
    const double gx = s->sc.g[0], gy = s->sc.g[1];
#pragma omp parallel
    {
        const int t = omp_get_thread_num(), nt = omp_get_num_threads();
        const int i0 = (int)((long)n * t / nt), i1 = (int)((long)n * (t + 1) / nt);
        eos_range(s, i0, i1); /* Eqs. 7-8 */
        memset(AX + i0, 0, sizeof(double) * (size_t)(i1 - i0));
        memset(AY + i0, 0, sizeof(double) * (size_t)(i1 - i0));
        memset(DR + i0, 0, sizeof(double) * (size_t)(i1 - i0));
        memset(MU + i0, 0, sizeof(double) * (size_t)(i1 - i0));
#pragma omp barrier
        for (int colour = 0; colour < 2; colour++) {
#pragma omp for schedule(dynamic, 1)
            for (int c = colour; c < nch; c += 2)
                for (int i = B[c]; i < B[c + 1]; i++) FL_SYM_I(k, i, AX, AY, DR, MU);
        }
#pragma omp for schedule(static)
        for (int i = 0; i < n; i++) {
            const int ki = K[i];
            const int need = ki == KIND_FLUID || (evolves && ki == KIND_BOUNDARY);
            const int fl = ki == KIND_FLUID;
            AX[i] = need ? AX[i] + (fl ? gx : 0.0) : 0.0;   /* + body force S (Eq. 10) */
            AY[i] = need ? AY[i] + (fl ? gy : 0.0) : 0.0;
            DR[i] = need ? DR[i] : 0.0, MU[i] = need ? MU[i] : 0.0;
        }
    }
}
