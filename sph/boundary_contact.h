/* boundary_contact.h: short-range contact force of the wall geometry itself on a fluid particle.
 * Boundary particles (dynamic or repulsive) represent a wall only to within a fraction of dx: at a sharp
 * convex corner such as the weir crest the kernel support beside and below the corner is half empty, and a
 * slow particle can settle on the corner a few mm inside the geometric wall. The contact force acts on the
 * distance d from the particle to the nearest point of a wall polyline (segment interior or vertex) and
 * only for d < r_c = numerics.wall_contact x dx, so a fluid particle in its lattice position (d = dx/2)
 * never feels it. It is a linear spring along the offset from that nearest point, per unit mass:
 *     f = k (r_c - d) d_vec / d,   U = k (r_c - d)^2 / 2,   k = (c0 / h)^2 [1/s^2]
 * k gives the wall the stiffness of the fluid itself (the acoustic frequency c0/h of a particle in its
 * neighbours), so the contact stays resolved by the time step (omega dt = CFL) and a particle arriving at
 * speed v is stopped within v h / c0 of r_c: a few hundredths of dx for the slow flow at a weir crest, while a
 * particle thrown at the wall near the speed of sound still reaches the geometric wall and stops the run
 * (walls_check). A particle on the solid side of a segment interior feels no force (it has crossed). The
 * potential enters the closed-scene energy of the health checks. */
#ifndef SPH_BOUNDARY_CONTACT_H
#define SPH_BOUNDARY_CONTACT_H

#include <math.h>


/* nearest point of segment g = (ax, ay, bx, by) to (x, y): returns t in [0, 1] and the offset
 * (x, y) - nearest in *ox, *oy; *side > 0 when (x, y) is on the left of a -> b (the fluid side) */
static inline double contact_nearest(const double *g, double x, double y, double *ox, double *oy, double *side)
{
    const double ex = g[2] - g[0], ey = g[3] - g[1], l2 = ex * ex + ey * ey;
    double t = l2 > 0.0 ? ((x - g[0]) * ex + (y - g[1]) * ey) / l2 : 0.0;
    t = t < 0.0 ? 0.0 : (t > 1.0 ? 1.0 : t);
    *ox = x - (g[0] + t * ex);
    *oy = y - (g[1] + t * ey);
    *side = ex * (y - g[1]) - ey * (x - g[0]);
    return t;
}

/* the spring per unit mass: the factor kf with f = kf d_vec, and the potential U [m^2/s^2]; 0 < d2 < rc2 */
static inline double contact_factor(double k, double d2, double rc, double *U)
{
    const double d = sqrt(d2), s = rc - d;
    *U = 0.5 * k * s * s;
    return k * s / d;
}

#endif
