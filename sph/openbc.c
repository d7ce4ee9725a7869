/* openbc.c: open boundaries, applied after each step.
 * inflow : buffer particles (nlayers behind the inlet segment, moving at q/|p1-p0| along the normal) become
 *          fluid when they cross the segment; a new buffer particle is then created nlayers * dx behind the
 *          crossing one. Their density is hydrostatic for their depth below the CURRENT water level beside
 *          the inlet (probe_surface 3 dx inside the segment's midpoint, each step; the scene's free_surface
 *          is only the initial level), so the buffer continues the pressure of the water it feeds: with a
 *          fixed level the buffer's pressure falls behind a rising reservoir and sucks fluid back through
 *          the inlet.
 *          follow_level (vertical inlets): only the buffer rows whose centre lies below the tracked level
 *          minus dx/2 feed the domain, all at the speed q / (feeding rows x dx), so the inflow covers the
 *          water column beside the inlet with one uniform velocity whatever the level (a fixed segment
 *          either leaves the layer above its top unfed or sprays into air above a low level); a row above
 *          it that reaches the segment is moved back by nlayers dx instead of entering. The mass flux is
 *          exactly rho0 q: each feeding row brings a particle of mass rho0 dx^2 every dx / speed.
 * outflow: fluid particles inside an outlet box are removed (n_removed).
 * domain : fluid particles outside `domain` are removed and counted as lost (n_lost). */
#include <math.h>

#include "sph.h"

void openbc_follow_level(Sim *s, Inlet *in)
{
    const double dx = s->sc.dx, y0 = fmin(in->p0[1], in->p1[1]), y1 = fmax(in->p0[1], in->p1[1]);
    const double hr = (y1 - y0) / in->nrows; /* row height */
    int na = (int)floor((fmin(in->level, y1 + 0.5 * dx) - 0.5 * dx - y0) / hr + 0.5);
    na = na < 1 ? 1 : (na > in->nrows ? in->nrows : na);
    in->nactive = na;
    in->y_active = y0 + na * hr;
    in->speed = in->q / (na * dx);
}

/* Track the level beside each inlet and refresh its buffer densities (hydrostatic, depth >= 0) and, for
 * follow_level inlets, the feeding rows and the speed of every buffer particle. */
static void inlet_track_level(Sim *s)
{
    Scene *sc = &s->sc;
    for (int k = 0; k < sc->ninlets; k++) {
        Inlet *in = &sc->inlets[k];
        const double xm = 0.5 * (in->p0[0] + in->p1[0]) + 3.0 * sc->dx * in->normal[0];
        const double level = probe_surface(s, xm);
        if (isfinite(level) && fabs(in->normal[1]) < 1e-12) in->level = level; /* vertical inlets only */
        if (in->follow_level) openbc_follow_level(s, in);
    }
    Particles *P = &s->P;
    const int n = P->n;
#pragma omp parallel for schedule(static)
    for (int i = 0; i < n; i++) {
        if (P->kind[i] != KIND_BUFFER) continue;
        const Inlet *in = &sc->inlets[P->inlet[i]];
        const double depth = in->level - P->y[i];
        P->rho[i] = hydrostatic_density(s, depth > 0.0 ? depth : 0.0);
        if (in->follow_level) P->vx[i] = in->speed * in->normal[0], P->vy[i] = in->speed * in->normal[1];
    }
}

/* a buffer particle's signed distance past its inlet segment [m] (>= 0: it has reached it) */
static double past_inlet(const Inlet *in, double x, double y)
{
    return (x - in->p0[0]) * in->normal[0] + (y - in->p0[1]) * in->normal[1];
}

void openbc_apply(Sim *s)
{
    if (s->sc.ninlets > 0) inlet_track_level(s);
    const Scene *sc = &s->sc;
    const double *dom = sc->domain;
    Particles *P = &s->P;
    const int n = P->n;
    long removed = 0, lost = 0;
    int entering = 0;
    /* every particle on its own (in parallel): outlet and domain removal, a buffer row above the water back to
     * the end of the buffer; the buffer particles that enter are only counted here */
#pragma omp parallel for schedule(static) reduction(+ : removed, lost, entering)
    for (int i = 0; i < n; i++) {
        const int k = P->kind[i];
        if (k == KIND_BUFFER) {
            const Inlet *in = &sc->inlets[P->inlet[i]];
            if (past_inlet(in, P->x[i], P->y[i]) < 0.0) continue;
            if (in->follow_level && P->y[i] > in->y_active) {
                const double back = in->nlayers * sc->dx; /* a row above the water: back to the end */
                P->x[i] -= back * in->normal[0], P->y[i] -= back * in->normal[1];
            } else {
                entering++;
            }
        } else if (k == KIND_FLUID) {
            const double x = P->x[i], y = P->y[i];
            int gone = 0;
            for (int o = 0; o < sc->noutlets && !gone; o++) {
                const double *b = sc->outlets[o].box;
                if (x >= b[0] && x <= b[2] && y >= b[1] && y <= b[3]) gone = 1;
            }
            if (gone) removed++;
            else if (!(x >= dom[0] && x <= dom[2] && y >= dom[1] && y <= dom[3])) gone = 1, lost++;
            if (gone) { /* no mass, and beyond every support (like the padding) until the next cell build */
                P->kind[i] = KIND_REMOVED;
                P->msph[i] = 0.0;
                P->rep[i] = 0.0;
                P->x[i] = P->y[i] = 1e30;
                P->vx[i] = P->vy[i] = 0.0;
            }
        }
    }
    s->n_removed += removed, s->n_lost += lost;
    if (!entering) return;
    /* the entering buffer particles become fluid, in index order (the new buffer particles are appended:
     * the same order on any thread count); a new one is created nlayers * dx behind each */
    for (int i = 0; i < n; i++) {
        if (P->kind[i] != KIND_BUFFER) continue;
        const Inlet *in = &sc->inlets[P->inlet[i]];
        if (past_inlet(in, P->x[i], P->y[i]) < 0.0) continue;
        const double back = in->nlayers * sc->dx;
        const double nx = P->x[i] - back * in->normal[0], ny = P->y[i] - back * in->normal[1];
        const double vx = P->vx[i], vy = P->vy[i];
        P->kind[i] = KIND_FLUID;
        P->inlet[i] = -1;
        const int inl = (int)(in - sc->inlets);
        particles_add(s, nx, ny, vx, vy, hydrostatic_density(s, in->level - ny > 0.0 ? in->level - ny : 0.0), KIND_BUFFER, inl, 0);
        s->n_injected++;
    }
}
