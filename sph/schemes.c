/* schemes.c: scene names -> scheme enums, and the hooks outside the pair loops for the part a scene chose,
 * all derived from schemes.def (X-macros; the contract is in schemes.h). */
#include <math.h>
#include <string.h>
#include <stdio.h>

#include "sph.h"

#define SCHEME_NAME_ROW(E, N) {N, E},
const SchemeName KERNEL_NAMES[] = {
#define SCHEME(G, E, N, P) SCHEME_ONLY(G, KERNEL, SCHEME_NAME_ROW(E, N))
#include "schemes.def"
#undef SCHEME
    {NULL, -1}};
const SchemeName VISC_NAMES[] = {
#define SCHEME(G, E, N, P) SCHEME_ONLY(G, VISCOSITY, SCHEME_NAME_ROW(E, N))
#include "schemes.def"
#undef SCHEME
    {NULL, -1}};
const SchemeName BOUNDARY_NAMES[] = {
#define SCHEME(G, E, N, P) SCHEME_ONLY(G, BOUNDARY, SCHEME_NAME_ROW(E, N))
#include "schemes.def"
#undef SCHEME
    {NULL, -1}};
const SchemeName DENSITY_NAMES[] = {
#define SCHEME(G, E, N, P) SCHEME_ONLY(G, DENSITY, SCHEME_NAME_ROW(E, N))
#include "schemes.def"
#undef SCHEME
    {NULL, -1}};
const SchemeName INTEGRATOR_NAMES[] = {
#define SCHEME(G, E, N, P) SCHEME_ONLY(G, INTEGRATOR, SCHEME_NAME_ROW(E, N))
#include "schemes.def"
#undef SCHEME
    {NULL, -1}};
const SchemeName SMOOTHING_NAMES[] = {
#define SCHEME(G, E, N, P) SCHEME_ONLY(G, SMOOTHING, SCHEME_NAME_ROW(E, N))
#include "schemes.def"
#undef SCHEME
    {NULL, -1}};

int scheme_lookup(const SchemeName *table, const char *name)
{
    for (int i = 0; table[i].name; i++)
        if (strcmp(table[i].name, name) == 0) return table[i].value;
    return -1;
}

const char *scheme_name(const SchemeName *table, int value)
{
    for (int i = 0; table[i].name; i++)
        if (table[i].value == value) return table[i].name;
    return "?";
}

void scheme_list(const SchemeName *table, char *buf, int len)
{
    int off = 0;
    buf[0] = '\0';
    for (int i = 0; table[i].name && off < len; i++)
        off += snprintf(buf + off, (size_t)(len - off), "%s%s", i ? ", " : "", table[i].name);
}

/* `case ENUM: <statement with the part's hook>` for each entry of one group */
#define SCHEME_CASE(E, stmt) case E: stmt;

double kernel_W(KernelKind k, double q, double h)
{
    switch (k) {
#define SCHEME(G, E, N, P) SCHEME_ONLY(G, KERNEL, SCHEME_CASE(E, return P##_W(q, h)))
#include "schemes.def"
#undef SCHEME
    }
    return NAN;
}

double kernel_F(KernelKind k, double q, double h)
{
    switch (k) {
#define SCHEME(G, E, N, P) SCHEME_ONLY(G, KERNEL, SCHEME_CASE(E, return P##_F(q, h)))
#include "schemes.def"
#undef SCHEME
    }
    return NAN;
}

double kernel_F3(KernelKind k, double q, double h, double iq)
{
    switch (k) {
#define SCHEME(G, E, N, P) SCHEME_ONLY(G, KERNEL, SCHEME_CASE(E, return P##_F3(q, h, iq)))
#include "schemes.def"
#undef SCHEME
    }
    return NAN;
}

double visc_dt(const Sim *s)
{
    switch (s->sc.visc) {
#define SCHEME(G, E, N, P) SCHEME_ONLY(G, VISCOSITY, SCHEME_CASE(E, return P##_dt(s)))
#include "schemes.def"
#undef SCHEME
    }
    return INFINITY;
}

void boundary_layout(BoundaryKind b, double h, double dx, WallLayout *L)
{
    switch (b) {
#define SCHEME(G, E, N, P) SCHEME_ONLY(G, BOUNDARY, SCHEME_CASE(E, P##_layout(h, dx, L); return))
#include "schemes.def"
#undef SCHEME
    }
    L->ds = dx, L->ldx = 0.0, L->off0 = 0.0, L->layers = 0;
}

void boundary_particle(const Sim *s, double *msph, double *rep)
{
    switch (s->sc.boundary) {
#define SCHEME(G, E, N, P) SCHEME_ONLY(G, BOUNDARY, SCHEME_CASE(E, P##_particle(s, msph, rep); return))
#include "schemes.def"
#undef SCHEME
    }
    *msph = 0.0, *rep = 0.0;
}

WallRhoFn boundary_wall_rho(BoundaryKind b)
{
    switch (b) {
#define SCHEME(G, E, N, P) SCHEME_ONLY(G, BOUNDARY, SCHEME_CASE(E, return P##_evolves() ? P##_rho : NULL))
#include "schemes.def"
#undef SCHEME
    }
    return NULL;
}

void boundary_init(Sim *s)
{
    switch (s->sc.boundary) {
#define SCHEME(G, E, N, P) SCHEME_ONLY(G, BOUNDARY, SCHEME_CASE(E, P##_init(s); return))
#include "schemes.def"
#undef SCHEME
    }
}

double boundary_energy(const Sim *s)
{
    switch (s->sc.boundary) {
#define SCHEME(G, E, N, P) SCHEME_ONLY(G, BOUNDARY, SCHEME_CASE(E, return P##_energy(s)))
#include "schemes.def"
#undef SCHEME
    }
    return 0.0;
}

int boundary_params(const Sim *s, SchemeParam out[SCHEME_MAX_PARAMS])
{
    switch (s->sc.boundary) {
#define SCHEME(G, E, N, P) SCHEME_ONLY(G, BOUNDARY, SCHEME_CASE(E, return P##_params(s, out)))
#include "schemes.def"
#undef SCHEME
    }
    return 0;
}
