/* main.c: command line of the SPH core. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "run.h"

static const char USAGE[] =
    "usage: sph RUN/scene.json [--threads N] [--quiet] [--until-steady] [--max-steps N] [--help]\n"
    "\n"
    "Weakly-compressible SPH (Lodomez et al. 2014 formulation) on a resolved scene (sph/SCENE.md).\n"
    "Outputs go to the directory holding scene.json: series.pvd, snapshots/*.vtp, probes.csv, summary.json,\n"
    "log.txt.\n"
    "  --threads N      OpenMP threads (default: OMP_NUM_THREADS or all cores)\n"
    "  --quiet          no progress line on stderr\n"
    "  --until-steady   stop when the steady rule (run.steady) is met\n"
    "  --max-steps N    stop after N time steps (benchmarks)\n"
    "Exit status: 0 completed or steady, 1 the run failed, 2 bad scene or command line.\n";

static int parse_long(const char *s, long *out)
{
    char *end;
    long v = strtol(s, &end, 10);
    if (*s == '\0' || *end != '\0' || v < 0) return -1;
    *out = v;
    return 0;
}

int main(int argc, char **argv)
{
    RunOptions opt = {0, 0, 0, 0};
    const char *scene = NULL;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        long v;
        if (!strcmp(a, "--help") || !strcmp(a, "-h")) {
            fputs(USAGE, stdout);
            return 0;
        } else if (!strcmp(a, "--quiet")) {
            opt.quiet = 1;
        } else if (!strcmp(a, "--until-steady")) {
            opt.until_steady = 1;
        } else if (!strcmp(a, "--threads") || !strcmp(a, "--max-steps")) {
            if (i + 1 >= argc || parse_long(argv[i + 1], &v) || (v < 1 && !strcmp(a, "--threads"))) {
                fprintf(stderr, "sph: %s needs a positive integer (got %s)\n%s", a, i + 1 < argc ? argv[i + 1] : "nothing",
                        USAGE);
                return 2;
            }
            if (!strcmp(a, "--threads")) opt.threads = (int)v;
            else opt.max_steps = v;
            i++;
        } else if (a[0] == '-') {
            fprintf(stderr, "sph: unknown option %s\n%s", a, USAGE);
            return 2;
        } else if (!scene) {
            scene = a;
        } else {
            fprintf(stderr, "sph: one scene.json only (got %s and %s)\n", scene, a);
            return 2;
        }
    }
    if (!scene) {
        fputs(USAGE, stderr);
        return 2;
    }
    return sim_run(scene, &opt);
}
