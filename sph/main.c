/* main.c: command line of the SPH core. Every value is checked here, once; a bad one exits with status 2. */
#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "run.h"

static const char USAGE[] =
    "usage: sph RUN/scene.json [--threads N] [--quiet] [--until-steady | --past-steady] [--max-steps N]\n"
    "           [--resume] [--checkpoint-every MIN] [--checkpoint-steps N] [--max-particles N] [--help]\n"
    "\n"
    "Weakly-compressible SPH (Lodomez et al. 2014 formulation) on a resolved scene (sph/SCENE.md).\n"
    "Outputs go to the directory holding scene.json: series.pvd, snapshots/*.vtp, probes.csv, summary.json,\n"
    "log.txt, checkpoint.bin.\n"
    "  --threads N            OpenMP threads, 1..1024 (default: OMP_NUM_THREADS or all cores)\n"
    "  --quiet                no progress line on stderr\n"
    "  --until-steady         stop when the steady rule (run.steady) is met\n"
    "  --past-steady          run on to run.t_end after the steady rule is met (summary.json still records\n"
    "                         where it was met; with --resume: a settled run continued, to see it stay)\n"
    "  --max-steps N          stop after N time steps in all (benchmarks)\n"
    "  --resume               continue the run from RUN/checkpoint.bin (same scene.json; probes.csv is cut\n"
    "                         back to the checkpoint's rows and appended to)\n"
    "  --checkpoint-every MIN write RUN/checkpoint.bin every MIN wall-clock minutes (default 10; 0: only at\n"
    "                         SIGINT/SIGTERM)\n"
    "  --checkpoint-steps N   also write it every N time steps and at the end of the run (tests)\n"
    "  --max-particles N      refuse a scene that needs more than N particles (default: what memory holds)\n"
    "SIGINT or SIGTERM: the current step is finished, checkpoint.bin, the last snapshot and summary.json\n"
    "(status \"interrupted\") are written, exit status 3; a second signal kills at once.\n"
    "Exit status: 0 completed or steady, 1 the run failed (numerics or a write error: summary.json failure),\n"
    "2 bad scene, checkpoint or command line, 3 interrupted by SIGINT or SIGTERM.\n";

/* a whole decimal integer in [lo, hi], nothing else */
static int parse_long(const char *s, long lo, long hi, long *out)
{
    char *end;
    errno = 0;
    long v = strtol(s, &end, 10);
    if (*s == '\0' || *end != '\0' || errno == ERANGE || v < lo || v > hi) return -1;
    *out = v;
    return 0;
}

int main(int argc, char **argv)
{
    RunOptions opt = {0, 0, 0, 0, 0, 10.0, 0, 0};
    const char *scene = NULL;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        const char *val = i + 1 < argc ? argv[i + 1] : NULL;
        long v;
        if (!strcmp(a, "--help") || !strcmp(a, "-h")) {
            fputs(USAGE, stdout);
            return 0;
        } else if (!strcmp(a, "--quiet")) {
            opt.quiet = 1;
        } else if (!strcmp(a, "--until-steady") || !strcmp(a, "--past-steady")) {
            const int want = !strcmp(a, "--until-steady") ? 1 : -1;
            if (opt.until_steady == -want) {
                fprintf(stderr, "sph: --until-steady and --past-steady: give one of them\n%s", USAGE);
                return 2;
            }
            opt.until_steady = want;
        } else if (!strcmp(a, "--resume")) {
            opt.resume = 1;
        } else if (!strcmp(a, "--threads")) {
            if (!val || parse_long(val, 1, SPH_MAX_THREADS, &v)) {
                fprintf(stderr, "sph: --threads: must be an integer in [1, %d] (got %s)\n%s", SPH_MAX_THREADS,
                        val ? val : "nothing", USAGE);
                return 2;
            }
            opt.threads = (int)v, i++;
        } else if (!strcmp(a, "--max-steps") || !strcmp(a, "--checkpoint-steps") || !strcmp(a, "--max-particles")) {
            if (!val || parse_long(val, 1, LONG_MAX, &v)) {
                fprintf(stderr, "sph: %s: must be a positive integer (got %s)\n%s", a, val ? val : "nothing", USAGE);
                return 2;
            }
            if (!strcmp(a, "--max-steps")) opt.max_steps = v;
            else if (!strcmp(a, "--checkpoint-steps")) opt.checkpoint_steps = v;
            else opt.max_particles = v;
            i++;
        } else if (!strcmp(a, "--checkpoint-every")) {
            char *end = NULL;
            double m = val ? strtod(val, &end) : NAN;
            if (!val || end == val || *end != '\0' || !isfinite(m) || m < 0 || m > 1e6) {
                fprintf(stderr, "sph: --checkpoint-every: must be a number of minutes in [0, 1e6] (got %s)\n%s",
                        val ? val : "nothing", USAGE);
                return 2;
            }
            opt.checkpoint_every = m, i++;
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
