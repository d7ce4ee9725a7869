/* integrator.c: time stepping.
 * rk2        explicit midpoint Runge-Kutta (2nd order): derivatives at n, a half step, derivatives at
 *            n + 1/2, the full step from n with them. One cell-list build per step, both stages use it.
 * symplectic kick-drift-kick leapfrog (velocity Verlet) with a predicted velocity and density for the
 *            velocity-dependent terms: one force evaluation per step, time-reversible.
 * Time step (Monaghan 1992): dt = cfl min( h / (c_max + max_ij |mu_ij|), sqrt(h / |a|_max) ),
 * and 0.125 h^2 / nu for laminar viscosity (Morris et al. 1997); also dt <= 0.4 (cell skin) / |v|_max, so that
 * within a step no particle moves more than 0.2 skin before rk2's midpoint evaluation (cells.c: cells_update
 * rebuilds at 0.3 skin, and the build holds every pair up to 0.5 skin). */
#include <math.h>

#include "sph.h"

double sim_timestep(Sim *s)
{
    const Particles *P = &s->P;
    const int n = P->n;
    double cmax = 0.0, mumax = 0.0, a2max = 0.0, v2max = 0.0;
#pragma omp parallel for schedule(static) reduction(max : cmax, mumax, a2max, v2max)
    for (int i = 0; i < n; i++) {
        if (P->kind[i] != KIND_FLUID) continue;
        /* maxima as selects (a NaN is ignored, as by fmax, which GCC leaves a libm call here) */
        const double c = P->c[i], mu = P->mumax[i];
        const double a2 = P->ax[i] * P->ax[i] + P->ay[i] * P->ay[i], v2 = P->vx[i] * P->vx[i] + P->vy[i] * P->vy[i];
        cmax = c > cmax ? c : cmax;
        mumax = mu > mumax ? mu : mumax;
        a2max = a2 > a2max ? a2 : a2max;
        v2max = v2 > v2max ? v2 : v2max;
    }
    const double h = s->h_min; /* the smallest smoothing length (refine.c: the fine level's) */
    double dt = h / (fmax(cmax, s->c0) + mumax);                /* Courant + viscous, Monaghan (1992) */
    if (a2max > 0) dt = fmin(dt, sqrt(h / sqrt(a2max)));        /* body force */
    dt *= s->sc.cfl;
    const double vdt = visc_dt(s);                              /* the viscosity's own limit */
    if (isfinite(vdt)) dt = fmin(dt, vdt);
    const double margin = s->cl.size - 2.0 * s->h;              /* the cell skin [m] */
    if (v2max > 0) dt = fmin(dt, 0.4 * margin / sqrt(v2max));
    return dt;
}

/* state = saved + f * derivative, x from the current velocity; save = 1 first saves the state (the start
 * of the step) in the same pass; returns 1 if a state became non-finite */
static int advance(Sim *s, double f, int save)
{
    Particles *P = &s->P;
    const int n = P->n;
    const double rho0 = s->sc.rho0;
    const WallRhoFn wall_rho = boundary_wall_rho(s->sc.boundary); /* NULL: wall densities are fixed */
    int bad = 0;
#pragma omp parallel for schedule(static) reduction(| : bad)
    for (int i = 0; i < n; i++) {
        const int k = P->kind[i];
        if (save) {
            P->x0[i] = P->x[i], P->y0[i] = P->y[i];
            P->vx0[i] = P->vx[i], P->vy0[i] = P->vy[i];
            P->rho0s[i] = P->rho[i];
        }
        if (k == KIND_FLUID) {
            const double vx = P->vx[i], vy = P->vy[i];
            P->x[i] = P->x0[i] + f * vx;         /* Eq. 11 */
            P->y[i] = P->y0[i] + f * vy;
            P->vx[i] = P->vx0[i] + f * P->ax[i]; /* Eq. 10 */
            P->vy[i] = P->vy0[i] + f * P->ay[i];
            P->rho[i] = P->rho0s[i] + f * P->drho[i]; /* Eq. 9 */
            bad |= !(isfinite(P->x[i]) && isfinite(P->y[i]) && isfinite(P->vx[i]) && isfinite(P->vy[i]) &&
                     isfinite(P->rho[i]));
        } else if (k == KIND_BUFFER) {
            P->x[i] = P->x0[i] + f * P->vx[i];
            P->y[i] = P->y0[i] + f * P->vy[i];
        } else if (k == KIND_BOUNDARY && wall_rho) {
            P->rho[i] = wall_rho(P->rho0s[i] + f * P->drho[i], rho0);
            bad |= !isfinite(P->rho[i]);
        }
    }
    return bad;
}

/* The particle to blame for a failed step: the first non-finite one, else (a time step driven to zero) the
 * fastest fluid particle. */
static int first_bad(const Particles *P)
{
    for (int i = 0; i < P->n; i++)
        if (!(isfinite(P->x[i]) && isfinite(P->y[i]) && isfinite(P->vx[i]) && isfinite(P->vy[i]) &&
              isfinite(P->rho[i])))
            return i;
    int imax = 0;
    double v2max = -1.0;
    for (int i = 0; i < P->n; i++) {
        if (P->kind[i] != KIND_FLUID) continue;
        const double v2 = fabs(P->vx[i]) + fabs(P->vy[i]); /* |v|_1: no overflow where |v|^2 would */
        if (v2 > v2max) v2max = v2, imax = i;
    }
    return imax;
}

/* the fluid particle with the largest |a| + |v| / dt-scale: the one that drove dt to zero */
static int worst_particle(const Particles *P)
{
    int w = 0;
    double m = -1.0;
    for (int i = 0; i < P->n; i++) {
        if (P->kind[i] != KIND_FLUID) continue;
        double v = fabs(P->ax[i]) + fabs(P->ay[i]) + fabs(P->vx[i]) + fabs(P->vy[i]);
        if (!(v <= m)) m = v, w = i; /* NaN counts as the largest */
        if (isnan(v)) break;
    }
    return w;
}

/* dt must be positive and finite, and not so small that the run cannot advance */
static int dt_ok(const Sim *s, double dt)
{
    return isfinite(dt) && dt > 1e-9 * s->h / s->c0;
}

static int rk2_step(Sim *s)
{
    Particles *P = &s->P;
    forces_compute(s);             /* derivatives at t_n */
    const double dt = sim_timestep(s);
    if (!dt_ok(s, dt)) return worst_particle(P) + 1;
    /* half step: x = x_n + dt/2 v_n, v = v_n + dt/2 a_n, rho = rho_n + dt/2 D_n. advance() reads the current
     * velocity for x, which is still v_n here: update x from x0 with v_n first (advance does x then v). */
    int bad = advance(s, 0.5 * dt, 1);
    if (bad) return first_bad(P) + 1;
    forces_compute(s);             /* derivatives at t_n + dt/2 */
    /* full step from t_n with the midpoint derivatives; x uses the midpoint velocity (current vx, vy) */
    bad = advance(s, dt, 0);
    if (bad) return first_bad(P) + 1;
    s->dt = dt;
    return 0;
}

static int symplectic_step(Sim *s)
{
    Particles *P = &s->P;
    const int n = P->n;
    const double rho0 = s->sc.rho0;
    const double dtp = s->dt;      /* previous step (0 at the start) */
    const WallRhoFn wall_rho = boundary_wall_rho(s->sc.boundary); /* NULL: wall densities are fixed */
    /* stored: x^n, v^{n-1/2}, rho^{n-1/2}, a^{n-1}: predict v^n, rho^n for the velocity-dependent terms */
#pragma omp parallel for schedule(static)
    for (int i = 0; i < n; i++) {
        P->vx0[i] = P->vx[i], P->vy0[i] = P->vy[i], P->rho0s[i] = P->rho[i];
        P->x0[i] = P->x[i], P->y0[i] = P->y[i]; /* for the wall-crossing check */
        if (P->kind[i] == KIND_FLUID) {
            P->vx[i] += 0.5 * dtp * P->ax[i];
            P->vy[i] += 0.5 * dtp * P->ay[i];
            P->rho[i] += 0.5 * dtp * P->drho[i];
        } else if (wall_rho && P->kind[i] == KIND_BOUNDARY) {
            P->rho[i] = wall_rho(P->rho[i] + 0.5 * dtp * P->drho[i], rho0);
        }
    }
    forces_compute(s);             /* a^n, D^n */
    const double dt = sim_timestep(s);
    if (!dt_ok(s, dt)) return worst_particle(P) + 1;
    const double f = 0.5 * (dtp + dt);
    int bad = 0;
#pragma omp parallel for schedule(static) reduction(| : bad)
    for (int i = 0; i < n; i++) {
        const int k = P->kind[i];
        if (k == KIND_FLUID) {
            P->vx[i] = P->vx0[i] + f * P->ax[i]; /* kick: v^{n+1/2} = v^{n-1/2} + (dt_prev + dt)/2 a^n */
            P->vy[i] = P->vy0[i] + f * P->ay[i];
            P->rho[i] = P->rho0s[i] + f * P->drho[i];
            P->x[i] += dt * P->vx[i];            /* drift, Eq. 11 */
            P->y[i] += dt * P->vy[i];
            bad |= !(isfinite(P->x[i]) && isfinite(P->y[i]) && isfinite(P->vx[i]) && isfinite(P->vy[i]) &&
                     isfinite(P->rho[i]));
        } else if (k == KIND_BUFFER) {
            P->x[i] += dt * P->vx[i];
            P->y[i] += dt * P->vy[i];
        } else if (wall_rho && k == KIND_BOUNDARY) {
            P->rho[i] = wall_rho(P->rho0s[i] + f * P->drho[i], rho0);
        }
    }
    if (bad) return first_bad(P) + 1;
    s->dt = dt;
    return 0;
}

/* one step of the integrator the scene chose (schemes.def) */
int integrator_step(Sim *s)
{
    switch (s->sc.integrator) {
#define SCHEME(G, E, N, P) SCHEME_ONLY(G, INTEGRATOR, case E: return P##_step(s);)
#include "schemes.def"
#undef SCHEME
    }
    return 0;
}

int sim_step(Sim *s)
{
    cells_update(s); /* the cell list of the last build while it holds every pair (cells.c) */
    int nf = 0;
    const Particles *P = &s->P;
    const int n = P->n;
#pragma omp parallel for schedule(static) reduction(+ : nf)
    for (int i = 0; i < n; i++) nf += P->kind[i] == KIND_FLUID;
    int r = integrator_step(s);
    if (r) {
        s->fail.kind = FAIL_NONFINITE;
        s->fail.index = r - 1;
        snprintf(s->fail.what, sizeof s->fail.what,
                 "particle id %lld has a non-finite position, velocity or density, or drove the time step to zero",
                 (long long)s->P.id[r - 1]);
        return r;
    }
    s->t += s->dt;
    s->step++;
    s->particle_steps += nf;
    if (s->step == 1 || s->dt < s->dt_min) s->dt_min = s->dt;
    if (s->dt > s->dt_max) s->dt_max = s->dt;
    r = walls_check(s);
    if (r) return r;
    openbc_apply(s);
    refine_split(s); /* coarse fluid that entered a refinement box (refine.c) */
    refine_grade(s); /* the fine level's h where each particle now is */
    return 0;
}
