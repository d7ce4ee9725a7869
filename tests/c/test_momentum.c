/* test_momentum.c: in a closed, force-free system (no gravity, no walls, random velocities) the pair forces
 * are antisymmetric, so total momentum is conserved to round-off over many steps, for every integrator,
 * kernel, viscosity and density scheme. Also total mass (constant particle masses) and the particle count. */
#include <omp.h>

#include "testutil.h"

static void run(IntegratorKind integ, KernelKind kern, ViscKind visc, DensityKind dens)
{
    Scene sc;
    Sim s;
    t_scene(&sc, 0.5, 0.02, 0.0, 20.0);
    sc.integrator = integ, sc.kernel = kern, sc.visc = visc, sc.density = dens;
    sc.nu = 1e-3;
    CHECK(t_sim(&s, &sc) == 0, "setup");
    Particles *P = &s.P;
    for (int i = 0; i < P->n; i++) {
        P->vx[i] = 0.5 * (t_rand() - 0.5), P->vy[i] = 0.5 * (t_rand() - 0.5);
        P->rho[i] = 1000.0 * (1.0 + 0.002 * (t_rand() - 0.5));
        P->x[i] += 0.002 * (t_rand() - 0.5), P->y[i] += 0.002 * (t_rand() - 0.5);
    }
    double px0 = 0, py0 = 0, pabs = 0;
    for (int i = 0; i < P->n; i++) px0 += s.mass * P->vx[i], py0 += s.mass * P->vy[i], pabs += s.mass * hypot(P->vx[i], P->vy[i]);
    int n0 = P->n, bad = 0;
    for (int k = 0; k < 300 && !bad; k++) bad = sim_step(&s);
    CHECK(!bad, "non-finite particle");
    double px = 0, py = 0;
    for (int i = 0; i < P->n; i++) px += s.mass * P->vx[i], py += s.mass * P->vy[i];
    double rel = hypot(px - px0, py - py0) / pabs;
    printf("%s/%s/%s/%s: %d particles, 300 steps, t = %.4f s: |dP| / sum m|v| = %.2e\n",
           scheme_name(INTEGRATOR_NAMES, integ), scheme_name(KERNEL_NAMES, kern), scheme_name(VISC_NAMES, visc),
           scheme_name(DENSITY_NAMES, dens), P->n, s.t, rel);
    CHECK(P->n == n0 && s.n_lost == 0, "particles %d -> %d", n0, P->n);
    CHECK(rel < 1e-12, "momentum drift %g", rel);
    sim_free(&s);
}

/* a non-finite state is detected at once and the particle is named */
static void nonfinite(void)
{
    Scene sc;
    Sim s;
    t_scene(&sc, 0.5, 0.05, 9.81, 0.0);
    CHECK(t_sim(&s, &sc) == 0, "setup");
    CHECK(sim_step(&s) == 0, "a first normal step");
    s.P.vx[7] = NAN;
    int r = sim_step(&s);
    /* the NaN spreads to the neighbours within the step: any of them may be the first one reported */
    CHECK(r > 0 && !(isfinite(s.P.vx[r - 1]) && isfinite(s.P.rho[r - 1])), "non-finite velocity not reported (%d)", r);
    sim_free(&s);
}

/* a jittered, moving block of fluid (spacing dx, positions moved by up to jitter / 2) beside a wall polyline,
 * its cells built */
static void jittered(Sim *s, Scene *sc, double dx, double jitter, BoundaryKind b, KernelKind kern, ViscKind visc,
                     DensityKind dens)
{
    t_scene(sc, 0.5, dx, 9.81, 0.0);
    sc->boundary = b, sc->kernel = kern, sc->visc = visc, sc->density = dens, sc->nu = 1e-3;
    sc->nwalls = 1;
    sc->walls = calloc(1, sizeof(Wall));
    sc->walls[0].nv = 4;
    sc->walls[0].pts = malloc(8 * sizeof(double));
    double w[8] = {0, 1, 0, 0, 0.5, 0, 0.5, 1};
    memcpy(sc->walls[0].pts, w, sizeof w);
    CHECK(t_sim(s, sc) == 0, "setup");
    Particles *P = &s->P;
    for (int i = 0; i < P->n; i++)
        if (P->kind[i] == KIND_FLUID) {
            P->vx[i] = t_rand() - 0.5, P->vy[i] = t_rand() - 0.5;
            P->x[i] += jitter * (t_rand() - 0.5), P->y[i] += jitter * (t_rand() - 0.5);
            P->rho[i] *= 1.0 + 0.01 * (t_rand() - 0.5);
        }
    cells_rebuild(s);
}

/* the weir's scheme, jittered by 0.3 dx */
static void jittered_weir(Sim *s, Scene *sc, double dx)
{
    jittered(s, sc, dx, 0.3 * dx, BOUNDARY_DYNAMIC, KERNEL_WENDLAND_C2, VISC_LAMINAR, DENSITY_DELTA);
}

/* the symmetric pair loop (each pair once, chunked) and the gather loop (each pair from
 * both sides) give the same derivatives to round-off, with walls of both kinds in range */
static void sym_vs_gather(BoundaryKind b, KernelKind kern, ViscKind visc, DensityKind dens)
{
    Scene sc;
    Sim s;
    jittered(&s, &sc, 0.02, 0.01, b, kern, visc, dens);
    double ea, ed, em;
    t_sym_vs_gather(&s, &ea, &ed, &em);
    printf("symmetric vs gather (%s, %s, %s, %s): max |da| / max|a| = %.1e, max |d drho| / max|drho| = %.1e, mu %.1e\n",
           scheme_name(BOUNDARY_NAMES, b), scheme_name(KERNEL_NAMES, kern), scheme_name(VISC_NAMES, visc),
           scheme_name(DENSITY_NAMES, dens), ea, ed, em);
    CHECK(ea < 1e-12 && ed < 1e-12 && em < 1e-12, "symmetric and gather loops differ");
    sim_free(&s);
}

/* every pair the symmetric loop visits (i, j of i's half stencil, forces_pairs.h) has j in i's chunk or the
 * next, the chunks cover the particles in order; brute force over every pair of the stencil. The check
 * finds chunks that break the rule: equal chunks of a few particles do. */
static int chunk_of(const int *B, int nch, int j)
{
    int c = 0;
    while (c < nch && B[c + 1] <= j) c++;
    return c;
}

static long stencil_breaks(const Sim *s, const int *B, int nch)
{
    const CellList *cl = &s->cl;
    const int nx = cl->nx;
    long bad = 0;
    for (int i = 0; i < s->P.n; i++) {
        const int c = s->P.cell[i], ci = chunk_of(B, nch, i);
        const int ranges[2][2] = {{i + 1, cl->start[c + 2]}, {cl->start[c + nx - 1], cl->start[c + nx + 2]}};
        for (int r = 0; r < 2; r++)
            for (int j = ranges[r][0]; j < ranges[r][1]; j++) {
                const int cj = chunk_of(B, nch, j);
                bad += !(j > i && (cj == ci || cj == ci + 1));
            }
    }
    return bad;
}

static void chunks_hold_the_stencil(void)
{
    Scene sc;
    Sim s;
    jittered_weir(&s, &sc, 0.01);
    forces_chunks(&s);
    const int n = s.P.n, nch = s.nchunk;
    int ordered = s.chunk[0] == 0 && s.chunk[nch] == n;
    for (int c = 0; c < nch; c++) ordered &= s.chunk[c + 1] > s.chunk[c];
    const long bad = stencil_breaks(&s, s.chunk, nch);
    int *eq = malloc(sizeof(int) * (size_t)(n / 8 + 2)), neq = 0; /* chunks of 8: too short for a row */
    for (eq[0] = 0; eq[neq] < n; neq++) eq[neq + 1] = eq[neq] + 8 < n ? eq[neq] + 8 : n;
    const long bad_eq = stencil_breaks(&s, eq, neq);
    printf("pair-loop chunks: %d particles in %d chunks (%d cells per row), stencil pairs outside the next chunk: "
           "%ld; with chunks of 8: %ld\n", n, nch, s.cl.nx, bad, bad_eq);
    CHECK(ordered && nch >= 4, "the chunks do not cover the particles in order (%d chunks)", nch);
    CHECK(bad == 0, "%ld stencil pairs reach past the next chunk", bad);
    CHECK(bad_eq > 0, "the check does not catch chunks too short");
    free(eq);
    sim_free(&s);
}

/* the symmetric loop gives the same derivatives, bit for bit, on 1 to 4 threads, and so does a run of steps */
static void threads_bit_identical(void)
{
    Scene sc[2];
    Sim s[2];
    const int saved = omp_get_max_threads();
    for (int v = 0; v < 2; v++) {
        t_seed = 777ULL;
        jittered_weir(&s[v], &sc[v], 0.01);
    }
    const int n = s[0].P.n;
    double *ref = malloc(sizeof(double) * 4 * (size_t)n);
    int same = 1;
    for (int nt = 1; nt <= 4; nt++) {
        omp_set_num_threads(nt);
        forces_compute_mode(&s[0], 1);
        const Particles *P = &s[0].P;
        if (nt == 1) {
            memcpy(ref, P->ax, sizeof(double) * (size_t)n), memcpy(ref + n, P->ay, sizeof(double) * (size_t)n);
            memcpy(ref + 2 * n, P->drho, sizeof(double) * (size_t)n), memcpy(ref + 3 * n, P->mumax, sizeof(double) * (size_t)n);
        } else {
            same &= !memcmp(ref, P->ax, sizeof(double) * (size_t)n) && !memcmp(ref + n, P->ay, sizeof(double) * (size_t)n)
                    && !memcmp(ref + 2 * n, P->drho, sizeof(double) * (size_t)n)
                    && !memcmp(ref + 3 * n, P->mumax, sizeof(double) * (size_t)n);
        }
    }
    CHECK(same, "the symmetric loop's derivatives differ between 1 and 2-4 threads");
    int bad = 0;
    for (int v = 0; v < 2; v++) {
        omp_set_num_threads(v ? 3 : 1);
        for (int k = 0; k < 100 && !bad; k++) bad = sim_step(&s[v]);
    }
    CHECK(!bad, "non-finite particle");
    const Particles *A = &s[0].P, *Bp = &s[1].P;
    const int run_same = A->n == Bp->n && !memcmp(A->x, Bp->x, sizeof(double) * (size_t)A->n)
                         && !memcmp(A->y, Bp->y, sizeof(double) * (size_t)A->n)
                         && !memcmp(A->rho, Bp->rho, sizeof(double) * (size_t)A->n) && s[0].t == s[1].t;
    printf("threads: derivatives on 1-4 threads %s; 100 steps on 1 and 3 threads (t = %.4f s): positions and "
           "densities %s\n", same ? "identical" : "DIFFER", s[0].t, run_same ? "identical" : "DIFFER");
    CHECK(run_same, "100 steps on 1 and 3 threads end in different states");
    omp_set_num_threads(saved);
    free(ref);
    sim_free(&s[0]), sim_free(&s[1]);
}

int main(void)
{
    chunks_hold_the_stencil();
    threads_bit_identical();
    sym_vs_gather(BOUNDARY_REPULSIVE, KERNEL_CUBIC_SPLINE, VISC_ARTIFICIAL, DENSITY_CONTINUITY);
    sym_vs_gather(BOUNDARY_DYNAMIC, KERNEL_WENDLAND_C2, VISC_LAMINAR, DENSITY_DELTA);
    sym_vs_gather(BOUNDARY_REPULSIVE, KERNEL_CUBIC_SPLINE, VISC_ARTIFICIAL, DENSITY_DELTA);
    sym_vs_gather(BOUNDARY_DYNAMIC, KERNEL_CUBIC_SPLINE, VISC_ARTIFICIAL, DENSITY_CONTINUITY);
    sym_vs_gather(BOUNDARY_DYNAMIC, KERNEL_CUBIC_SPLINE, VISC_ARTIFICIAL, DENSITY_DELTA);
    nonfinite();
    run(INTEGRATOR_RK2, KERNEL_CUBIC_SPLINE, VISC_ARTIFICIAL, DENSITY_CONTINUITY);
    run(INTEGRATOR_SYMPLECTIC, KERNEL_CUBIC_SPLINE, VISC_ARTIFICIAL, DENSITY_CONTINUITY);
    run(INTEGRATOR_RK2, KERNEL_WENDLAND_C2, VISC_LAMINAR, DENSITY_DELTA);
    run(INTEGRATOR_SYMPLECTIC, KERNEL_WENDLAND_C2, VISC_LAMINAR, DENSITY_DELTA);
    return t_report();
}
