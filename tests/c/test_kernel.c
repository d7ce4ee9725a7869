/* test_kernel.c: every kernel integrates to 1 in 2D, is C0 and C1 at q = 1 and 2, grad_i W_ij = -grad_j W_ji;
 * the paper's printed Eq. 12 (outer branch (2-q)^3 without 1/6) does not integrate to 1. */
#include "testutil.h"
#include "kernel_cubic_spline.h"
#include "kernel_wendland_c2.h"

/* the paper's Eq. 12 as printed */
static double paper_W(double q, double h)
{
    const double ad = 15.0 / (7.0 * T_PI * h * h);
    if (q < 1.0) return ad * (2.0 / 3.0 - q * q + 0.5 * q * q * q);
    if (q <= 2.0) return ad * (2.0 - q) * (2.0 - q) * (2.0 - q);
    return 0.0;
}

typedef double (*Wfn)(double, double);

/* integral of W over the plane = int_0^2h W(r) 2 pi r dr, composite Simpson with n intervals per unit q
 * (the kernels are piecewise polynomials in q: split at q = 1 so Simpson is exact up to round-off) */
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

static double Fc(double q, double h) { return cubic_F(q, h); }
static double Fw(double q, double h) { return wendland_F(q, h); }

int main(void)
{
    const double h = 0.013; /* [m] */
    struct { const char *name; Wfn W; Wfn F; } K[2] = {{"cubic_spline", cubic_W, Fc}, {"wendland_c2", wendland_W, Fw}};
    for (int k = 0; k < 2; k++) {
        double I = integral(K[k].W, h, 20000);
        double Ixy = integral_xy(K[k].W, h, 4000);
        printf("%s: integral (radial Simpson) = %.12f, (2D midpoint 4000^2) = %.9f\n", K[k].name, I, Ixy);
        CHECK(fabs(I - 1.0) < 1e-6, "%s integrates to %.12f", K[k].name, I);
        CHECK(fabs(Ixy - 1.0) < 1e-6, "%s 2D quadrature %.12f", K[k].name, Ixy);
        /* C0 and C1 at q = 1 and q = 2: one-sided values and slopes (dW/dq = F h^2 q) */
        for (double qb = 1.0; qb <= 2.0; qb += 1.0) {
            double e = 1e-9;
            double wl = K[k].W(qb - e, h), wr = K[k].W(qb + e, h);
            double dl = K[k].F(qb - e, h) * h * h * (qb - e), dr = K[k].F(qb + e, h) * h * h * (qb + e);
            double scale = K[k].W(0.0, h);
            printf("%s: q = %g: W- = %.3e W+ = %.3e, dW/dq- = %.3e dW/dq+ = %.3e\n", K[k].name, qb, wl, wr, dl, dr);
            CHECK(fabs(wl - wr) < 1e-7 * scale, "%s C0 at q=%g: %g vs %g", K[k].name, qb, wl, wr);
            CHECK(fabs(dl - dr) < 1e-7 * scale, "%s C1 at q=%g: %g vs %g", K[k].name, qb, dl, dr);
            /* F is the derivative of W: central difference away from the break */
            double q = qb - 0.3, dq = 1e-6;
            double num = (K[k].W(q + dq, h) - K[k].W(q - dq, h)) / (2 * dq * h);
            double ana = K[k].F(q, h) * q * h;
            CHECK(fabs(num - ana) < 1e-6 * fabs(ana) + 1e-9, "%s dW/dr at q=%g: numeric %g, F r %g", K[k].name, q, num, ana);
        }
        CHECK(K[k].W(2.0, h) == 0.0 && K[k].F(2.0, h) == 0.0 && K[k].W(2.5, h) == 0.0, "%s support", K[k].name);
        /* gradient antisymmetry on random pairs: grad_i W_ij = F(r) (x_i - x_j) = -grad_j W_ji */
        double worst = 0.0;
        for (int t = 0; t < 10000; t++) {
            double xi = t_rand() * 3 * h, yi = t_rand() * 3 * h, xj = t_rand() * 3 * h, yj = t_rand() * 3 * h;
            double r = hypot(xi - xj, yi - yj);
            double Fij = K[k].F(r / h, h), Fji = K[k].F(hypot(xj - xi, yj - yi) / h, h);
            double gi = Fij * (xi - xj) + Fij * (yi - yj), gj = Fji * (xj - xi) + Fji * (yj - yi);
            worst = fmax(worst, fabs(gi + gj));
        }
        CHECK(worst == 0.0, "%s gradient antisymmetry %g", K[k].name, worst);
    }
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
    return t_report();
}
