/* kernel_wendland_c2.h: 2D Wendland C2 kernel (Wendland 1995; Dehnen & Aly 2012), support 2h.
 * W = alpha_d (1 - q/2)^4 (2 q + 1) for 0 <= q < 2, alpha_d = 7 / (4 pi h^2).
 * dW/dq = -5 alpha_d q (1 - q/2)^3. Smooth, positive Fourier transform: no pairing instability, the
 * better choice for long weir runs. */
#if defined(SCHEME_HEADERS) && !defined(SPH_KERNEL_WENDLAND_C2_H)
#define SPH_KERNEL_WENDLAND_C2_H

#define WENDLAND_ALPHA_2D 0.55704230082163367 /* 7 / (4 pi) [-] */

static inline double wendland_W(double q, double h)
{
    const double ad = WENDLAND_ALPHA_2D / (h * h);
    const double t = 1.0 - 0.5 * q;
    const double t2 = t * t;
    return q < 2.0 ? ad * t2 * t2 * (2.0 * q + 1.0) : 0.0;
}

/* F = (dW/dr)/r = -5 alpha_d (1 - q/2)^3 / h^4 [1/m^4] */
static inline double wendland_F(double q, double h)
{
    const double ad = WENDLAND_ALPHA_2D / (h * h * h * h);
    const double t = 1.0 - 0.5 * q;
    const double v = -5.0 * ad * t * t * t;
    return q < 2.0 ? v : 0.0;
}

static inline double wendland_F3(double q, double h, double iq)
{
    (void)iq;
    return wendland_F(q, h);
}

#endif
