/* schemes.c: scene names -> scheme enums, and run-time kernel access. */
#include <string.h>
#include <stdio.h>

#include "schemes.h"
#include "kernel_cubic_spline.h"
#include "kernel_wendland_c2.h"

const SchemeName KERNEL_NAMES[] = {{"cubic_spline", KERNEL_CUBIC_SPLINE}, {"wendland_c2", KERNEL_WENDLAND_C2},
                                   {NULL, -1}};
const SchemeName VISC_NAMES[] = {{"artificial", VISC_ARTIFICIAL}, {"laminar", VISC_LAMINAR}, {NULL, -1}};
const SchemeName BOUNDARY_NAMES[] = {{"repulsive", BOUNDARY_REPULSIVE}, {"dynamic", BOUNDARY_DYNAMIC},
                                     {NULL, -1}};
const SchemeName DENSITY_NAMES[] = {{"continuity", DENSITY_CONTINUITY}, {"delta", DENSITY_DELTA}, {NULL, -1}};
const SchemeName INTEGRATOR_NAMES[] = {{"rk2", INTEGRATOR_RK2}, {"symplectic", INTEGRATOR_SYMPLECTIC},
                                       {NULL, -1}};
const SchemeName SMOOTHING_NAMES[] = {{"constant", SMOOTHING_CONSTANT}, {NULL, -1}};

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

double kernel_W(KernelKind k, double q, double h)
{
    return k == KERNEL_WENDLAND_C2 ? wendland_W(q, h) : cubic_W(q, h);
}

double kernel_F(KernelKind k, double q, double h)
{
    return k == KERNEL_WENDLAND_C2 ? wendland_F(q, h) : cubic_F(q, h);
}
