/* openbc.c: open boundaries, applied after each step.
 * inflow : buffer particles (nlayers behind the inlet segment, moving at q/|p1-p0| along the normal) become
 *          fluid when they cross the segment; a new buffer particle is then created nlayers * dx behind the
 *          crossing one. Their density is hydrostatic for their depth below the CURRENT water level beside
 *          the inlet (probe_surface 3 dx inside the segment's midpoint, each step; the scene's free_surface
 *          is only the initial level), so the buffer continues the pressure of the water it feeds: with a
 *          fixed level the buffer's pressure falls behind a rising reservoir and sucks fluid back through
 *          the inlet.
 * outflow: fluid particles inside an outlet box are removed (n_removed).
 * domain : fluid particles outside `domain` are removed and counted as lost (n_lost). */
#include <math.h>

#include "sph.h"

/* Track the level beside each inlet and refresh its buffer densities (hydrostatic, depth >= 0). */
static void inlet_track_level(Sim *s)
{
    Scene *sc = &s->sc;
    for (int k = 0; k < sc->ninlets; k++) {
        Inlet *in = &sc->inlets[k];
        const double xm = 0.5 * (in->p0[0] + in->p1[0]) + 3.0 * sc->dx * in->normal[0];
        const double level = probe_surface(s, xm);
        if (isfinite(level) && fabs(in->normal[1]) < 1e-12) in->level = level; /* vertical inlets only */
    }
    Particles *P = &s->P;
    for (int i = 0; i < P->n; i++) {
        if (P->kind[i] != KIND_BUFFER) continue;
        const double depth = sc->inlets[P->inlet[i]].level - P->y[i];
        P->rho[i] = hydrostatic_density(s, depth > 0.0 ? depth : 0.0);
    }
}

void openbc_apply(Sim *s)
{
    if (s->sc.ninlets > 0) inlet_track_level(s);
    const Scene *sc = &s->sc;
    const double *dom = sc->domain;
    const int n = s->P.n;
    for (int i = 0; i < n; i++) {
        Particles *P = &s->P;
        const int k = P->kind[i];
        if (k == KIND_BUFFER) {
            const Inlet *in = &sc->inlets[P->inlet[i]];
            const double d = (P->x[i] - in->p0[0]) * in->normal[0] + (P->y[i] - in->p0[1]) * in->normal[1];
            if (d >= 0.0) {
                const double back = in->nlayers * sc->dx;
                const double nx = P->x[i] - back * in->normal[0], ny = P->y[i] - back * in->normal[1];
                const double vx = P->vx[i], vy = P->vy[i];
                P->kind[i] = KIND_FLUID;
                P->inlet[i] = -1;
                const int inl = (int)(in - sc->inlets);
                particles_add(s, nx, ny, vx, vy, hydrostatic_density(s, in->level - ny > 0.0 ? in->level - ny : 0.0), KIND_BUFFER, inl);
                s->n_injected++;
            }
        } else if (k == KIND_FLUID) {
            const double x = P->x[i], y = P->y[i];
            int gone = 0;
            for (int o = 0; o < sc->noutlets && !gone; o++) {
                const double *b = sc->outlets[o].box;
                if (x >= b[0] && x <= b[2] && y >= b[1] && y <= b[3]) gone = 1;
            }
            if (gone) s->n_removed++;
            else if (!(x >= dom[0] && x <= dom[2] && y >= dom[1] && y <= dom[3])) gone = 1, s->n_lost++;
            if (gone) {
                P->kind[i] = KIND_REMOVED;
                P->msph[i] = 0.0;
                P->rep[i] = 0.0;
            }
        }
    }
}
