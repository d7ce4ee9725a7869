/* kernel_wendland_c4.h: 2D Wendland C4 kernel (Wendland 1995; Dehnen & Aly 2012), support 2h.
 * W = alpha_d (1 - q/2)^6 (35/12 q^2 + 3 q + 1) for 0 <= q < 2, alpha_d = 9 / (4 pi h^2)
 * (int_0^2 W 2 pi q h^2 dq = 1: int_0^2 (1 - q/2)^6 (35/12 q^2 + 3q + 1) q dq = 2/9).
 * dW/dq = -(14/3) alpha_d q (1 + 5q/2) (1 - q/2)^5. Smoother than C2 (C4 at the origin and at q = 2), a
 * positive Fourier transform: no pairing instability. Hooks: schemes.h. */
#if defined(SCHEME_HEADERS) && !defined(SPH_KERNEL_WENDLAND_C4_H)
#define SPH_KERNEL_WENDLAND_C4_H

#define WENDLAND_C4_ALPHA_2D 0.716197243913529 /* 9 / (4 pi) [-] */

/* W(q) [1/m^2], q = r/h */
static inline double wendland_c4_W(double q, double h)
{
    const double ad = WENDLAND_C4_ALPHA_2D / (h * h);
    const double t = 1.0 - 0.5 * q, t2 = t * t, t6 = t2 * t2 * t2;
    return q < 2.0 ? ad * t6 * ((35.0 / 12.0 * q + 3.0) * q + 1.0) : 0.0;
}

/* F = (dW/dr)/r = -(14/3) alpha_d (1 + 5q/2) (1 - q/2)^5 / h^4 [1/m^4]; finite at q = 0 */
static inline double wendland_c4_F(double q, double h)
{
    const double ad = WENDLAND_C4_ALPHA_2D / (h * h * h * h);
    const double t = 1.0 - 0.5 * q, t2 = t * t, t5 = t2 * t2 * t;
    const double v = -14.0 / 3.0 * ad * (1.0 + 2.5 * q) * t5;
    return q < 2.0 ? v : 0.0;
}

/* the loops' form: F needs no 1/q */
static inline double wendland_c4_F3(double q, double h, double iq)
{
    (void)iq;
    return wendland_c4_F(q, h);
}

#endif
