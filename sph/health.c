/* health.c: whole-fluid diagnostics and the physical checks of a running simulation (the contract is in
 * sph/SCENE.md, "Health checks"). run.c calls health_check at every probe row with that row's Diagnostics; the per-step checks
 * (non-finite state, zero time step, a fluid particle through a wall) live in integrator.c and walls.c.
 *
 *  energy (stop)  closed scenes only (no inlet, no outlet): the total energy E = kinetic + potential +
 *                 Tait internal (Diagnostics.energy) of a conservative SPH discretisation with dissipation
 *                 (viscosity, delta-SPH) can only fall. A rise over its running minimum by more than
 *                 checks.energy_gain x E_ref means the time integration is unstable. E_ref = the energy the
 *                 fluid holds at t = 0 above its lowest point: sum m |g| (z - z_ref) + kinetic + internal.
 *  Mach (stop)    max |v| > checks.mach x c0: the flow outruns the model's speed of sound, so the
 *                 "weakly" compressible assumption (density errors ~ Ma^2; Monaghan 1994 asks Ma <= 0.1)
 *                 has failed everywhere that particle goes.
 *  density (warn) max |rho/rho0 - 1| > checks.density_error: c0 too low for the flow; the run goes on
 *                 (it is still a consistent compressible flow), the warning goes to log.txt, stderr and
 *                 summary.json, and the peak is reported in every summary ("health"). */
#include <math.h>
#include <stdio.h>

#include "sph.h"

/* Whole-fluid diagnostics at one instant: kinetic, potential (from the datum z_ref), Tait internal (eos.h) and
 * wall energy, the fastest particle and the largest density error. */
void sim_diagnostics(const Sim *s, Diagnostics *d)
{
    const Particles *P = &s->P;
    const double rho0 = s->sc.rho0;
    const double gx = s->sc.g[0], gy = s->sc.g[1];
    const int wall_internal = boundary_wall_rho(s->sc.boundary) != NULL; /* wall densities evolve */
    int nf = 0, iv = -1, ir = -1;
    double ek = 0.0, ep = 0.0, ei = 0.0, v2 = -1.0, re = -1.0;
    for (int i = 0; i < P->n; i++) {
        const int k = P->kind[i];
        if (k == KIND_FLUID) {
            nf++;
            const double w2 = P->vx[i] * P->vx[i] + P->vy[i] * P->vy[i];
            const double mi = P->msph[i]; /* the run's mass, or its level's (refine.c) */
            ek += 0.5 * mi * w2;
            ep += mi * (-(gx * P->x[i] + gy * P->y[i]) - s->gnorm * s->z_ref); /* m |g| (z - z_ref) */
            const double e = fabs(P->rho[i] / rho0 - 1.0);
            if (w2 > v2) v2 = w2, iv = i;
            if (e > re) re = e, ir = i;
        }
        /* internal energy wherever the density evolves: fluid, and wall particles whose density evolves
         * (fixed, so their share of the pair work is stored there; dynamic walls, Crespo et al. 2007) */
        if (k == KIND_FLUID || (k == KIND_BOUNDARY && P->rep[i] == 0.0 && wall_internal))
            ei += P->msph[i] * tait_energy(P->rho[i], rho0, s->B, s->sc.gamma); /* eos.h */
    }
    ei += boundary_energy(s); /* what the walls store beyond that (e.g. Lennard-Jones, boundary_repulsive.h) */
    ei += contact_energy(s); /* the wall-contact potential (boundary_contact.h) */
    d->nfluid = nf, d->ekin = ek, d->energy = ek + ep + ei;
    d->vmax = nf ? sqrt(v2) : 0.0, d->rho_err = nf ? re : 0.0;
    d->ivmax = iv, d->irho = ir;
}

void health_init(Sim *s)
{
    const Particles *P = &s->P;
    const double gx = s->sc.g[0], gy = s->sc.g[1], gn = s->gnorm;
    s->z_ref = 0.0;
    if (gn > 0) {
        double zmin = INFINITY;
        for (int i = 0; i < P->n; i++)
            if (P->kind[i] == KIND_FLUID) zmin = fmin(zmin, -(gx * P->x[i] + gy * P->y[i]) / gn);
        if (isfinite(zmin)) s->z_ref = zmin;
    }
    Diagnostics d;
    sim_diagnostics(s, &d);
    /* E at t = 0 is also the scale: measured from the lowest fluid point, all of it can be released */
    s->Eref = s->Emin = d.energy;
    s->energy_on = s->sc.ninlets == 0 && s->sc.noutlets == 0 && isfinite(s->Eref) && s->Eref > 0.0;
    s->gain_max = 0.0;
    s->rho_err_max = 0.0, s->t_rho_err_max = 0.0;
    s->mach_max = 0.0, s->t_mach_max = 0.0;
    s->warned_density = 0;
}

int health_check(Sim *s, const Diagnostics *d)
{
    const Particles *P = &s->P;
    if (d->nfluid == 0) return 0;
    const double mach = d->vmax / s->c0;
    if (d->rho_err > s->rho_err_max) s->rho_err_max = d->rho_err, s->t_rho_err_max = s->t;
    if (mach > s->mach_max) s->mach_max = mach, s->t_mach_max = s->t;

    if (mach > s->sc.chk_mach) {
        s->fail.kind = FAIL_MACH;
        s->fail.index = d->ivmax;
        snprintf(s->fail.what, sizeof s->fail.what,
                 "fluid particle id %lld moves at %.3g m/s, %.2f times the speed of sound c0 = %.3g m/s "
                 "(checks.mach = %g)", (long long)P->id[d->ivmax], d->vmax, mach, s->c0, s->sc.chk_mach);
        return 1;
    }
    if (s->energy_on) {
        const double gain = (d->energy - s->Emin) / s->Eref;
        if (gain > s->gain_max) s->gain_max = gain;
        if (gain > s->sc.chk_energy) {
            s->fail.kind = FAIL_ENERGY;
            s->fail.index = d->ivmax; /* the fastest particle: where the spurious energy shows first */
            snprintf(s->fail.what, sizeof s->fail.what,
                     "the total energy of this closed scene rose by %.4g J/m over its minimum, %.2f %% of its "
                     "energy scale E_ref = %.4g J/m (checks.energy_gain = %g %%); fastest particle id %lld at "
                     "%.3g m/s", d->energy - s->Emin, 100.0 * gain, s->Eref, 100.0 * s->sc.chk_energy,
                     (long long)P->id[d->ivmax], d->vmax);
            return 1;
        }
        if (d->energy < s->Emin) s->Emin = d->energy;
    }
    if (d->rho_err > s->sc.chk_density && !s->warned_density) {
        s->warned_density = 1;
        snprintf(s->warning, sizeof s->warning,
                 "at t = %g s (step %ld) the density error max|rho/rho0 - 1| = %.3g (particle id "
                 "%lld) exceeds checks.density_error = %g: c0 = %.3g m/s is too low for this flow (the weakly "
                 "compressible model wants about 0.01, i.e. c0 >= 10 max|v| and c0^2 >> g H); raise physics.c0 "
                 "or physics.c0_vmax",
                 s->t, s->step, d->rho_err, (long long)P->id[d->irho], s->sc.chk_density, s->c0);
        if (s->log) fprintf(s->log, "sph: warning: %s\n", s->warning), fflush(s->log);
        fprintf(stderr, "sph: warning: %s\n", s->warning); /* stderr, not stdout: seen even with --quiet */
    }
    return 0;
}
