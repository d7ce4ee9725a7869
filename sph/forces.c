/* forces.c: equation of state and the SPH right-hand sides (Eqs. 7-10, 13-14 and the chosen schemes). */
#include <omp.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <math.h>

#include "sph.h"

/* p, p/rho^2, 1/rho and c of the particles [i0, i1) (eos.h, Eqs. 7-8) */
static void eos_range(Sim *s, int i0, int i1)
{
    Particles *P = &s->P;
    const double rho0 = s->sc.rho0, B = s->B, c0 = s->c0, gam = s->sc.gamma;
    const int seven = gam == 7.0;
    for (int i = i0; i < i1; i++) {
        const double r = P->rho[i];
        double p, c;
        eos_state(r, rho0, B, c0, gam, seven, &p, &c);
        P->p[i] = p;
        const double ir = 1.0 / r;
        P->irho[i] = ir;
        P->pr2[i] = p * ir * ir;
        P->c[i] = c;
    }
}

void eos_update(Sim *s)
{
    const int n = s->P.n;
#pragma omp parallel
    {
        const int t = omp_get_thread_num(), nt = omp_get_num_threads();
        eos_range(s, (int)((long)n * t / nt), (int)((long)n * (t + 1) / nt));
    }
}

/* 1/sqrt(x) for x > 0 to full double precision without libm: a bit-level first guess (max relative error
 * 3.4e-2) and four Newton steps (3.4e-2 -> 1.7e-3 -> 4.4e-6 -> 2.9e-11 -> < 1e-16). libm's sqrt sets errno,
 * which stops GCC from vectorising the pair loop under the project's flags (no -fno-math-errno); this is
 * branch-free and vectorises. Checked against 1/sqrt in tests/c/test_kernel.c. */
static inline double inv_sqrt(double x)
{
    int64_t i;
    double y;
    memcpy(&i, &x, sizeof i);
    i = INT64_C(0x5FE6EB50C7B537A9) - (i >> 1);
    memcpy(&y, &i, sizeof y);
    const double hx = 0.5 * x;
    y = y * (1.5 - hx * y * y);
    y = y * (1.5 - hx * y * y);
    y = y * (1.5 - hx * y * y);
    return y;
}

double sph_inv_sqrt(double x) { return inv_sqrt(x); }

/* the pressure part of Eq. 10 for the pair, symmetric in i, j: (p_i/rho_i^2 + p_j/rho_j^2 + Pi_ij) F, so that
 * a_i -= m_j pij r_ij and a_j += m_i pij r_ij */
static inline double momentum_pair(double pr2i, double pr2j, double Pi, double F)
{
    return (pr2i + pr2j + Pi) * F;
}

static void make_ctx(Sim *s, PairCtx *k)
{
    Particles *P = &s->P;
    const double h = s->h;
    k->h = h;
    k->invh = 1.0 / h;
    k->h2x4 = 4.0 * h * h;                          /* support radius^2 [m^2] */
    k->eta2 = 0.01 * h * h;                         /* Eq. 14 [m^2] */
    k->alpha = s->sc.alpha, k->beta = s->sc.beta;   /* Eq. 13 [-] */
    k->nu4 = 4.0 * s->sc.nu;                        /* Lo & Shao (2002) [m^2/s] */
    k->dcoef1 = 2.0 * s->sc.delta * s->c0;          /* delta-SPH 2 delta c0 [m/s], times the pair's h */
    k->dcoef = k->dcoef1 * h;                       /* 2 delta h c0 [m^2/s] */
    k->gc2 = s->sc.rho0 * s->gnorm / (s->c0 * s->c0); /* hydrostatic correction [kg/m^4] */
    k->D = s->D, k->r02 = s->r0 * s->r0;            /* Monaghan (1994) [m^2/s^2], [m^2] */
    k->X = P->x, k->Y = P->y, k->VX = P->vx, k->VY = P->vy, k->RHO = P->rho, k->PR2 = P->pr2, k->C = P->c;
    k->MS = P->msph, k->REP = P->rep, k->IRHO = P->irho, k->H = P->hs;
    k->cell = P->cell;
    k->pad = P->n; /* the first padding particle (particles_pad): beyond every support */
    k->CELLD = P->celld;
    k->cl = &s->cl;
    k->inv = 1.0 / s->cl.size;
    k->PL = s->pl, k->PLS = s->pl_off, k->PLN = s->pl_len, k->pl_n = s->pl_n;
}

/* The symmetric loop's pair list, a Verlet list over the cells (Verlet 1967; LAMMPS' neighbor lists): for each
 * particle i of the last cell build, the j of its half stencil (forces_pairs.h: the rest of its cell and the
 * next, then three cells of the row above; j > i) that lay within reach of it at the build, in the stencil's
 * order. Until the next build every particle stays within m / 2 of its build position at each force
 * evaluation (cells.c; m the skin), and a fine particle's h changes by at most g m / 2 meanwhile (g the
 * largest slope of the graded h, refine.c: 1.5 (h - h_fine) / W). So a pair within the support at any force
 * evaluation, r < h_i + h_j (2 h_ij), lay within h_i + h_j + m (1 + g) at the build: the list holds it, and
 * the loop tests the support over the list instead of over every particle of the stencil's cells (by their
 * areas, a quarter of those lie within 2h, and of a fine particle's, whose cells are the coarse h's, 1 in 16).
 * One branch-free pass after each cell build: i's list starts where its stencil's candidates would (their
 * count is known from the cells) and holds the pl_len[i] of them within reach. */
static void pairlist_build(Sim *s)
{
    const Particles *P = &s->P;
    const CellList *cl = &s->cl;
    const int nx = cl->nx, n = cl->start[nx * cl->ny]; /* the particles of the build */
    const double m = cl->size - 2.0 * s->h;             /* the skin [m] */
    const double g = s->varh && s->hmap.W > 0.0 ? 1.5 * (s->h - s->h_min) / s->hmap.W : 0.0;
    const double reach = m * (1.0 + g) * (1.0 + 1e-9) + 1e-12; /* beyond h_i + h_j [m] */
    const double *X = P->xr, *Y = P->yr, *H = P->hs;
    const int *cell = P->cell, *start = cl->start;
    const int varh = s->varh;
    const double h = s->h;
    if (s->pl_off_cap < n + 1) {
        free(s->pl_off);
        free(s->pl_len);
        s->pl_off = sph_alloc(sizeof(long) * (size_t)(n + 1), "the pair list");
        s->pl_len = sph_alloc(sizeof(int) * (size_t)(n + 1), "the pair list");
        s->pl_off_cap = n + 1;
    }
    long *S = s->pl_off;
    int *N = s->pl_len;
    size_t off = 0;
    for (int i = 0; i < n; i++) { /* the stencil's candidates of each i: the bound of its list */
        const int c = cell[i];
        S[i] = (long)off;
        off += (size_t)(start[c + 2] - (i + 1)) + (size_t)(start[c + nx + 2] - start[c + nx - 1]);
    }
    S[n] = (long)off;
    if (s->pl_cap < off) {
        free(s->pl);
        s->pl_cap = off + off / 4 + 16;
        s->pl = sph_alloc(sizeof(int) * s->pl_cap, "the pair list");
    }
    int *PL = s->pl;
#pragma omp parallel for schedule(dynamic, 256)
    for (int i = 0; i < n; i++) {
        const int c = cell[i];
        const int ranges[2][2] = {{i + 1, start[c + 2]}, {start[c + nx - 1], start[c + nx + 2]}};
        const double xi = X[i], yi = Y[i], hi = varh ? H[i] : h;
        int *restrict out = PL + S[i], k = 0;
        for (int part = 0; part < 2; part++)
            for (int j = ranges[part][0]; j < ranges[part][1]; j++) {
                const double dx = xi - X[j], dy = yi - Y[j], R = hi + (varh ? H[j] : h) + reach;
                out[k] = j;
                k += dx * dx + dy * dy < R * R;
            }
        N[i] = k;
    }
    s->pl_n = n;
    s->pl_gen = cl->gen;
}

#define FL_CHUNK 256 /* candidates compacted at a time in the symmetric loop (forces_pairs.h) */
#define FL_SIMD 4    /* its vector length in doubles (AVX2); the pair list is padded to a multiple of it */

/* one symmetric and one gather loop per kernel x viscosity x boundary x density of schemes.def: the Makefile
 * writes the combinations to build/gen/schemes_combos.h, each a block that defines FL_K, FL_V, FL_B, FL_D
 * (the prefixes), FL_KE, FL_VE, FL_BE, FL_DE (the enums) and includes FL_TEMPLATE */
#define FL_TEMPLATE "forces_instance.h"
#include "schemes_combos.h"
#undef FL_TEMPLATE

typedef struct {
    KernelKind k;
    ViscKind v;
    BoundaryKind b;
    DensityKind d;
    ForceFn sym, gather;       /* one smoothing length */
    ForceFn symvh, gathervh;   /* per-particle smoothing lengths (refine.c) */
} ForceEntry;
static const ForceEntry FORCE_FNS[] = {
#define FL_TEMPLATE "forces_table.h"
#include "schemes_combos.h"
#undef FL_TEMPLATE
};

ForceFn forces_loop_fn(KernelKind kern, ViscKind visc, BoundaryKind bnd, DensityKind dens, int symmetric,
                       int varh)
{
    for (size_t e = 0; e < sizeof FORCE_FNS / sizeof FORCE_FNS[0]; e++) {
        const ForceEntry *f = &FORCE_FNS[e];
        if (f->k == kern && f->v == visc && f->b == bnd && f->d == dens)
            return varh ? (symmetric ? f->symvh : f->gathervh) : (symmetric ? f->sym : f->gather);
    }
    return NULL;
}

/* The chunks of the symmetric loop (forces_pairs.h): chunk c holds [chunk[c], chunk[c + 1]), and every j of
 * the half stencil of an i in chunk c lies in chunk c or c + 1. The half stencil of a particle in cell q ends
 * at start[q + nx + 2], which grows with i (the particles are sorted by cell), so it is enough that chunk
 * c + 1 reaches the end of the stencil of chunk c's last particle: each chunk is about one row of cells.
 * O(number of chunks) per force evaluation. */
void forces_chunks(Sim *s)
{
    const int n = s->P.n, nx = s->cl.nx;
    const int *cell = s->P.cell, *start = s->cl.start;
    const int need = n / FL_CHUNK_MIN + 2;
    if (s->chunk_cap < need) {
        free(s->chunk);
        s->chunk = sph_alloc(sizeof(int) * (size_t)(need + 1), "the pair loop's chunks");
        s->chunk_cap = need;
    }
    int *B = s->chunk, nch = 0;
    B[0] = 0;
    while (B[nch] < n) {
        int e = B[nch] + FL_CHUNK_MIN;
        if (nch > 0) {
            const int q = cell[B[nch] - 1]; /* the last particle of the chunk before */
            const int reach = q >= 0 ? start[q + nx + 2] : n; /* not in a cell: one chunk to the end */
            e = reach > e ? reach : e;
        }
        B[++nch] = e < n ? e : n;
    }
    s->nchunk = nch;
}

/* derivatives at the current state: a (Eq. 10 + body force), d rho/dt (Eq. 9 [+ delta]), max |mu|;
 * symmetric = 1: each pair once (default), 0: gather loop (each pair from both sides; tests compare them) */
void forces_compute_mode(Sim *s, int symmetric)
{
    particles_reserve(s, s->P.n);
    particles_pad(&s->P, s->sc.rho0);
    if (symmetric && (s->pl_gen != s->cl.gen || !s->pl_off)) pairlist_build(s); /* once per cell build */
    PairCtx k;
    make_ctx(s, &k);
    const ForceFn fn = forces_loop_fn(s->sc.kernel, s->sc.visc, s->sc.boundary, s->sc.density, symmetric, s->varh);
    if (symmetric) {
        forces_chunks(s);
        fn(s, &k);                        /* EOS, pairs, sums and body force in one parallel region */
        contact_forces(s);                /* the wall geometry at short range (boundary_contact.h) */
    } else {
        eos_update(s);
        fn(s, &k);
        Particles *P = &s->P;
        const int n = P->n;
        const double gx = s->sc.g[0], gy = s->sc.g[1];
#pragma omp parallel for schedule(static)
        for (int i = 0; i < n; i++)
            if (P->kind[i] == KIND_FLUID) P->ax[i] += gx, P->ay[i] += gy; /* body force S (Eq. 10) */
        contact_forces(s);
    }
}

void forces_compute(Sim *s)
{
    forces_compute_mode(s, 1);
}
