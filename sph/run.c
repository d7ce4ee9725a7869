/* run.c: the run driver: set-up, time loop, probes, snapshots, steady rule, failure handling, summary. */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <fcntl.h>
#include <signal.h>
#include <limits.h>
#include <math.h>
#include <omp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include <cjson/cJSON.h>

#include "checkpoint.h"
#include "run.h"
#include "sph.h"

/* the commit of the repository the core was built in (build/sph -> its root) and whether its tracked files
 * differ from it, read when a run (or a resumed segment) starts: a summary names the source that ran, not
 * the one checked out when the run ended */
static void git_commit(char *out, int len, int *dirty)
{
    snprintf(out, (size_t)len, "unknown");
    *dirty = -1;
    char exe[PATH_MAX];
    ssize_t k = readlink("/proc/self/exe", exe, sizeof exe - 1);
    if (k <= 0) return;
    exe[k] = '\0';
    for (int up = 0; up < 2; up++) { /* build/sph -> repository root */
        char *slash = strrchr(exe, '/');
        if (!slash) return;
        *slash = '\0';
    }
    if (strchr(exe, '\'')) return;
    char cmd[PATH_MAX + 96];
    snprintf(cmd, sizeof cmd, "git -C '%s' rev-parse HEAD 2>/dev/null", exe);
    FILE *p = popen(cmd, "r");
    if (!p) return;
    char buf[120] = "";
    if (fgets(buf, sizeof buf, p)) {
        buf[strcspn(buf, "\r\n")] = '\0';
        if (strlen(buf) >= 7) snprintf(out, (size_t)len, "%s", buf);
    }
    pclose(p);
    if (!strcmp(out, "unknown")) return;
    snprintf(cmd, sizeof cmd, "git -C '%s' status --porcelain --untracked-files=no 2>/dev/null", exe);
    if (!(p = popen(cmd, "r"))) return;
    const int c = fgetc(p); /* any output: a tracked file differs from the commit */
    while (c != EOF && fgetc(p) != EOF) {
    }
    if (pclose(p) == 0) *dirty = c != EOF;
}

static void fmt_eta(double sec, char *buf, int len)
{
    if (!isfinite(sec) || sec < 0) snprintf(buf, (size_t)len, "?");
    else if (sec < 120) snprintf(buf, (size_t)len, "%.0f s", sec);
    else if (sec < 7200) snprintf(buf, (size_t)len, "%.1f min", sec / 60);
    else snprintf(buf, (size_t)len, "%.1f h", sec / 3600);
}

static void add_scene_params(cJSON *o, const Sim *s)
{
    const Scene *sc = &s->sc;
    cJSON *ph = cJSON_AddObjectToObject(o, "physics");
    cJSON_AddNumberToObject(ph, "rho0", sc->rho0);
    cJSON *g = cJSON_AddArrayToObject(ph, "gravity");
    cJSON_AddItemToArray(g, cJSON_CreateNumber(sc->g[0]));
    cJSON_AddItemToArray(g, cJSON_CreateNumber(sc->g[1]));
    cJSON_AddNumberToObject(ph, "gamma", sc->gamma);
    cJSON_AddNumberToObject(ph, "c0", s->c0);
    cJSON_AddStringToObject(ph, "c0_rule", s->c0_rule);
    cJSON_AddNumberToObject(ph, "c0_vmax", sc->c0_vmax);
    cJSON_AddNumberToObject(ph, "B", s->B);
    cJSON_AddNumberToObject(ph, "nu", sc->nu);
    cJSON *nm = cJSON_AddObjectToObject(o, "numerics");
    cJSON_AddStringToObject(nm, "preset", sc->preset);
    cJSON_AddNumberToObject(nm, "dx", sc->dx);
    cJSON_AddNumberToObject(nm, "h_over_dx", sc->h_over_dx);
    cJSON_AddNumberToObject(nm, "h", s->h);
    cJSON_AddNumberToObject(nm, "mass", s->mass);
    if (s->varh) { /* refine.c: the fine level */
        cJSON_AddNumberToObject(nm, "dx_fine", s->dx_fine);
        cJSON_AddNumberToObject(nm, "refine_band", s->hmap.W); /* the graded band's width [m] */
        cJSON_AddNumberToObject(nm, "h_fine", s->h_min);
        cJSON_AddNumberToObject(nm, "mass_fine", s->mass_fine);
        cJSON *rb = cJSON_AddArrayToObject(nm, "refine");
        for (int k = 0; k < sc->nrefine; k++) {
            cJSON *b = cJSON_CreateObject();
            cJSON_AddStringToObject(b, "name", sc->refine[k].name);
            cJSON *v = cJSON_AddArrayToObject(b, "box");
            for (int q = 0; q < 4; q++) cJSON_AddItemToArray(v, cJSON_CreateNumber(sc->refine[k].box[q]));
            cJSON_AddItemToArray(rb, b);
        }
    }
    cJSON_AddNumberToObject(nm, "cfl", sc->cfl);
    cJSON_AddStringToObject(nm, "kernel", scheme_name(KERNEL_NAMES, sc->kernel));
    cJSON_AddStringToObject(nm, "viscosity", scheme_name(VISC_NAMES, sc->visc));
    cJSON_AddNumberToObject(nm, "alpha", sc->alpha);
    cJSON_AddNumberToObject(nm, "beta", sc->beta);
    cJSON_AddStringToObject(nm, "boundary", scheme_name(BOUNDARY_NAMES, sc->boundary));
    SchemeParam bp[SCHEME_MAX_PARAMS]; /* the boundary treatment's own parameters */
    const int nbp = boundary_params(s, bp);
    for (int k = 0; k < nbp; k++) cJSON_AddNumberToObject(nm, bp[k].name, bp[k].value);
    cJSON_AddStringToObject(nm, "density", scheme_name(DENSITY_NAMES, sc->density));
    cJSON_AddNumberToObject(nm, "delta", sc->delta);
    cJSON_AddNumberToObject(nm, "wall_contact", sc->wall_contact);
    cJSON_AddStringToObject(nm, "integrator", scheme_name(INTEGRATOR_NAMES, sc->integrator));
    cJSON_AddStringToObject(nm, "smoothing_length", scheme_name(SMOOTHING_NAMES, sc->smoothing));
    cJSON *rn = cJSON_AddObjectToObject(o, "run");
    cJSON_AddNumberToObject(rn, "t_end", sc->t_end);
    cJSON_AddNumberToObject(rn, "snapshot_interval", sc->snapshot_interval);
    cJSON_AddNumberToObject(rn, "probe_interval", sc->probe_interval);
    cJSON_AddBoolToObject(rn, "until_steady", sc->until_steady);
    cJSON *ck = cJSON_AddObjectToObject(o, "checks");
    cJSON_AddNumberToObject(ck, "energy_gain", sc->chk_energy);
    cJSON_AddNumberToObject(ck, "mach", sc->chk_mach);
    cJSON_AddNumberToObject(ck, "density_error", sc->chk_density);
}

/* what to change, by the kind of failure */
static const char *fail_hint(FailKind k)
{
    switch (k) {
    case FAIL_WALL:
        return "the wall did not hold the fluid: reduce numerics.cfl, raise physics.c0 (a faster sound speed "
               "stiffens the wall) or refine numerics.dx (thin walls and sharp corners need several particles "
               "across the flow beside them); repulsive walls hold thin plates less well than "
               "numerics.boundary = \"dynamic\"";
    case FAIL_ENERGY:
        return "energy cannot be created in a closed scene: the time integration is unstable; reduce numerics.cfl "
               "(stable <= 0.4, README \"Stable operating envelope\") or add dissipation (numerics.alpha >= 0.01 "
               "or numerics.density = \"delta\")";
    case FAIL_MACH:
        return "the flow is faster than the model's speed of sound: raise physics.c0 to at least 10 times the "
               "largest speed (or set physics.c0_vmax), or check the initial and inflow velocities";
    case FAIL_IO:
        return "a write failed (full disk, quota, file size limit or I/O error): free space or write the run "
               "elsewhere; every output written before is complete (probes.csv up to its last full row)";
    default:
        return "non-finite position, velocity or density, or a time step driven to zero: reduce numerics.cfl "
               "or raise physics.c0 (or physics.c0_vmax), check the scene for overlapping particles";
    }
}

static const char *FAIL_NAMES[] = {"none", "non_finite", "wall_crossing", "energy_growth", "mach", "io_error"};

static int write_summary(const char *dir, const Sim *s, const char *status, const SteadyResult *st,
                         const char *steady_probe, double wall, double cpu, const RunState *rs, int sig,
                         char *path, size_t path_len)
{
    const int *counts0 = rs->counts0;
    cJSON *o = cJSON_CreateObject();
    cJSON_AddStringToObject(o, "format", "weirlab-sph-summary/1");
    cJSON_AddStringToObject(o, "name", s->sc.name);
    cJSON_AddStringToObject(o, "source", s->sc.source);
    cJSON_AddStringToObject(o, "status", status);
    add_scene_params(o, s);
    int nf = 0, nb = 0, nbuf = 0;
    for (int i = 0; i < s->P.n; i++) {
        nf += s->P.kind[i] == KIND_FLUID;
        nb += s->P.kind[i] == KIND_BOUNDARY;
        nbuf += s->P.kind[i] == KIND_BUFFER;
    }
    cJSON *pc = cJSON_AddObjectToObject(o, "particles");
    cJSON_AddNumberToObject(pc, "fluid_initial", counts0[0]);
    cJSON_AddNumberToObject(pc, "fluid_final", nf);
    cJSON_AddNumberToObject(pc, "boundary", nb);
    cJSON_AddNumberToObject(pc, "buffer", nbuf);
    cJSON_AddNumberToObject(pc, "injected", (double)s->n_injected);
    cJSON_AddNumberToObject(pc, "removed", (double)s->n_removed);
    cJSON_AddNumberToObject(pc, "lost", (double)s->n_lost);
    cJSON_AddNumberToObject(pc, "crossed_wall", (double)s->n_crossed);
    /* refine.c: each split adds three fluid particles (fluid_final = fluid_initial + injected + 3 split
     * - removed - lost) */
    cJSON_AddNumberToObject(pc, "split", (double)s->n_split);
    if (s->varh) { /* fine fluid particles outside every box: never merged back, they carry two levels there */
        int stray = 0;
        for (int i = 0; i < s->P.n; i++)
            stray += s->P.kind[i] == KIND_FLUID && sph_fine(s, i) && !refine_inside(&s->sc, s->P.x[i], s->P.y[i]);
        cJSON_AddNumberToObject(pc, "fine_outside_boxes", stray);
    }
    cJSON_AddNumberToObject(o, "steps", (double)s->step);
    cJSON_AddNumberToObject(o, "cell_builds", (double)s->cell_builds);
    cJSON_AddNumberToObject(o, "t", s->t);
    cJSON_AddNumberToObject(o, "dt_min", s->dt_min);
    cJSON_AddNumberToObject(o, "dt_max", s->dt_max);
    cJSON_AddNumberToObject(o, "wall_time_s", wall);
    cJSON_AddNumberToObject(o, "particle_steps", s->particle_steps);
    cJSON_AddNumberToObject(o, "particle_steps_per_s", wall > 0 ? s->particle_steps / wall : 0.0);
    /* CPU time of the time loop, all threads: on a shared machine wall/cpu shows how much of it we had */
    cJSON_AddNumberToObject(o, "cpu_time_s", cpu);
    cJSON_AddNumberToObject(o, "particle_steps_per_cpu_s", cpu > 0 ? s->particle_steps / cpu : 0.0);
    cJSON_AddNumberToObject(o, "threads", s->threads);
    cJSON_AddStringToObject(o, "git_commit", rs->commit);
    if (rs->dirty >= 0) cJSON_AddBoolToObject(o, "git_dirty", rs->dirty);
    cJSON *sj = cJSON_AddObjectToObject(o, "steady");
    cJSON_AddStringToObject(sj, "probe", steady_probe);
    cJSON_AddBoolToObject(sj, "settled", st->settled);
    if (st->settled) {
        cJSON_AddNumberToObject(sj, "t_settled", st->t_settled);
        cJSON *w = cJSON_AddArrayToObject(sj, "window");
        cJSON_AddItemToArray(w, cJSON_CreateNumber(st->w0));
        cJSON_AddItemToArray(w, cJSON_CreateNumber(st->w1));
        cJSON_AddNumberToObject(sj, "mean", st->mean);
        cJSON_AddNumberToObject(sj, "std", st->std);
    } else {
        cJSON_AddNullToObject(sj, "t_settled");
        cJSON_AddNullToObject(sj, "window");
        cJSON_AddNullToObject(sj, "mean");
        cJSON_AddNullToObject(sj, "std");
    }
    /* the health checks' peaks (health.c) */
    cJSON *hj = cJSON_AddObjectToObject(o, "health");
    cJSON_AddNumberToObject(hj, "rho_err_max", s->rho_err_max);
    cJSON_AddNumberToObject(hj, "t_rho_err_max", s->t_rho_err_max);
    cJSON_AddNumberToObject(hj, "mach_max", s->mach_max);
    cJSON_AddNumberToObject(hj, "t_mach_max", s->t_mach_max);
    cJSON_AddBoolToObject(hj, "energy_check", s->energy_on);
    if (s->energy_on) {
        cJSON_AddNumberToObject(hj, "energy_ref", s->Eref);
        cJSON_AddNumberToObject(hj, "energy_gain_max", s->gain_max);
    } else {
        cJSON_AddStringToObject(hj, "energy_check_off", "the scene has inlets or outlets (open system)");
    }
    cJSON *wj = cJSON_AddArrayToObject(hj, "warnings");
    if (s->warned_density) cJSON_AddItemToArray(wj, cJSON_CreateString(s->warning));
    if (strcmp(status, "failed") == 0) {
        const int fail_index = s->fail.index;
        cJSON *f = cJSON_AddObjectToObject(o, "failure");
        cJSON_AddStringToObject(f, "kind", FAIL_NAMES[s->fail.kind]);
        cJSON_AddStringToObject(f, "what", s->fail.what);
        cJSON_AddNumberToObject(f, "step", (double)s->step);
        cJSON_AddNumberToObject(f, "time", s->t);
        if (fail_index >= 0 && fail_index < s->P.n) {
            cJSON_AddNumberToObject(f, "particle", (double)s->P.id[fail_index]);
            /* where it was: its current position if finite, else the start of the failed step, else null */
            const int i = fail_index;
            const int cur = isfinite(s->P.x[i]) && isfinite(s->P.y[i]);
            const int old = isfinite(s->P.x0[i]) && isfinite(s->P.y0[i]) && s->step > 0;
            if (cur || old) {
                cJSON_AddNumberToObject(f, "x", cur ? s->P.x[i] : s->P.x0[i]);
                cJSON_AddNumberToObject(f, "y", cur ? s->P.y[i] : s->P.y0[i]);
            } else {
                cJSON_AddNullToObject(f, "x");
                cJSON_AddNullToObject(f, "y");
            }
        } else {
            cJSON_AddNullToObject(f, "particle");
        }
        if (s->fail.kind == FAIL_IO) cJSON_AddStringToObject(f, "path", s->fail.path);
        cJSON_AddStringToObject(f, "hint", fail_hint(s->fail.kind));
    }
    if (strcmp(status, "interrupted") == 0) {
        cJSON *in = cJSON_AddObjectToObject(o, "interrupted");
        cJSON_AddStringToObject(in, "signal", sig == SIGINT ? "SIGINT" : "SIGTERM");
        cJSON_AddNumberToObject(in, "step", (double)s->step);
        cJSON_AddNumberToObject(in, "time", s->t);
        cJSON_AddStringToObject(in, "checkpoint", CKPT_NAME);
    }
    if (rs->resumed) {
        cJSON *re = cJSON_AddObjectToObject(o, "resumed");
        cJSON_AddNumberToObject(re, "times", rs->resumed);
        cJSON_AddNumberToObject(re, "from_step", (double)rs->resumed_step);
    }
    char *txt = cJSON_Print(o);
    cJSON_Delete(o);
    snprintf(path, path_len, "%s/summary.json", dir);
    int rc = -1;
    if (txt) {
        const size_t n = strlen(txt);
        char *buf = sph_alloc(n + 2, "summary.json");
        memcpy(buf, txt, n);
        buf[n] = '\n';
        rc = write_file_atomic(path, buf, n + 1); /* tmp, fsync, rename: never a partial summary.json */
        free(buf);
    }
    free(txt);
    return rc;
}

/* SIGINT and SIGTERM set this; the time loop finishes its step, writes a checkpoint, the last snapshot and
 * summary.json ("interrupted") and exits with SPH_EXIT_INTERRUPTED. SA_RESETHAND: a second signal kills. */
static volatile sig_atomic_t g_signal = 0;

static void on_signal(int sig)
{
    g_signal = sig;
}

static void install_signals(void)
{
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    sa.sa_flags = SA_RESTART | SA_RESETHAND;
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
    /* a file over RLIMIT_FSIZE or a closed stdout must fail the write (EFBIG, EPIPE), not kill the core */
    signal(SIGXFSZ, SIG_IGN);
    signal(SIGPIPE, SIG_IGN);
}

/* stop the run for a write that failed: failure kind io_error with the path (errno e) */
static void io_fail(Sim *s, const char *path, int e)
{
    s->fail.kind = FAIL_IO;
    s->fail.index = -1;
    snprintf(s->fail.path, sizeof s->fail.path, "%s", path);
    snprintf(s->fail.what, sizeof s->fail.what, "cannot write %.300s: %s", path, strerror(e ? e : EIO));
}

/* one probes.csv row (or the header) written and flushed in full, else the file is cut back to its last
 * complete row and -1 returned (errno kept) */
static int csv_put(FILE *pf, const char *row, size_t n, int64_t *bytes)
{
    errno = 0;
    if (fwrite(row, 1, n, pf) == n && fflush(pf) == 0) {
        *bytes += (int64_t)n;
        return 0;
    }
    const int e = errno ? errno : EIO;
    clearerr(pf);
    if (ftruncate(fileno(pf), (off_t)*bytes) == 0) fseek(pf, 0, SEEK_END);
    errno = e;
    return -1;
}

/* the run; every early return leaves its allocations and open files to sim_run (no leak on any path) */
/* the next snapshot of the current state and the series.pvd that lists it; on a write error the failure
 * (io_error, with the path) is set and -1 returned */
static int write_snapshot(const char *dir, Sim *s, RunState *rsp, char *path, size_t len)
{
    if (rsp->nsnap == rsp->snapcap)
        rsp->snapcap *= 2, rsp->snapt = sph_realloc(rsp->snapt, sizeof(double) * (size_t)rsp->snapcap, "the snapshot list");
    snprintf(path, len, "%s/snapshots/particles_%06d.vtp", dir, rsp->nsnap);
    if (write_vtp(s, path) != 0) {
        io_fail(s, path, errno);
        return -1;
    }
    rsp->snapt[rsp->nsnap++] = s->t;
    if (write_pvd(dir, rsp->snapt, rsp->nsnap) != 0) {
        snprintf(path, len, "%s/series.pvd", dir);
        io_fail(s, path, errno);
        return -1;
    }
    return 0;
}

static int run(const char *scene_path, const RunOptions *opt, Sim *s, RunState *rsp, FILE **pfp)
{
    char err[2048];
    /* the outputs are named from the scene's directory: a path too long for them is refused, never cut */
    const size_t plen = strlen(scene_path);
    if (plen + 64 > SPH_MAX_PATH) {
        fprintf(stderr, "sph: %.60s...: the scene path is too long (%zu bytes, at most %d)\n", scene_path, plen,
                SPH_MAX_PATH - 64);
        return 2;
    }
    if (scene_load(scene_path, &s->sc, err, sizeof err)) {
        fprintf(stderr, "%s\n", err);
        return 2;
    }
    if (opt->until_steady) s->sc.until_steady = opt->until_steady > 0;
    if (s->sc.until_steady) {
        int found = 0;
        for (int i = 0; i < s->sc.nprobes; i++) found |= strcmp(s->sc.probes[i].name, s->sc.steady_probe) == 0;
        if (!found) {
            fprintf(stderr, "scene.json: run.steady.probe: names no probe in probes (got \"%s\")\n", s->sc.steady_probe);
            return 2;
        }
    }
    if (opt->threads > 0) omp_set_num_threads(opt->threads);
    s->threads = omp_get_max_threads();
    if (s->threads > SPH_MAX_THREADS) {
        fprintf(stderr, "sph: OMP_NUM_THREADS: at most %d threads (got %d)\n", SPH_MAX_THREADS, s->threads);
        return 2;
    }
    /* size limits before anything is allocated or written */
    const LimitOptions lo = {opt->max_particles, 0.0};
    if (limits_check(&s->sc, &lo, err, sizeof err)) {
        fprintf(stderr, "%s\n", err);
        return 2;
    }
    /* output directory: the one holding scene.json */
    char dir[SPH_MAX_PATH];
    snprintf(dir, sizeof dir, "%s", scene_path);
    char *sl = strrchr(dir, '/');
    if (sl) *(sl == dir ? sl + 1 : sl) = '\0';
    else snprintf(dir, sizeof dir, ".");
    const uint64_t scene_hash = file_hash(scene_path);
    char path[SPH_MAX_PATH + 64];
    int64_t ck_probes_bytes = 0;
    if (opt->resume) { /* the checkpoint must exist and be ours before anything is touched */
        snprintf(path, sizeof path, "%s/%s", dir, CKPT_NAME);
        if (access(path, R_OK) != 0) {
            fprintf(stderr, "%s: cannot open (%s): nothing to resume\n", path, strerror(errno));
            return 2;
        }
        snprintf(path, sizeof path, "%s/probes.csv", dir);
        if (access(path, R_OK | W_OK) != 0) {
            fprintf(stderr, "%s: cannot open (%s): a resumed run appends to it\n", path, strerror(errno));
            return 2;
        }
    }
    install_signals();
    snprintf(path, sizeof path, "%s/snapshots", dir);
    if (mkdir(path, 0777) != 0 && errno != EEXIST) {
        fprintf(stderr, "%s: cannot create (%s)\n", path, strerror(errno));
        return 1;
    }
    char logpath[SPH_MAX_PATH + 64];
    snprintf(logpath, sizeof logpath, "%s/log.txt", dir);
    s->log = fopen(logpath, opt->resume ? "a" : "w");
    if (!s->log) {
        fprintf(stderr, "%s: cannot write (%s)\n", logpath, strerror(errno));
        return 1;
    }

    particles_alloc(&s->P, 1024);
    particles_alloc(&s->S, 1024);
    if (sim_setup(s, err, sizeof err) || limits_check_overlap(s, err, sizeof err)) {
        fprintf(stderr, "%s\n", err);
        if (s->log) fprintf(s->log, "%s\n", err);
        return 2;
    }
    rsp->snapcap = 64;
    rsp->snapt = sph_alloc(sizeof(double) * (size_t)rsp->snapcap, "the snapshot list");
    rsp->st = (SteadyResult){0, NAN, NAN, NAN, NAN, NAN};
    rsp->last_snap_step = -1;
    rsp->resumed_step = -1;
    git_commit(rsp->commit, (int)sizeof rsp->commit, &rsp->dirty);
    for (int i = 0; i < s->P.n; i++)
        rsp->counts0[s->P.kind[i] == KIND_FLUID ? 0 : (s->P.kind[i] == KIND_BOUNDARY ? 1 : 2)]++;
    const Scene *sc = &s->sc;
    if (opt->resume) {
        if (checkpoint_read(dir, s, rsp, scene_hash, err, sizeof err)) {
            fprintf(stderr, "%s\n", err);
            if (s->log) fprintf(s->log, "%s\n", err);
            return 2;
        }
        ck_probes_bytes = rsp->probes_bytes;
        logmsg(s, "sph: resumed %s at step %ld, t = %.9g s, from %s/%s (resume %d)\n", sc->name, s->step, s->t, dir,
               CKPT_NAME, rsp->resumed);
    } else {
        logmsg(s, "sph: %s (%s): %d fluid, %d boundary, %d buffer particles; dx = %g m, h = %g m, c0 = %g m/s (%s)\n",
               sc->name, sc->source, rsp->counts0[0], rsp->counts0[1], rsp->counts0[2], sc->dx, s->h, s->c0, s->c0_rule);
        logmsg(s, "sph: kernel %s, viscosity %s (alpha %g, beta %g, nu %g), boundary %s, density %s, integrator %s, "
                  "%d threads\n",
               scheme_name(KERNEL_NAMES, sc->kernel), scheme_name(VISC_NAMES, sc->visc), sc->alpha, sc->beta, sc->nu,
               scheme_name(BOUNDARY_NAMES, sc->boundary), scheme_name(DENSITY_NAMES, sc->density),
               scheme_name(INTEGRATOR_NAMES, sc->integrator), s->threads);
        for (int k = 0; k < sc->nrefine && s->varh; k++) /* refine.c: the boxes as the core uses them */
            logmsg(s, "sph: refinement box \"%s\" [%g, %g, %g, %g] m (its edges on the coarse lattice), dx = %g m "
                      "inside\n", sc->refine[k].name, sc->refine[k].box[0], sc->refine[k].box[1],
                   sc->refine[k].box[2], sc->refine[k].box[3], s->dx_fine);
    }

    char csvpath[SPH_MAX_PATH + 64];
    snprintf(csvpath, sizeof csvpath, "%s/probes.csv", dir);
    int steady_idx = -1;
    for (int i = 0; i < sc->nprobes; i++)
        if (strcmp(sc->probes[i].name, sc->steady_probe) == 0) steady_idx = i;
    FILE *pf = NULL; /* *pfp: closed by the caller on an early return */
    /* a row is at most 11 numbers and 16 probes of 24 characters each */
    char row[64 * (11 + SPH_MAX_PROBES) + SPH_MAX_NAME * SPH_MAX_PROBES];
    int io_failed = 0;
    if (opt->resume) {
        /* probes.csv continues from the rows the checkpoint had: later ones (from after the checkpoint, or
         * the interrupted run's last row) are cut, so no row is doubled */
        pf = *pfp = fopen(csvpath, "r+b");
        struct stat st;
        if (!pf || fstat(fileno(pf), &st) != 0) {
            fprintf(stderr, "%s: cannot open (%s)\n", csvpath, strerror(errno));
            return 2;
        }
        if ((int64_t)st.st_size < ck_probes_bytes) {
            fprintf(stderr, "%s: shorter (%lld bytes) than when the checkpoint was written (%lld bytes): cannot "
                    "resume without losing rows\n", csvpath, (long long)st.st_size, (long long)ck_probes_bytes);
            return 2;
        }
        if (ftruncate(fileno(pf), (off_t)ck_probes_bytes) != 0 || fseek(pf, 0, SEEK_END) != 0) {
            io_fail(s, csvpath, errno);
            io_failed = 1;
        }
        rsp->probes_bytes = ck_probes_bytes;
        /* the snapshot list as it was at the checkpoint (later snapshot files are overwritten as the run goes) */
        snprintf(path, sizeof path, "%s/series.pvd", dir);
        if (!io_failed && write_pvd(dir, rsp->snapt, rsp->nsnap) != 0) io_fail(s, path, errno), io_failed = 1;
    } else {
        pf = *pfp = fopen(csvpath, "w");
        if (!pf) {
            fprintf(stderr, "%s: cannot write (%s)\n", csvpath, strerror(errno));
            return 1;
        }
        int k = snprintf(row, sizeof row, "t,step,dt,n_fluid,n_injected,n_removed,n_lost,ekin,vmax,rho_err,energy");
        for (int i = 0; i < sc->nprobes; i++) k += snprintf(row + k, sizeof row - (size_t)k, ",%s", sc->probes[i].name);
        k += snprintf(row + k, sizeof row - (size_t)k, "\n");
        if (csv_put(pf, row, (size_t)k, &rsp->probes_bytes) != 0) io_fail(s, csvpath, errno), io_failed = 1;
    }

    const int tty = isatty(2) && !opt->quiet;
    const double w0 = omp_get_wtime() - rsp->wall;
    const clock_t cpu0 = clock();
    const double cpu_prev = rsp->cpu;
    double last_prog = w0 + rsp->wall, last_ckpt = omp_get_wtime();
    const char *status = "completed";
    int stop = io_failed; /* a check failed with a finite state: write the probe row and snapshot of it, then stop */
    int sig = 0;

    for (;;) {
        const int done = s->t >= sc->t_end - 1e-12 || (opt->max_steps > 0 && s->step >= opt->max_steps);
        if (!io_failed && (s->t >= rsp->next_probe - 1e-12 || done || stop)) {
            Diagnostics dg;
            sim_diagnostics(s, &dg);
            int k = snprintf(row, sizeof row, "%.9g,%ld,%.6g,%d,%ld,%ld,%ld,%.9g,%.6g,%.6g,%.9g", s->t, s->step, s->dt,
                             dg.nfluid, s->n_injected, s->n_removed, s->n_lost, dg.ekin, dg.vmax, dg.rho_err, dg.energy);
            for (int i = 0; i < sc->nprobes; i++) {
                double y = probe_surface(s, sc->probes[i].x);
                if (isfinite(y)) k += snprintf(row + k, sizeof row - (size_t)k, ",%.9g", y);
                else k += snprintf(row + k, sizeof row - (size_t)k, ",nan");
                if (i == steady_idx) series_push(&rsp->ser, s->t, y);
            }
            k += snprintf(row + k, sizeof row - (size_t)k, "\n");
            if (csv_put(pf, row, (size_t)k, &rsp->probes_bytes) != 0) {
                io_fail(s, csvpath, errno);
                io_failed = stop = 1;
            }
            while (rsp->next_probe <= s->t + 1e-12) rsp->next_probe += sc->probe_interval;
            if (steady_idx >= 0 && !rsp->st.settled)
                steady_check(rsp->ser.t, rsp->ser.y, rsp->ser.n, sc->steady_window, sc->steady_tol, sc->steady_tmin, &rsp->st);
            if (!stop) stop = health_check(s, &dg);
        }
        const int steady_stop = sc->until_steady && rsp->st.settled;
        if (!io_failed && (s->t >= rsp->next_snap - 1e-12 || done || steady_stop || stop) &&
            rsp->last_snap_step != s->step) {
            if (write_snapshot(dir, s, rsp, path, sizeof path) != 0) io_failed = stop = 1;
            rsp->last_snap_step = s->step;
            while (rsp->next_snap <= s->t + 1e-12) rsp->next_snap += sc->snapshot_interval;
        }
        if (s->log_errno && !io_failed) io_fail(s, logpath, s->log_errno), io_failed = stop = 1;
        if (stop) {
            status = "failed";
            break;
        }
        if (done || steady_stop) {
            if (steady_stop) status = "steady";
            break;
        }
        /* checkpoint: every opt->checkpoint_every minutes of wall clock or opt->checkpoint_steps steps, and on
         * SIGINT / SIGTERM; here, between two steps, the probe row and snapshot of this time are written, so
         * the resumed run starts exactly where this one goes on */
        sig = g_signal;
        const double now = omp_get_wtime();
        const int due = s->step > 0 && ((opt->checkpoint_every > 0 && now - last_ckpt >= 60.0 * opt->checkpoint_every) ||
                                        (opt->checkpoint_steps > 0 && s->step % opt->checkpoint_steps == 0));
        if (due || sig) {
            rsp->wall = now - w0;
            rsp->cpu = cpu_prev + (double)(clock() - cpu0) / CLOCKS_PER_SEC;
            if (checkpoint_write(dir, s, rsp, scene_hash, path, (int)sizeof path) != 0) {
                io_fail(s, path, errno);
                io_failed = 1;
                status = "failed";
                break;
            }
            last_ckpt = omp_get_wtime();
            logmsg(s, "sph: checkpoint at step %ld, t = %.9g s\n", s->step, s->t);
        }
        if (sig) { /* the last state as a snapshot (the resumed run overwrites it: the checkpoint comes first) */
            status = "interrupted";
            if (rsp->last_snap_step != s->step && write_snapshot(dir, s, rsp, path, sizeof path) != 0)
                io_failed = 1, status = "failed";
            break;
        }
        const double t_before = s->t;
        if (sim_step(s)) {
            status = "failed";
            if (s->fail.kind == FAIL_NONFINITE) break; /* nothing finite to write */
            stop = 1; /* a wall crossing: the next pass writes the state with the particle beyond the wall */
            continue;
        }
        if (s->t == t_before) { /* dt below the resolution of t: the run would never end */
            s->fail.kind = FAIL_NONFINITE;
            s->fail.index = -1;
            snprintf(s->fail.what, sizeof s->fail.what,
                     "the time step dt = %g s no longer advances t = %.17g s (double precision)", s->dt, s->t);
            status = "failed";
            break;
        }
        if (tty) {
            double tn = omp_get_wtime();
            if (tn - last_prog >= 1.0) {
                last_prog = tn;
                double frac = s->t / sc->t_end;
                char eta[32];
                fmt_eta(frac > 0 ? (tn - w0) * (1.0 - frac) / frac : NAN, eta, sizeof eta);
                fprintf(stderr, "\r  t = %.4f / %g s  step %ld  particles %d  dt %.3g s  ETA %s   ", s->t, sc->t_end,
                        s->step, s->P.n, s->dt, eta);
            }
        }
    }
    if (tty) fprintf(stderr, "\n");
    if (strcmp(status, "failed") == 0) {
        const int i = s->fail.index;
        const char *hint = fail_hint(s->fail.kind);
        logmsg(s, "\nsph: FAILED (%s) at step %ld, t = %g s: %s; %s\n", FAIL_NAMES[s->fail.kind], s->step, s->t,
               s->fail.what, hint);
        char who[160] = "";
        if (i >= 0)
            snprintf(who, sizeof who, ", particle id %lld at (%g, %g) m", (long long)s->P.id[i], s->P.x[i], s->P.y[i]);
        fprintf(stderr, "sph: %s/scene.json: FAILED (%s) at step %ld, t = %g s%s: %s; %s\n", dir,
                FAIL_NAMES[s->fail.kind], s->step, s->t, who, s->fail.what, hint);
    }
    const double wall = omp_get_wtime() - w0;
    const double cpu = cpu_prev + (double)(clock() - cpu0) / CLOCKS_PER_SEC;
    /* the final state of a settled or completed run is checkpointed too: --resume --past-steady (or a later
     * t_end) goes on from where the run stopped, not from the last periodic checkpoint */
    if (!strcmp(status, "completed") || !strcmp(status, "steady")) {
        rsp->wall = wall, rsp->cpu = cpu;
        if (checkpoint_write(dir, s, rsp, scene_hash, path, (int)sizeof path) != 0) {
            io_fail(s, path, errno);
            status = "failed";
        }
    }
    *pfp = NULL;
    if (fclose(pf) != 0 && !io_failed) { /* every row was flushed: this only reports a late error */
        io_fail(s, csvpath, errno);
        status = "failed";
    }
    SteadyResult st = rsp->st;
    if (st.settled) { /* the settled value over [t_settled - W, t_end] */
        steady_check(rsp->ser.t, rsp->ser.y, rsp->ser.n, sc->steady_window, sc->steady_tol, sc->steady_tmin, &st);
    }
    char spath[SPH_MAX_PATH + 64];
    int rc = strcmp(status, "failed") == 0 ? 1 : (strcmp(status, "interrupted") == 0 ? SPH_EXIT_INTERRUPTED : 0);
    if (write_summary(dir, s, status, &st, steady_idx >= 0 ? sc->steady_probe : "", wall, cpu, rsp, sig, spath,
                      sizeof spath) != 0) {
        fprintf(stderr, "sph: %s: cannot write (%s): the run ends without a summary\n", spath, strerror(errno));
        rc = 1;
    }
    if (sig)
        logmsg(s, "sph: interrupted by %s at step %ld, t = %g s: checkpoint %s/%s, resume with --resume\n",
               sig == SIGINT ? "SIGINT" : "SIGTERM", s->step, s->t, dir, CKPT_NAME);
    logmsg(s, "sph: %s: t = %g s, %ld steps, dt %.3g..%.3g s, %.1f s wall (%.1f s cpu), %.3g particle-steps/s on %d "
              "threads; injected %ld, removed %ld, lost %ld\n",
           status, s->t, s->step, s->dt_min, s->dt_max, wall, cpu, wall > 0 ? s->particle_steps / wall : 0.0, s->threads,
           s->n_injected, s->n_removed, s->n_lost);
    if (st.settled) logmsg(s, "sph: steady at t = %g s, %s = %.4f m\n", st.t_settled, sc->steady_probe, st.mean);
    FILE *lg = s->log;
    s->log = NULL;
    if (lg && fclose(lg) != 0 && rc == 0) {
        fprintf(stderr, "sph: %s: cannot write (%s)\n", logpath, strerror(errno));
        rc = 1;
    }
    return rc;
}

int sim_run(const char *scene_path, const RunOptions *opt)
{
    static Sim sim;
    Sim *s = &sim;
    memset(s, 0, sizeof *s);
    RunState rs;
    memset(&rs, 0, sizeof rs);
    FILE *pf = NULL;
    const int rc = run(scene_path, opt, s, &rs, &pf);
    if (pf) fclose(pf);
    if (s->log) fclose(s->log);
    free(rs.snapt), free(rs.ser.t), free(rs.ser.y);
    sim_free(s);
    return rc;
}
