/* kernel_cubic_spline.h: 2D cubic B-spline kernel (Monaghan & Lattanzio 1985), the paper's Eq. 12.
 * W = alpha_d [2/3 - q^2 + q^3/2]   for 0 <= q < 1
 * W = alpha_d (2 - q)^3 / 6         for 1 <= q < 2   (the paper prints (2-q)^3 without the 1/6: that form
 *                                                     integrates to 29/14 and jumps at q = 1: tests/c/test_kernel.c)
 * W = 0                             for q >= 2,      alpha_d = 15 / (7 pi h^2) in 2D.
 * Branch-free forms (selects) so that the neighbour loop vectorises. */
#if defined(SCHEME_HEADERS) && !defined(SPH_KERNEL_CUBIC_SPLINE_H)
#define SPH_KERNEL_CUBIC_SPLINE_H

#define CUBIC_ALPHA_2D 0.68209261325098810 /* 15 / (7 pi) [-] */

/* W(q) [1/m^2], q = r/h */
static inline double cubic_W(double q, double h)
{
    const double ad = CUBIC_ALPHA_2D / (h * h);
    const double t = 2.0 - q;
    const double inner = 2.0 / 3.0 - q * q + 0.5 * q * q * q; /* Eq. 12, q < 1 */
    const double outer = t * t * t / 6.0;                       /* Eq. 12 with the 1/6, 1 <= q < 2 */
    return ad * (q < 1.0 ? inner : (q < 2.0 ? outer : 0.0));
}

/* F = (dW/dr)/r [1/m^4]; grad_i W_ij = F r_ij. inner: dW/dq = ad(-2q + 1.5 q^2); outer: -ad (2-q)^2 / 2 */
static inline double cubic_F(double q, double h)
{
    const double ad = CUBIC_ALPHA_2D / (h * h * h * h);
    const double t = 2.0 - q;
    const double qs = q > 1e-12 ? q : 1e-12;
    const double inner = -2.0 + 1.5 * q;
    const double outer = -0.5 * t * t / qs;
    return ad * (q < 1.0 ? inner : (q < 2.0 ? outer : 0.0));
}

/* the same with 1/q given (iq = h/r, from the loop's single 1/r), no division */
static inline double cubic_F3(double q, double h, double iq)
{
    const double ad = CUBIC_ALPHA_2D / (h * h * h * h);
    const double t = 2.0 - q;
    const double inner = -2.0 + 1.5 * q, outer = -0.5 * t * t * iq; /* both computed: selects, no branches */
    const double v = q < 1.0 ? inner : outer;
    return q < 2.0 ? ad * v : 0.0;
}

#endif
