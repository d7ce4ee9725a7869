/* schemes.h: the contract between the SPH core and its interchangeable parts.
 *
 * Each kind of part is an enum (chosen once, when scene.json is read, by the name table in schemes.c)
 * and each implementation lives in its own header as small `static inline` pair functions (SWIFT style),
 * so the neighbour loop in forces.c can inline them; neighbour loops, cell lists and OpenMP live elsewhere.
 *
 * kernel      (kernel_cubic_spline.h, kernel_wendland_c2.h)
 *     W(q, h)      the 2D kernel value [1/m^2], q = r/h, support q < 2
 *     F(q, h)      (dW/dr)/r [1/m^4], so that grad_i W_ij = F * r_ij with r_ij = x_i - x_j; finite at q = 0
 * viscosity   (visc_artificial.h, visc_laminar.h)
 *     artificial   Pi_ij of Monaghan (1992), Eqs. 13-14 (coefficients alpha, beta; eta^2 = 0.01 h^2)
 *     laminar      Lo & Shao (2002) / Morris (1997) laminar term with nu, plus the artificial term when
 *                  alpha > 0 (scene.json numerics.alpha)
 * boundary    (boundary_repulsive.h, boundary_dynamic.h)
 *     repulsive    Monaghan (1994) Lennard-Jones force from one layer of fixed particles at spacing dx/2,
 *                  the boundary particles take no part in the SPH sums
 *     dynamic      Crespo et al. (2007): several layers of fixed particles at spacing dx that take part in the
 *                  SPH sums; their density follows the continuity equation, their pressure the EOS
 * density     (density_continuity.h, density_delta.h)
 *     continuity   Eq. 9
 *     delta        Eq. 9 + the delta-SPH diffusion term of Molteni & Colagrossi (2009), with the hydrostatic
 *                  correction of Fourtakas et al. (2019) so that still water is not diffused
 * integrator  (integrator.c)
 *     rk2          explicit midpoint Runge-Kutta (2 force evaluations per step, one cell-list build)
 *     symplectic   kick-drift-kick velocity Verlet / leapfrog (1 force evaluation per step)
 */
#ifndef SPH_SCHEMES_H
#define SPH_SCHEMES_H

typedef enum { KERNEL_CUBIC_SPLINE = 0, KERNEL_WENDLAND_C2 = 1 } KernelKind;
typedef enum { VISC_ARTIFICIAL = 0, VISC_LAMINAR = 1 } ViscKind;
typedef enum { BOUNDARY_REPULSIVE = 0, BOUNDARY_DYNAMIC = 1 } BoundaryKind;
typedef enum { DENSITY_CONTINUITY = 0, DENSITY_DELTA = 1 } DensityKind;
typedef enum { INTEGRATOR_RK2 = 0, INTEGRATOR_SYMPLECTIC = 1 } IntegratorKind;
typedef enum { SMOOTHING_CONSTANT = 0 } SmoothingKind;

/* Name tables (schemes.c): scene name -> enum; returns -1 for an unknown name. */
typedef struct {
    const char *name;
    int value;
} SchemeName;

int scheme_lookup(const SchemeName *table, const char *name);
const char *scheme_name(const SchemeName *table, int value);
/* comma-separated list of the valid names, for error messages */
void scheme_list(const SchemeName *table, char *buf, int len);

extern const SchemeName KERNEL_NAMES[];
extern const SchemeName VISC_NAMES[];
extern const SchemeName BOUNDARY_NAMES[];
extern const SchemeName DENSITY_NAMES[];
extern const SchemeName INTEGRATOR_NAMES[];
extern const SchemeName SMOOTHING_NAMES[];

/* Kernel value and F for a kernel chosen at run time (tests, probes; not the hot loop). */
double kernel_W(KernelKind k, double q, double h);
double kernel_F(KernelKind k, double q, double h);

#endif
