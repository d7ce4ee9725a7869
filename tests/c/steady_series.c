/* steady_series.c: the core's steady rule (steady.c) on a series read from a file, for the test that feeds
 * one series to both steady.c and weirlab/settle.py (tests/test_steady_shared.py).
 *   steady_series SERIES W TOL TMIN   SERIES: one "t y" pair per line [s, m]; "nan" for a dry sample
 * Prints "settled t_settled mean std w0 w1" (%.17g; nan when not settled). Exit 2 on bad input. */
#include <stdio.h>
#include <stdlib.h>

#include "sph.h"

int main(int argc, char **argv)
{
    if (argc != 5) {
        fprintf(stderr, "usage: %s SERIES W TOL TMIN\n", argv[0]);
        return 2;
    }
    FILE *f = fopen(argv[1], "r");
    if (!f) {
        perror(argv[1]);
        return 2;
    }
    int n = 0, cap = 1024;
    double *t = malloc(sizeof(double) * (size_t)cap), *y = malloc(sizeof(double) * (size_t)cap);
    double a, b;
    while (t && y && fscanf(f, "%lf %lf", &a, &b) == 2) {
        if (n == cap) {
            cap *= 2;
            t = realloc(t, sizeof(double) * (size_t)cap);
            y = realloc(y, sizeof(double) * (size_t)cap);
            if (!t || !y) break;
        }
        t[n] = a, y[n] = b, n++;
    }
    int bad = !feof(f) || !t || !y;
    fclose(f);
    if (bad) {
        fprintf(stderr, "%s: not a list of \"t y\" pairs (read %d)\n", argv[1], n);
        return 2;
    }
    SteadyResult r;
    steady_check(t, y, n, atof(argv[2]), atof(argv[3]), atof(argv[4]), &r);
    printf("%d %.17g %.17g %.17g %.17g %.17g\n", r.settled, r.t_settled, r.mean, r.std, r.w0, r.w1);
    free(t), free(y);
    return 0;
}
