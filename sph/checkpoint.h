/* checkpoint.h: the state of a run that is not in Sim (run.c's loop), and the binary checkpoint of both
 * (checkpoint.c; format in sph/SCENE.md, "Checkpoint and restart"). */
#ifndef SPH_CHECKPOINT_H
#define SPH_CHECKPOINT_H

#include <stdint.h>

#include "sph.h"

#define CKPT_MAGIC "WLSPHCK\n"
#define CKPT_VERSION 3
#define CKPT_NAME "checkpoint.bin"

typedef struct {
    double *t, *y;
    int n, cap;
} Series;

typedef struct {
    double *snapt;         /* times of the snapshots written (series.pvd) */
    int nsnap, snapcap;
    Series ser;            /* the steady probe's series (steady rule) */
    SteadyResult st;
    double next_snap, next_probe; /* [s] */
    long last_snap_step;
    int counts0[3];        /* fluid, boundary, buffer particles at t = 0 */
    int64_t probes_bytes;  /* length of probes.csv with every row written so far */
    double wall, cpu;      /* wall and CPU seconds of the run so far (all its segments) */
    int resumed;           /* times this run was resumed */
    long resumed_step;     /* step of the checkpoint the current segment started from (-1: none) */
    char commit[128];      /* not checkpointed: the source commit this segment ran (git), read at its start */
    int dirty;             /* not checkpointed: 1 where tracked files differed from it then, 0 clean, -1 unknown */
} RunState;

void series_push(Series *s, double t, double y);

/* FNV-1a 64 of a file's bytes; 0 and errno on a read error */
uint64_t file_hash(const char *path);

/* write DIR/checkpoint.bin atomically (tmp, fsync, rename, fsync the directory): 0, or -1 with errno and
 * the path that failed in path_out */
int checkpoint_write(const char *dir, const Sim *s, const RunState *rs, uint64_t scene_hash, char *path_out,
                     int path_len);

/* restore Sim and RunState from DIR/checkpoint.bin after sim_setup on the same scene: 0, or 2 with a
 * message "DIR/checkpoint.bin: problem" in err (missing, truncated, corrupt, another version or scene) */
int checkpoint_read(const char *dir, Sim *s, RunState *rs, uint64_t scene_hash, char *err, int errlen);

#endif
