/* test_kernel.c: every kernel of sph/schemes.def (the list is iterated, so a new kernel is tested without
 * editing this file) integrates to 1 in 2D, has F = (dW/dr)/r (finite differences) and the loops' form F3 = F,
 * is C0 and C1 at q = 1 and 2, positive inside and 0 outside its support 2h; the paper's printed Eq. 12
 * (outer branch (2-q)^3 without 1/6) does not integrate to 1. And the pair loops themselves (both, for every
 * kernel x viscosity x boundary x density of the list) against a brute-force O(N^2) sum of the equations,
 * written out here independently of the hooks, on a jittered particle cloud beside walls. */
#include "testutil.h"

/* the paper's Eq. 12 as printed */
static double paper_W(double q, double h)
{
    const double ad = 15.0 / (7.0 * T_PI * h * h);
    if (q < 1.0) return ad * (2.0 / 3.0 - q * q + 0.5 * q * q * q);
    if (q <= 2.0) return ad * (2.0 - q) * (2.0 - q) * (2.0 - q);
    return 0.0;
}

static KernelKind cur; /* the kernel under test, for the function-pointer quadratures */
static double W_cur(double q, double h) { return kernel_W(cur, q, h); }

typedef double (*Wfn)(double, double);

/* integral of W over the plane = int_0^2h W(r) 2 pi r dr, composite Simpson with n intervals per unit q
 * (split at q = 1, where piecewise kernels change branch, so Simpson is exact up to round-off for them) */
static double integral(Wfn W, double h, int n)
{
    double tot = 0.0;
    for (int piece = 0; piece < 2; piece++) {
        double a = piece, b = piece + 1, dq = (b - a) / n, s = 0.0;
        for (int k = 0; k <= n; k++) {
            double q = a + k * dq;
            if (piece == 0 && k == n) q = 1.0 - 1e-15; /* one-sided value at the break */
            if (piece == 1 && k == n) q = 2.0 - 1e-15;
            double w = k == 0 || k == n ? 1.0 : (k % 2 ? 4.0 : 2.0);
            s += w * W(q, h) * 2.0 * T_PI * q * h * h;
        }
        tot += s * dq / 3.0;
    }
    return tot;
}

/* 2D Cartesian midpoint quadrature on an m x m grid over [-2h, 2h]^2 (independent of the radial form) */
static double integral_xy(Wfn W, double h, int m)
{
    double d = 4.0 * h / m, s = 0.0;
    for (int i = 0; i < m; i++)
        for (int j = 0; j < m; j++) {
            double x = -2.0 * h + (i + 0.5) * d, y = -2.0 * h + (j + 0.5) * d;
            s += W(sqrt(x * x + y * y) / h, h);
        }
    return s * d * d;
}

static void kernel_checks(KernelKind k, const char *name)
{
    const double h = 0.013; /* [m] */
    cur = k;
    double I = integral(W_cur, h, 20000);
    double Ixy = integral_xy(W_cur, h, 4000);
    printf("%s: integral (radial Simpson) = %.12f, (2D midpoint 4000^2) = %.9f\n", name, I, Ixy);
    CHECK(fabs(I - 1.0) < 1e-6, "%s integrates to %.12f", name, I);
    CHECK(fabs(Ixy - 1.0) < 1e-6, "%s 2D quadrature %.12f", name, Ixy);
    const double scale = kernel_W(k, 0.0, h);
    /* C0 and C1 at q = 1 and q = 2: one-sided values and slopes (dW/dq = F h^2 q) */
    for (double qb = 1.0; qb <= 2.0; qb += 1.0) {
        double e = 1e-9;
        double wl = kernel_W(k, qb - e, h), wr = kernel_W(k, qb + e, h);
        double dl = kernel_F(k, qb - e, h) * h * h * (qb - e), dr = kernel_F(k, qb + e, h) * h * h * (qb + e);
        CHECK(fabs(wl - wr) < 1e-7 * scale, "%s C0 at q=%g: %g vs %g", name, qb, wl, wr);
        CHECK(fabs(dl - dr) < 1e-7 * scale, "%s C1 at q=%g: %g vs %g", name, qb, dl, dr);
    }
    /* F is (dW/dr)/r: central differences of W over the support (away from the break at q = 1, where a
     * piecewise kernel's second derivative jumps), relative error of a step 1e-6 ~ 1e-9; and the loops' form
     * F3(q, h, 1/q) is F; W > 0 inside the support */
    double fd = 0.0, f3 = 0.0, wmin = INFINITY;
    for (int t = 1; t < 2000; t++) {
        const double q = 2.0 * t / 2000.0;
        wmin = fmin(wmin, kernel_W(k, q, h));
        const double F = kernel_F(k, q, h), F3 = kernel_F3(k, q, h, 1.0 / q);
        f3 = fmax(f3, fabs(F3 - F) / fabs(kernel_F(k, 1e-3, h)));
        if (fabs(q - 1.0) < 1e-3 || q > 2.0 - 1e-3) continue;
        const double dq = 1e-6;
        const double num = (kernel_W(k, q + dq, h) - kernel_W(k, q - dq, h)) / (2 * dq * h);
        const double ana = F * q * h;
        fd = fmax(fd, fabs(num - ana) / (scale / h));
    }
    printf("%s: F vs dW/dr/r (finite differences) max error %.1e of W(0)/h, F3 vs F %.1e, min W in support %.3e\n",
           name, fd, f3, wmin);
    CHECK(fd < 1e-7, "%s: F is not (dW/dr)/r: max difference %g of W(0)/h", name, fd);
    CHECK(f3 < 1e-14, "%s: the loops' F3 differs from F by %g of |F(0)|", name, f3);
    CHECK(wmin > 0.0, "%s: W <= 0 inside the support (min %g)", name, wmin);
    CHECK(kernel_W(k, 2.0, h) == 0.0 && kernel_F(k, 2.0, h) == 0.0 && kernel_W(k, 2.5, h) == 0.0 &&
          kernel_F3(k, 2.5, h, 0.4) == 0.0 && kernel_F3(k, 1e30, h, 1e-30) == 0.0, "%s support", name);
}

/* ---- the pair loops against a brute-force sum ---- */

static long n_lj; /* pairs within the repulsive force's range r0 */

/* Eqs. 7-14 and the schemes, written out from their definitions (sph/README.md, sph/schemes.h), for one
 * particle i over every particle j: a_i (without gravity), d rho_i/dt, max |mu_ij|, and the sums of the
 * magnitudes of the terms of a_i and d rho_i/dt (the scale of their round-off) */
static void brute(const Sim *s, int i, double out[6])
{
    const Particles *P = &s->P;
    const Scene *sc = &s->sc;
    const double h = s->h, eta2 = 0.01 * h * h, rho0 = sc->rho0, B = s->B;
    const int laminar = sc->visc == VISC_LAMINAR, delta = sc->density == DENSITY_DELTA;
    double ax = 0, ay = 0, dr = 0, mumax = 0, sa = 0, sd = 0;
    for (int j = 0; j < P->n; j++) {
        if (j == i) continue;
        const double rx = P->x[i] - P->x[j], ry = P->y[i] - P->y[j], r = sqrt(rx * rx + ry * ry);
        if (r >= 2 * h) continue;
        const double F = kernel_F(sc->kernel, r / h, h); /* grad_i W_ij = F r_ij */
        const double vx = P->vx[i] - P->vx[j], vy = P->vy[i] - P->vy[j], vr = vx * rx + vy * ry;
        const double mu = vr < 0 ? h * vr / (r * r + eta2) : 0.0;           /* Eq. 14 */
        const double pi_ = pow(P->rho[i] / rho0, 7) * B - B, pj = pow(P->rho[j] / rho0, 7) * B - B; /* Eq. 7 */
        const double ci = s->c0 * pow(P->rho[i] / rho0, 3), cj = s->c0 * pow(P->rho[j] / rho0, 3);
        const double Pi = (-sc->alpha * 0.5 * (ci + cj) * mu + sc->beta * mu * mu) / (0.5 * (P->rho[i] + P->rho[j]));
        const double mj = P->msph[j];
        const double c = -mj * (pi_ / (P->rho[i] * P->rho[i]) + pj / (P->rho[j] * P->rho[j]) + Pi) * F; /* Eq. 10 */
        ax += c * rx, ay += c * ry, sa += fabs(c) * r;
        if (laminar) { /* Lo & Shao (2002) */
            const double l = mj * 4 * sc->nu * F * r * r / ((P->rho[i] + P->rho[j]) * (r * r + eta2));
            ax += l * vx, ay += l * vy, sa += fabs(l) * hypot(vx, vy);
        }
        if (P->rep[j] != 0.0 && r < s->r0) { /* Monaghan (1994) */
            const double f = s->D * (pow(s->r0 / r, 12) - pow(s->r0 / r, 4)) / (r * r);
            ax += f * rx, ay += f * ry, sa += fabs(f) * r, n_lj++;
        }
        dr += mj * F * vr, sd += fabs(mj * F * vr); /* Eq. 9 */
        if (delta) { /* Molteni & Colagrossi (2009), Fourtakas et al. (2019) */
            const double drho = P->rho[j] - P->rho[i] - rho0 * s->gnorm * ry / (s->c0 * s->c0);
            const double dd = 2 * sc->delta * h * s->c0 * drho * (-F * r * r) / (r * r + eta2) * mj / P->rho[j];
            dr += dd, sd += fabs(dd);
        }
        mumax = fmax(mumax, fabs(mu));
    }
    out[0] = ax, out[1] = ay, out[2] = dr, out[3] = mumax, out[4] = sa, out[5] = sd;
}

static void loop_vs_brute(KernelKind kern, ViscKind visc, BoundaryKind b, DensityKind dens, int symmetric)
{
    Scene sc;
    Sim s;
    t_scene(&sc, 0.3, 0.02, 9.81, 0.0);
    sc.kernel = kern, sc.visc = visc, sc.boundary = b, sc.density = dens, sc.nu = 1e-3, sc.beta = 0.2;
    sc.nwalls = 1; /* a tank around the block */
    sc.walls = calloc(1, sizeof(Wall));
    sc.walls[0].nv = 4;
    sc.walls[0].pts = malloc(8 * sizeof(double));
    double w[8] = {0, 0.6, 0, 0, 0.3, 0, 0.3, 0.6};
    memcpy(sc.walls[0].pts, w, sizeof w);
    CHECK(t_sim(&s, &sc) == 0, "setup");
    Particles *P = &s.P;
    /* a random cloud: the lattice jittered by +-0.3 dx (so some fluid particles come within r0 of the wall
     * particles, where the repulsive force acts), random velocities and densities (+-0.5 %) */
    for (int i = 0; i < P->n; i++) {
        if (P->kind[i] == KIND_FLUID) {
            P->vx[i] = t_rand() - 0.5, P->vy[i] = t_rand() - 0.5;
            P->x[i] += 0.012 * (t_rand() - 0.5), P->y[i] += 0.012 * (t_rand() - 0.5);
        }
        P->rho[i] *= 1.0 + 0.01 * (t_rand() - 0.5);
    }
    cells_rebuild(&s);
    forces_compute_mode(&s, symmetric);
    n_lj = 0;
    const int evolves = boundary_wall_rho(b) != NULL;
    double amax = 0, dmax = 0, mmax = 0, ea = 0, ed = 0, em = 0;
    int nchk = 0, nwall = 0;
    for (int i = 0; i < P->n; i++) {
        const int need = P->kind[i] == KIND_FLUID || (evolves && P->kind[i] == KIND_BOUNDARY);
        double o[6] = {0, 0, 0, 0, 0, 0};
        if (need) brute(&s, i, o), nchk++, nwall += P->kind[i] == KIND_BOUNDARY;
        if (P->kind[i] == KIND_FLUID) o[0] += sc.g[0], o[1] += sc.g[1];
        amax = fmax(amax, o[4]), dmax = fmax(dmax, o[5]), mmax = fmax(mmax, o[3]);
        ea = fmax(ea, hypot(P->ax[i] - o[0], P->ay[i] - o[1]));
        ed = fmax(ed, fabs(P->drho[i] - o[2]));
        em = fmax(em, fabs(P->mumax[i] - o[3]));
    }
    printf("%s loop vs brute force (%s, %s, %s, %s): %d particles checked (%d walls, %ld pairs within r0), "
           "max |da| = %.1e, |d drho/dt| = %.1e of the largest sum of |terms|, mu %.1e\n", symmetric ? "symmetric" : "gather", scheme_name(KERNEL_NAMES, kern),
           scheme_name(VISC_NAMES, visc), scheme_name(BOUNDARY_NAMES, b), scheme_name(DENSITY_NAMES, dens), nchk,
           nwall, n_lj, ea / amax, ed / dmax, em / mmax);
    /* yardstick: the loops' 1/r has a relative error up to 3.2e-11 (three Newton steps, test below); the
     * steepest term, Lennard-Jones ~ r^-14, turns it into 14 x 3.2e-11 = 4.5e-10 of that term, so a sum must
     * agree to 1e-9 of the sum of the magnitudes of its terms (the rest is round-off, ~1e-15) */
    CHECK(ea < 1e-9 * amax && ed < 1e-9 * dmax && em < 1e-9 * mmax, "the pair loop differs from the brute-force sum");
    CHECK(amax > 0 && dmax > 0 && mmax > 0 && nchk > 100 && (b != BOUNDARY_REPULSIVE || n_lj > 10),
          "a degenerate test cloud");
    sim_free(&s);
}

int main(void)
{
#define SCHEME(G, E, N, P) SCHEME_ONLY(G, KERNEL, kernel_checks(E, N);)
#include "schemes.def"
#undef SCHEME
    const double h = 0.013;
    double Ip = integral(paper_W, h, 20000);
    printf("paper's printed Eq. 12 (no 1/6 on the outer branch): integral = %.6f (exact 29/14 = %.6f)\n", Ip,
           29.0 / 14.0);
    CHECK(fabs(Ip - 29.0 / 14.0) < 1e-6, "printed form integrates to %g, expected 29/14", Ip);
    CHECK(fabs(paper_W(1.0 - 1e-12, h) - paper_W(1.0, h)) > 0.1 * paper_W(0, h), "printed form is discontinuous at q=1");
    /* the pair loop's 1/sqrt */
    double werr = 0.0;
    for (int t = 0; t < 100000; t++) {
        double x = pow(10.0, -12.0 + 14.0 * t_rand());
        werr = fmax(werr, fabs(sph_inv_sqrt(x) * sqrt(x) - 1.0));
    }
    printf("inv_sqrt: max relative error %.3e\n", werr);
    CHECK(werr < 1e-10, "inv_sqrt relative error %g", werr); /* 3 Newton steps: 2.9e-11 */
    /* every combination of the list, both loops */
    int ncombo = 0;
    for (int k = 0; KERNEL_NAMES[k].name; k++)
        for (int v = 0; VISC_NAMES[v].name; v++)
            for (int b = 0; BOUNDARY_NAMES[b].name; b++)
                for (int d = 0; DENSITY_NAMES[d].name; d++) {
                    const KernelKind kk = (KernelKind)KERNEL_NAMES[k].value;
                    const ViscKind vv = (ViscKind)VISC_NAMES[v].value;
                    const BoundaryKind bb = (BoundaryKind)BOUNDARY_NAMES[b].value;
                    const DensityKind dd = (DensityKind)DENSITY_NAMES[d].value;
                    CHECK(forces_loop_fn(kk, vv, bb, dd, 1, 0) && forces_loop_fn(kk, vv, bb, dd, 0, 0) && forces_loop_fn(kk, vv, bb, dd, 1, 1) && forces_loop_fn(kk, vv, bb, dd, 0, 1),
                          "no pair loop instantiated for a combination of the list");
                    loop_vs_brute(kk, vv, bb, dd, 1);
                    loop_vs_brute(kk, vv, bb, dd, 0);
                    ncombo++;
                }
    printf("pair loops checked for %d combinations of schemes.def\n", ncombo);
    return t_report();
}
