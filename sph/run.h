/* run.h: the run driver (run.c) called by main.c. */
#ifndef SPH_RUN_H
#define SPH_RUN_H

typedef struct {
    int threads;      /* OpenMP threads (0: the OpenMP default) */
    int quiet;        /* no progress line */
    int until_steady; /* stop at t_settled (overrides run.until_steady) */
    long max_steps;   /* stop after this many steps (0: no limit) */
} RunOptions;

/* returns the exit status: 0 completed or steady, 1 failed run, 2 bad scene */
int sim_run(const char *scene_path, const RunOptions *opt);

#endif
