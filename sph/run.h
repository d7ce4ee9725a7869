/* run.h: the run driver (run.c) called by main.c. */
#ifndef SPH_RUN_H
#define SPH_RUN_H

#define SPH_EXIT_INTERRUPTED 3 /* SIGINT or SIGTERM: checkpoint, last snapshot and summary.json written */
#define SPH_MAX_THREADS 1024   /* OpenMP threads (libgomp gives each a stack) */

typedef struct {
    int threads;             /* OpenMP threads (0: the OpenMP default) */
    int quiet;               /* no progress line */
    int until_steady;        /* 1: stop at t_settled, -1: run on to t_end past it (either overrides
                              * run.until_steady), 0: as the scene says */
    long max_steps;          /* stop after this many steps (0: no limit) */
    int resume;              /* continue from RUN/checkpoint.bin */
    double checkpoint_every; /* checkpoint every this many wall-clock minutes (0: only at SIGINT / SIGTERM,
                              * < 0: never) */
    long checkpoint_steps;   /* also every this many steps (0: off; tests) */
    long max_particles;      /* refuse scenes needing more (0: the memory decides, limits.c) */
} RunOptions;

/* returns the exit status: 0 completed or steady, 1 failed run, 2 bad scene or command line,
 * SPH_EXIT_INTERRUPTED interrupted */
int sim_run(const char *scene_path, const RunOptions *opt);

#endif
