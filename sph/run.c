/* run.c: the run driver: set-up, time loop, probes, snapshots, steady rule, failure handling, summary. */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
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

#include "sph.h"
#include "run.h"

static void git_commit(char *out, int len)
{
    snprintf(out, (size_t)len, "unknown");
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
    char cmd[PATH_MAX + 64];
    snprintf(cmd, sizeof cmd, "git -C '%s' rev-parse HEAD 2>/dev/null", exe);
    FILE *p = popen(cmd, "r");
    if (!p) return;
    char buf[120] = "";
    if (fgets(buf, sizeof buf, p)) {
        buf[strcspn(buf, "\r\n")] = '\0';
        if (strlen(buf) >= 7) snprintf(out, (size_t)len, "%s", buf);
    }
    pclose(p);
}

static void fmt_eta(double sec, char *buf, int len)
{
    if (!isfinite(sec) || sec < 0) snprintf(buf, (size_t)len, "?");
    else if (sec < 120) snprintf(buf, (size_t)len, "%.0f s", sec);
    else if (sec < 7200) snprintf(buf, (size_t)len, "%.1f min", sec / 60);
    else snprintf(buf, (size_t)len, "%.1f h", sec / 3600);
}

typedef struct {
    double *t, *y;
    int n, cap;
} Series;

static void series_push(Series *s, double t, double y)
{
    if (s->n == s->cap) {
        s->cap = s->cap ? 2 * s->cap : 1024;
        s->t = realloc(s->t, sizeof(double) * (size_t)s->cap);
        s->y = realloc(s->y, sizeof(double) * (size_t)s->cap);
    }
    s->t[s->n] = t, s->y[s->n] = y, s->n++;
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
    cJSON_AddNumberToObject(nm, "cfl", sc->cfl);
    cJSON_AddStringToObject(nm, "kernel", scheme_name(KERNEL_NAMES, sc->kernel));
    cJSON_AddStringToObject(nm, "viscosity", scheme_name(VISC_NAMES, sc->visc));
    cJSON_AddNumberToObject(nm, "alpha", sc->alpha);
    cJSON_AddNumberToObject(nm, "beta", sc->beta);
    cJSON_AddStringToObject(nm, "boundary", scheme_name(BOUNDARY_NAMES, sc->boundary));
    if (sc->boundary == BOUNDARY_REPULSIVE) {
        cJSON_AddNumberToObject(nm, "repulsive_D", s->D);
        cJSON_AddNumberToObject(nm, "repulsive_r0", s->r0);
    }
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
    default:
        return "non-finite position, velocity or density, or a time step driven to zero: reduce numerics.cfl "
               "or raise physics.c0 (or physics.c0_vmax), check the scene for overlapping particles";
    }
}

static const char *FAIL_NAMES[] = {"none", "non_finite", "wall_crossing", "energy_growth", "mach"};

static int write_summary(const char *dir, const Sim *s, const char *status, const SteadyResult *st,
                         const char *steady_probe, double wall, double cpu, const int counts0[3])
{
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
    cJSON_AddNumberToObject(o, "steps", (double)s->step);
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
    char commit[160];
    git_commit(commit, sizeof commit);
    cJSON_AddStringToObject(o, "git_commit", commit);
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
        cJSON_AddStringToObject(f, "hint", fail_hint(s->fail.kind));
    }
    char *txt = cJSON_Print(o);
    cJSON_Delete(o);
    char path[1100], tmp[1100];
    snprintf(path, sizeof path, "%s/summary.json", dir);
    snprintf(tmp, sizeof tmp, "%s/summary.json.tmp", dir);
    FILE *fp = fopen(tmp, "w");
    int rc = -1;
    if (fp) {
        fputs(txt, fp);
        fputc('\n', fp);
        if (fclose(fp) == 0 && rename(tmp, path) == 0) rc = 0;
    }
    free(txt);
    return rc;
}

int sim_run(const char *scene_path, const RunOptions *opt)
{
    static Sim sim;
    Sim *s = &sim;
    memset(s, 0, sizeof *s);
    char err[1024];
    if (scene_load(scene_path, &s->sc, err, sizeof err)) {
        fprintf(stderr, "%s\n", err);
        return 2;
    }
    if (opt->until_steady) s->sc.until_steady = 1;
    if (s->sc.until_steady) {
        int found = 0;
        for (int i = 0; i < s->sc.nprobes; i++) found |= strcmp(s->sc.probes[i].name, s->sc.steady_probe) == 0;
        if (!found) {
            fprintf(stderr, "scene.json: run.steady.probe: names no probe in probes (got \"%s\")\n", s->sc.steady_probe);
            return 2;
        }
    }
    /* output directory: the one holding scene.json */
    char dir[1024];
    snprintf(dir, sizeof dir, "%s", scene_path);
    char *sl = strrchr(dir, '/');
    if (sl) *sl = '\0';
    else snprintf(dir, sizeof dir, ".");
    char path[1200];
    snprintf(path, sizeof path, "%s/snapshots", dir);
    if (mkdir(path, 0777) != 0 && errno != EEXIST) {
        fprintf(stderr, "%s: cannot create (%s)\n", path, strerror(errno));
        return 1;
    }
    snprintf(path, sizeof path, "%s/log.txt", dir);
    s->log = fopen(path, "w");

    if (opt->threads > 0) omp_set_num_threads(opt->threads);
    s->threads = omp_get_max_threads();
    particles_alloc(&s->P, 1024);
    particles_alloc(&s->S, 1024);
    if (sim_setup(s, err, sizeof err)) {
        fprintf(stderr, "%s\n", err);
        if (s->log) fprintf(s->log, "%s\n", err), fclose(s->log);
        return 2;
    }
    int counts0[3] = {0, 0, 0};
    for (int i = 0; i < s->P.n; i++) counts0[s->P.kind[i] == KIND_FLUID ? 0 : (s->P.kind[i] == KIND_BOUNDARY ? 1 : 2)]++;
    const Scene *sc = &s->sc;
    logmsg(s, "sph: %s (%s): %d fluid, %d boundary, %d buffer particles; dx = %g m, h = %g m, c0 = %g m/s (%s)\n",
           sc->name, sc->source, counts0[0], counts0[1], counts0[2], sc->dx, s->h, s->c0, s->c0_rule);
    logmsg(s, "sph: kernel %s, viscosity %s (alpha %g, beta %g, nu %g), boundary %s, density %s, integrator %s, "
              "%d threads\n",
           scheme_name(KERNEL_NAMES, sc->kernel), scheme_name(VISC_NAMES, sc->visc), sc->alpha, sc->beta, sc->nu,
           scheme_name(BOUNDARY_NAMES, sc->boundary), scheme_name(DENSITY_NAMES, sc->density),
           scheme_name(INTEGRATOR_NAMES, sc->integrator), s->threads);

    snprintf(path, sizeof path, "%s/probes.csv", dir);
    FILE *pf = fopen(path, "w");
    if (!pf) {
        fprintf(stderr, "%s: cannot write\n", path);
        return 1;
    }
    fprintf(pf, "t,step,dt,n_fluid,n_injected,n_removed,n_lost,ekin,vmax,rho_err,energy");
    int steady_idx = -1;
    for (int i = 0; i < sc->nprobes; i++) {
        fprintf(pf, ",%s", sc->probes[i].name);
        if (strcmp(sc->probes[i].name, sc->steady_probe) == 0) steady_idx = i;
    }
    fprintf(pf, "\n");

    int nsnap = 0, snapcap = 64;
    double *snapt = malloc(sizeof(double) * (size_t)snapcap);
    Series ser = {0};
    SteadyResult st = {0, NAN, NAN, NAN, NAN, NAN};
    const int tty = isatty(2) && !opt->quiet;
    const double w0 = omp_get_wtime();
    const clock_t cpu0 = clock();
    double last_prog = w0;
    double next_snap = 0.0, next_probe = 0.0;
    const char *status = "completed";
    int last_snap_step = -1;
    int stop = 0; /* a check failed with a finite state: write the probe row and snapshot of it, then stop */

    for (;;) {
        const int done = s->t >= sc->t_end - 1e-12 || (opt->max_steps > 0 && s->step >= opt->max_steps);
        if (s->t >= next_probe - 1e-12 || done || stop) {
            Diagnostics dg;
            sim_diagnostics(s, &dg);
            fprintf(pf, "%.9g,%ld,%.6g,%d,%ld,%ld,%ld,%.9g,%.6g,%.6g,%.9g", s->t, s->step, s->dt, dg.nfluid,
                    s->n_injected, s->n_removed, s->n_lost, dg.ekin, dg.vmax, dg.rho_err, dg.energy);
            for (int i = 0; i < sc->nprobes; i++) {
                double y = probe_surface(s, sc->probes[i].x);
                if (isfinite(y)) fprintf(pf, ",%.9g", y);
                else fprintf(pf, ",nan");
                if (i == steady_idx) series_push(&ser, s->t, y);
            }
            fprintf(pf, "\n");
            fflush(pf);
            while (next_probe <= s->t + 1e-12) next_probe += sc->probe_interval;
            if (steady_idx >= 0 && !st.settled)
                steady_check(ser.t, ser.y, ser.n, sc->steady_window, sc->steady_tol, sc->steady_tmin, &st);
            if (!stop) stop = health_check(s, &dg);
        }
        const int steady_stop = sc->until_steady && st.settled;
        if ((s->t >= next_snap - 1e-12 || done || steady_stop || stop) && last_snap_step != s->step) {
            if (nsnap == snapcap) snapcap *= 2, snapt = realloc(snapt, sizeof(double) * (size_t)snapcap);
            snprintf(path, sizeof path, "%s/snapshots/particles_%06d.vtp", dir, nsnap);
            if (write_vtp(s, path) == 0) {
                snapt[nsnap++] = s->t;
                write_pvd(dir, snapt, nsnap);
            } else {
                logmsg(s, "sph: cannot write %s\n", path);
            }
            last_snap_step = (int)s->step;
            while (next_snap <= s->t + 1e-12) next_snap += sc->snapshot_interval;
        }
        if (stop) {
            status = "failed";
            break;
        }
        if (done || steady_stop) {
            if (steady_stop) status = "steady";
            break;
        }
        if (sim_step(s)) {
            status = "failed";
            if (s->fail.kind == FAIL_NONFINITE) break; /* nothing finite to write */
            stop = 1; /* a wall crossing: the next pass writes the state with the particle beyond the wall */
            continue;
        }
        if (tty) {
            double now = omp_get_wtime();
            if (now - last_prog >= 1.0) {
                last_prog = now;
                double frac = s->t / sc->t_end;
                char eta[32];
                fmt_eta(frac > 0 ? (now - w0) * (1.0 - frac) / frac : NAN, eta, sizeof eta);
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
        fprintf(stderr, "sph: %s/scene.json: FAILED (%s) at step %ld, t = %g s, particle id %lld at (%g, %g) m: %s; %s\n",
                dir, FAIL_NAMES[s->fail.kind], s->step, s->t, i >= 0 ? (long long)s->P.id[i] : -1LL,
                i >= 0 ? s->P.x[i] : NAN, i >= 0 ? s->P.y[i] : NAN, s->fail.what, hint);
    }
    const double wall = omp_get_wtime() - w0;
    const double cpu = (double)(clock() - cpu0) / CLOCKS_PER_SEC;
    fclose(pf);
    if (st.settled) { /* the settled value over [t_settled - W, t_end] */
        SteadyResult s2;
        steady_check(ser.t, ser.y, ser.n, sc->steady_window, sc->steady_tol, sc->steady_tmin, &s2);
        st = s2;
    }
    write_summary(dir, s, status, &st, steady_idx >= 0 ? sc->steady_probe : "", wall, cpu, counts0);
    logmsg(s, "sph: %s: t = %g s, %ld steps, dt %.3g..%.3g s, %.1f s wall (%.1f s cpu), %.3g particle-steps/s on %d "
              "threads; injected %ld, removed %ld, lost %ld\n",
           status, s->t, s->step, s->dt_min, s->dt_max, wall, cpu, wall > 0 ? s->particle_steps / wall : 0.0, s->threads,
           s->n_injected, s->n_removed, s->n_lost);
    if (st.settled) logmsg(s, "sph: steady at t = %g s, %s = %.4f m\n", st.t_settled, sc->steady_probe, st.mean);
    if (s->log) fclose(s->log);
    free(snapt), free(ser.t), free(ser.y);
    sim_free(s);
    return strcmp(status, "failed") == 0 ? 1 : 0;
}
