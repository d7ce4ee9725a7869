/* schemes.h: the contract between the SPH core and its interchangeable parts, and the X-macro machinery
 * over their one list, schemes.def.
 *
 * Each part is one header (SWIFT style: src/hydro/<Scheme>/hydro_iact.h) of `static inline` hooks named
 * <prefix>_<hook>, the prefix of its schemes.def entry. The pair loops (forces_pairs.h, forces_loop.h),
 * instantiated once per kernel x viscosity x boundary x density (forces_instance.h; the combinations are
 * derived from schemes.def by the Makefile) call the pair hooks; the rest of the core calls the others
 * through the dispatchers of schemes.c, which switch over the list. A part's header wraps its body in
 *     #if defined(SCHEME_HEADERS) && !defined(<its guard>)
 * so that sph.h includes it once, after the types the hooks use (schemes.def includes each part's header).
 * Units SI; r_ij = x_i - x_j, v_ij = v_i - v_j, q = r/h, support q < 2 for every kernel.
 *
 * KERNEL      kernel_*.h
 *     double P_W(double q, double h)               W [1/m^2]
 *     double P_F(double q, double h)               F = (dW/dr)/r [1/m^4]: grad_i W_ij = F r_ij; finite at q = 0
 *     double P_F3(double q, double h, double iq)   F with iq = 1/q given (the loops' form, from their one 1/r)
 * VISCOSITY   visc_*.h (PairCtx k: the constants of one force evaluation, sph.h)
 *     double P_mu(k, h, vr, r2, ieta)              mu_ij [m/s] (Eq. 14; also the time step's max |mu|),
 *                                                  h the pair's smoothing length (h_ij = (h_i + h_j) / 2
 *                                                  with refinement, refine.c), vr = v_ij.r_ij,
 *                                                  ieta = 1/(r2 + eta^2), eta^2 = 0.01 h^2
 *     double P_Pi(k, mu, ci, cj, irs)              the term added to p_i/rho_i^2 + p_j/rho_j^2 in Eq. 10
 *                                                  [m^2/s^2]; irs = 1/(rho_i + rho_j)
 *     void P_vel(k, F, r2, ieta, irs, dvx, dvy, &lx, &ly)   a velocity term l [m/s^2 per kg/m]:
 *                                                  a_i += m_j l, a_j -= m_i l (left 0: none)
 *     double P_dt(const Sim *s)                    its time-step limit [s] (INFINITY: none)
 * BOUNDARY    boundary_*.h
 *     double P_force(k, ir2, r2)                   pair force factor kr [1/s^2] of a wall particle (rep = 1) on
 *                                                  a fluid particle: a_i += rep_j kr r_ij, a_j -= rep_i kr r_ij
 *     void P_layout(double h, double dx, WallLayout *L)   where the wall particles go (setup.c, limits.c)
 *     void P_particle(const Sim *s, double *msph, double *rep)   a new wall particle's SPH mass and rep flag
 *     int P_evolves(void)                          1: wall particles' density follows Eq. 9 (they then need
 *                                                  derivatives, store internal energy and use P_rho)
 *     double P_rho(double rho, double rho0)        a wall particle's density after an update
 *     void P_init(Sim *s)                          after the particles are placed and sorted (initial state)
 *     double P_energy(const Sim *s)                energy the walls store beyond Tait's [J/m] (health checks)
 *     int P_params(const Sim *s, SchemeParam out[SCHEME_MAX_PARAMS])   its parameters for summary.json
 * DENSITY     density_*.h
 *     void P_pair(k, h, F, vr, mi, mj, rhoi, rhoj, irhoj, Vi, dy, r2, ieta, &di, &dj)
 *                                                  d rho_i/dt += di, d rho_j/dt += dj [kg/m^3/s] for the pair
 * INTEGRATOR  integrator.c: int P_step(Sim *s), one time step (0, or 1 + the index of the particle to blame)
 * SMOOTHING   constant only (README "Smoothing length"): no hooks
 */
#ifndef SPH_SCHEMES_H
#define SPH_SCHEMES_H

/* SCHEME_ONLY(GROUP, TARGET, ...): the tokens ... when GROUP is TARGET, else nothing. Use it to pick one
 * group's entries: #define SCHEME(G, E, N, P) SCHEME_ONLY(G, KERNEL, E,) then #include "schemes.def". */
#define SCHEME_EQ_KERNEL_KERNEL ~, 1
#define SCHEME_EQ_VISCOSITY_VISCOSITY ~, 1
#define SCHEME_EQ_BOUNDARY_BOUNDARY ~, 1
#define SCHEME_EQ_DENSITY_DENSITY ~, 1
#define SCHEME_EQ_INTEGRATOR_INTEGRATOR ~, 1
#define SCHEME_EQ_SMOOTHING_SMOOTHING ~, 1
#define SCHEME_2ND(a, b, ...) b
#define SCHEME_2ND_(...) SCHEME_2ND(__VA_ARGS__)
#define SCHEME_IS(G, T) SCHEME_2ND_(SCHEME_EQ_##G##_##T, 0, ~)
#define SCHEME_WHEN_0(...)
#define SCHEME_WHEN_1(...) __VA_ARGS__
#define SCHEME_WHEN__(c, ...) SCHEME_WHEN_##c(__VA_ARGS__)
#define SCHEME_WHEN_(c, ...) SCHEME_WHEN__(c, __VA_ARGS__)
#define SCHEME_ONLY(G, T, ...) SCHEME_WHEN_(SCHEME_IS(G, T), __VA_ARGS__)
/* the hook <prefix>_<name> */
#define SCHEME_HOOK_(p, name) p##_##name
#define SCHEME_HOOK(p, name) SCHEME_HOOK_(p, name)

/* the enums, in list order from 0 */
typedef enum {
#define SCHEME(G, E, N, P) SCHEME_ONLY(G, KERNEL, E,)
#include "schemes.def"
#undef SCHEME
} KernelKind;
typedef enum {
#define SCHEME(G, E, N, P) SCHEME_ONLY(G, VISCOSITY, E,)
#include "schemes.def"
#undef SCHEME
} ViscKind;
typedef enum {
#define SCHEME(G, E, N, P) SCHEME_ONLY(G, BOUNDARY, E,)
#include "schemes.def"
#undef SCHEME
} BoundaryKind;
typedef enum {
#define SCHEME(G, E, N, P) SCHEME_ONLY(G, DENSITY, E,)
#include "schemes.def"
#undef SCHEME
} DensityKind;
typedef enum {
#define SCHEME(G, E, N, P) SCHEME_ONLY(G, INTEGRATOR, E,)
#include "schemes.def"
#undef SCHEME
} IntegratorKind;
typedef enum {
#define SCHEME(G, E, N, P) SCHEME_ONLY(G, SMOOTHING, E,)
#include "schemes.def"
#undef SCHEME
} SmoothingKind;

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

/* where a boundary treatment puts its wall particles: layer k at off0 + k ldx to the right of each wall
 * polyline, particles every ds along it [m] */
typedef struct {
    double ds, ldx, off0;
    int layers;
} WallLayout;

/* a named parameter of a part, for summary.json */
#define SCHEME_MAX_PARAMS 4
typedef struct {
    const char *name;
    double value;
} SchemeParam;

/* Kernel value and F for a kernel chosen at run time (tests, probes; not the hot loop). */
double kernel_W(KernelKind k, double q, double h);
double kernel_F(KernelKind k, double q, double h);
double kernel_F3(KernelKind k, double q, double h, double iq);

#endif
