/* checkpoint.c: binary checkpoint of a running simulation, and its restore (`build/sph RUN/scene.json
 * --resume`). It holds everything the next step depends on, in the core's own order and precision, so a
 * resumed run continues bit for bit, on any thread count (the core's results do not depend on it): every particle array (in memory order, with
 * ids, kinds and inlet indices), the cell list of the last build (the diagnostics use it), each inlet's
 * level and follow_level state, the counters, dt and its range, the health checks' state, the next probe and snapshot times, the
 * snapshot list, the steady probe's series and the length of probes.csv.
 *
 * Format (native byte order, checked by a marker): the header CKPT_MAGIC, u32 version, u32 0x01020304,
 * u64 FNV-1a hash of scene.json; then records {char tag[8], u64 count, u32 element size, u32 0, payload};
 * the last record "END" holds the FNV-1a hash of every byte before it. Written to checkpoint.bin.tmp,
 * fsync'ed, renamed, the directory fsync'ed: a crash leaves the previous checkpoint or the new one. */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "checkpoint.h"

#define FNV_OFFSET 1469598103934665603ULL
#define FNV_PRIME 1099511628211ULL
#define ENDIAN_MARK 0x01020304u

static uint64_t fnv(uint64_t h, const void *p, size_t n)
{
    const unsigned char *b = p;
    for (size_t i = 0; i < n; i++) h = (h ^ b[i]) * FNV_PRIME;
    return h;
}

void series_push(Series *s, double t, double y)
{
    if (s->n == s->cap) {
        s->cap = s->cap ? 2 * s->cap : 1024;
        s->t = sph_realloc(s->t, sizeof(double) * (size_t)s->cap, "the steady series");
        s->y = sph_realloc(s->y, sizeof(double) * (size_t)s->cap, "the steady series");
    }
    s->t[s->n] = t, s->y[s->n] = y, s->n++;
}

uint64_t file_hash(const char *path)
{
    FILE *f = fopen(path, "rb");
    if (!f) return 0;
    uint64_t h = FNV_OFFSET;
    unsigned char buf[65536];
    size_t k;
    while ((k = fread(buf, 1, sizeof buf, f)) > 0) h = fnv(h, buf, k);
    const int bad = ferror(f);
    fclose(f);
    if (bad) {
        errno = EIO;
        return 0;
    }
    return h ? h : 1;
}

/* the particle arrays, in this order (tags are their names in sph.h) */
#define NPD 24
static const char *const PD_NAMES[NPD] = {"x",  "y",   "vx",  "vy",   "rho", "x0",   "y0",
                                           "vx0", "vy0", "rho0s", "ax", "ay",  "drho", "p",
                                           "pr2", "c",   "msph", "rep", "mumax", "irho", "celld",
                                           "xr",  "yr",  "hs"};
static void pd_arrays(const Particles *P, double **a)
{
    double *v[NPD] = {P->x,  P->y,  P->vx,  P->vy,   P->rho, P->x0,   P->y0,
                      P->vx0, P->vy0, P->rho0s, P->ax, P->ay,  P->drho, P->p,
                      P->pr2, P->c,  P->msph, P->rep, P->mumax, P->irho, P->celld,
                      P->xr,  P->yr,  P->hs};
    memcpy(a, v, sizeof v);
}

/* scalar records: the order is the format */
enum {
    I_STEP, I_NEXT_ID, I_INJ, I_REM, I_LOST, I_CROSSED, I_ENERGY_ON, I_WARNED, I_NSNAP, I_LAST_SNAP, I_C0, I_C1,
    I_C2, I_PROBES_BYTES, I_N, I_CAP, I_NX, I_NY, I_NINLETS, I_NSER, I_SETTLED, I_THREADS, I_RESUMED, I_BUILDS, I_SPLIT, NI64
};
enum {
    F_T, F_DT, F_DTMIN, F_DTMAX, F_PSTEPS, F_ZREF, F_EREF, F_EMIN, F_GAIN, F_RHOERR, F_TRHOERR, F_MACH, F_TMACH,
    F_NEXT_SNAP, F_NEXT_PROBE, F_WALL, F_CPU, F_TSET, F_W0, F_W1, F_MEAN, F_STD, NF64
};

typedef struct {
    FILE *f;
    uint64_t h;
    int bad;
} W;

static void w_raw(W *w, const void *p, size_t n)
{
    if (w->bad || n == 0) return;
    if (fwrite(p, 1, n, w->f) != n) w->bad = errno ? errno : EIO;
    w->h = fnv(w->h, p, n);
}

static void w_rec(W *w, const char *tag, const void *p, uint64_t count, uint32_t size)
{
    char t[8] = {0};
    memcpy(t, tag, strlen(tag) < sizeof t ? strlen(tag) : sizeof t);
    const uint32_t zero = 0;
    w_raw(w, t, 8);
    w_raw(w, &count, 8);
    w_raw(w, &size, 4);
    w_raw(w, &zero, 4);
    w_raw(w, p, (size_t)count * size);
}

int checkpoint_write(const char *dir, const Sim *s, const RunState *rs, uint64_t scene_hash, char *path_out,
                     int path_len)
{
    char path[SPH_MAX_PATH + 32], tmp[SPH_MAX_PATH + 48];
    snprintf(path, sizeof path, "%s/%s", dir, CKPT_NAME);
    snprintf(tmp, sizeof tmp, "%s.tmp", path);
    snprintf(path_out, (size_t)path_len, "%s", tmp);
    const Particles *P = &s->P;
    const int nc = s->cl.nx * s->cl.ny;
    int64_t I[NI64];
    double F[NF64];
    I[I_STEP] = s->step, I[I_NEXT_ID] = s->next_id, I[I_INJ] = s->n_injected, I[I_REM] = s->n_removed;
    I[I_LOST] = s->n_lost, I[I_CROSSED] = s->n_crossed, I[I_ENERGY_ON] = s->energy_on, I[I_SPLIT] = s->n_split;
    I[I_WARNED] = s->warned_density, I[I_NSNAP] = rs->nsnap, I[I_LAST_SNAP] = rs->last_snap_step;
    I[I_C0] = rs->counts0[0], I[I_C1] = rs->counts0[1], I[I_C2] = rs->counts0[2];
    I[I_PROBES_BYTES] = rs->probes_bytes, I[I_N] = P->n, I[I_CAP] = P->cap, I[I_NX] = s->cl.nx;
    I[I_NY] = s->cl.ny, I[I_NINLETS] = s->sc.ninlets, I[I_NSER] = rs->ser.n, I[I_SETTLED] = rs->st.settled;
    I[I_THREADS] = s->threads, I[I_RESUMED] = rs->resumed, I[I_BUILDS] = s->cell_builds;
    F[F_T] = s->t, F[F_DT] = s->dt, F[F_DTMIN] = s->dt_min, F[F_DTMAX] = s->dt_max;
    F[F_PSTEPS] = s->particle_steps, F[F_ZREF] = s->z_ref, F[F_EREF] = s->Eref, F[F_EMIN] = s->Emin;
    F[F_GAIN] = s->gain_max, F[F_RHOERR] = s->rho_err_max, F[F_TRHOERR] = s->t_rho_err_max;
    F[F_MACH] = s->mach_max, F[F_TMACH] = s->t_mach_max, F[F_NEXT_SNAP] = rs->next_snap;
    F[F_NEXT_PROBE] = rs->next_probe, F[F_WALL] = rs->wall, F[F_CPU] = rs->cpu, F[F_TSET] = rs->st.t_settled;
    F[F_W0] = rs->st.w0, F[F_W1] = rs->st.w1, F[F_MEAN] = rs->st.mean, F[F_STD] = rs->st.std;

    W w = {fopen(tmp, "wb"), FNV_OFFSET, 0};
    if (!w.f) return -1;
    errno = 0;
    const uint32_t ver = CKPT_VERSION, mark = ENDIAN_MARK;
    w_raw(&w, CKPT_MAGIC, 8);
    w_raw(&w, &ver, 4);
    w_raw(&w, &mark, 4);
    w_raw(&w, &scene_hash, 8);
    w_rec(&w, "I64", I, NI64, 8);
    w_rec(&w, "F64", F, NF64, 8);
    w_rec(&w, "warning", s->warning, sizeof s->warning, 1);
    /* per inlet: the tracked level and the follow_level state (feeding rows, their top, the speed) */
    double *lv = sph_alloc(sizeof(double) * 4 * ((size_t)s->sc.ninlets + 1), "the checkpoint");
    for (int k = 0; k < s->sc.ninlets; k++) {
        const Inlet *in = &s->sc.inlets[k];
        lv[4 * k] = in->level, lv[4 * k + 1] = in->speed, lv[4 * k + 2] = in->y_active;
        lv[4 * k + 3] = in->nactive;
    }
    w_rec(&w, "inlets", lv, 4 * (uint64_t)s->sc.ninlets, 8);
    free(lv);
    w_rec(&w, "snapt", rs->snapt, (uint64_t)rs->nsnap, 8);
    w_rec(&w, "ser_t", rs->ser.t, (uint64_t)rs->ser.n, 8);
    w_rec(&w, "ser_y", rs->ser.y, (uint64_t)rs->ser.n, 8);
    double *pd[NPD];
    pd_arrays(P, pd);
    for (int k = 0; k < NPD; k++) w_rec(&w, PD_NAMES[k], pd[k], (uint64_t)P->n, 8);
    w_rec(&w, "kind", P->kind, (uint64_t)P->n, 1);
    w_rec(&w, "inlet", P->inlet, (uint64_t)P->n, 1);
    w_rec(&w, "id", P->id, (uint64_t)P->n, 8);
    w_rec(&w, "cell", P->cell, (uint64_t)P->n, 4);
    w_rec(&w, "cells", s->cl.start, (uint64_t)nc + 1, 4);
    const uint64_t h = w.h;
    w_rec(&w, "END", &h, 1, 8);
    int err = w.bad;
    if (!err && fflush(w.f) != 0) err = errno;
    if (!err && fsync(fileno(w.f)) != 0) err = errno;
    if (fclose(w.f) != 0 && !err) err = errno;
    if (!err && rename(tmp, path) != 0) err = errno;
    if (err) {
        remove(tmp); /* ours: never leave a partial checkpoint */
        errno = err;
        return -1;
    }
    snprintf(path_out, (size_t)path_len, "%s", path);
    return fsync_dir_of(path);
}

typedef struct {
    FILE *f;
    uint64_t h;
    const char *path;
    char *err;
    int errlen;
    int bad;
} R;

static int r_raw(R *r, void *p, size_t n)
{
    if (r->bad) return -1;
    if (n && fread(p, 1, n, r->f) != n) {
        snprintf(r->err, (size_t)r->errlen, "%s: truncated or unreadable checkpoint", r->path);
        r->bad = 1;
        return -1;
    }
    r->h = fnv(r->h, p, n);
    return 0;
}

/* the next record must be TAG with count elements of size bytes; its payload goes to p */
static int r_rec(R *r, const char *tag, void *p, uint64_t count, uint32_t size)
{
    char t[8], want[8] = {0};
    uint64_t cnt;
    uint32_t sz, zero;
    memcpy(want, tag, strlen(tag) < sizeof want ? strlen(tag) : sizeof want);
    if (r_raw(r, t, 8) || r_raw(r, &cnt, 8) || r_raw(r, &sz, 4) || r_raw(r, &zero, 4)) return -1;
    if (memcmp(t, want, 8) != 0 || cnt != count || sz != size) {
        snprintf(r->err, (size_t)r->errlen,
                 "%s: corrupt checkpoint: record \"%.8s\" (%llu x %u bytes) where \"%s\" (%llu x %u) belongs", r->path,
                 t, (unsigned long long)cnt, sz, tag, (unsigned long long)count, size);
        r->bad = 1;
        return -1;
    }
    return r_raw(r, p, (size_t)count * size);
}

int checkpoint_read(const char *dir, Sim *s, RunState *rs, uint64_t scene_hash, char *err, int errlen)
{
    char path[SPH_MAX_PATH + 32];
    snprintf(path, sizeof path, "%s/%s", dir, CKPT_NAME);
    R r = {fopen(path, "rb"), FNV_OFFSET, path, err, errlen, 0};
    if (!r.f) {
        snprintf(err, (size_t)errlen, "%s: cannot open (%s): nothing to resume", path, strerror(errno));
        return 2;
    }
    char magic[8];
    uint32_t ver = 0, mark = 0;
    uint64_t sh = 0;
    if (r_raw(&r, magic, 8) || memcmp(magic, CKPT_MAGIC, 8) != 0) {
        snprintf(err, (size_t)errlen, "%s: not a checkpoint of this SPH core", path);
        fclose(r.f);
        return 2;
    }
    r_raw(&r, &ver, 4), r_raw(&r, &mark, 4), r_raw(&r, &sh, 8);
    if (r.bad || ver != CKPT_VERSION || mark != ENDIAN_MARK) {
        if (!r.bad)
            snprintf(err, (size_t)errlen, "%s: checkpoint format version %u (byte order mark %#x), this core reads "
                     "version %d", path, ver, mark, CKPT_VERSION);
        fclose(r.f);
        return 2;
    }
    if (sh != scene_hash) {
        snprintf(err, (size_t)errlen, "%s: written for another scene.json (scene hash %016llx, this scene.json "
                 "has %016llx): resume only with the scene.json the run started with", path,
                 (unsigned long long)sh, (unsigned long long)scene_hash);
        fclose(r.f);
        return 2;
    }
    int64_t I[NI64];
    double F[NF64];
    r_rec(&r, "I64", I, NI64, 8);
    r_rec(&r, "F64", F, NF64, 8);
    if (r.bad) return fclose(r.f), 2;
    const int nc = s->cl.nx * s->cl.ny;
    if (I[I_NX] != s->cl.nx || I[I_NY] != s->cl.ny || I[I_NINLETS] != s->sc.ninlets || I[I_N] < 0 ||
        I[I_N] > I[I_CAP] || I[I_CAP] > (int64_t)SPH_MAX_PARTICLES + 2 * SPH_PAD || I[I_NSNAP] < 0 ||
        I[I_NSNAP] > (int64_t)SPH_MAX_SNAPSHOTS + 1 || I[I_NSER] < 0 || I[I_NSER] > (int64_t)SPH_MAX_PROBE_ROWS + 1 ||
        I[I_PROBES_BYTES] < 0) {
        snprintf(err, (size_t)errlen, "%s: does not match this scene (cell grid %lldx%lld, here %dx%d; %lld inlets, "
                 "here %d) or holds impossible counts", path, (long long)I[I_NX], (long long)I[I_NY], s->cl.nx,
                 s->cl.ny, (long long)I[I_NINLETS], s->sc.ninlets);
        fclose(r.f);
        return 2;
    }
    r_rec(&r, "warning", s->warning, sizeof s->warning, 1);
    s->warning[sizeof s->warning - 1] = '\0';
    double *lv = sph_alloc(sizeof(double) * 4 * ((size_t)s->sc.ninlets + 1), "the checkpoint");
    r_rec(&r, "inlets", lv, 4 * (uint64_t)s->sc.ninlets, 8);
    for (int k = 0; k < s->sc.ninlets && !r.bad; k++) {
        Inlet *in = &s->sc.inlets[k];
        if (!(lv[4 * k + 3] >= 0 && lv[4 * k + 3] <= in->nrows)) {
            snprintf(err, (size_t)errlen, "%s: corrupt checkpoint (inlet %d: %g feeding rows of %d)", path, k,
                     lv[4 * k + 3], in->nrows);
            r.bad = 1;
            break;
        }
        in->level = lv[4 * k], in->speed = lv[4 * k + 1], in->y_active = lv[4 * k + 2];
        in->nactive = (int)lv[4 * k + 3];
    }
    free(lv);
    const int nsnap = (int)I[I_NSNAP], nser = (int)I[I_NSER];
    rs->snapcap = nsnap > 64 ? nsnap : 64;
    rs->snapt = sph_realloc(rs->snapt, sizeof(double) * (size_t)rs->snapcap, "the snapshot list");
    r_rec(&r, "snapt", rs->snapt, (uint64_t)nsnap, 8);
    rs->nsnap = nsnap;
    rs->ser.cap = nser > 1024 ? nser : 1024;
    rs->ser.t = sph_realloc(rs->ser.t, sizeof(double) * (size_t)rs->ser.cap, "the steady series");
    rs->ser.y = sph_realloc(rs->ser.y, sizeof(double) * (size_t)rs->ser.cap, "the steady series");
    r_rec(&r, "ser_t", rs->ser.t, (uint64_t)nser, 8);
    r_rec(&r, "ser_y", rs->ser.y, (uint64_t)nser, 8);
    rs->ser.n = nser;
    if (r.bad) return fclose(r.f), 2;
    /* the particles, at the capacity they had (the arrays beyond n are padding, SPH_PAD) */
    particles_set_capacity(s, (int)I[I_CAP]);
    Particles *P = &s->P;
    const int n = (int)I[I_N];
    double *pd[NPD];
    pd_arrays(P, pd);
    for (int k = 0; k < NPD; k++) r_rec(&r, PD_NAMES[k], pd[k], (uint64_t)n, 8);
    r_rec(&r, "kind", P->kind, (uint64_t)n, 1);
    r_rec(&r, "inlet", P->inlet, (uint64_t)n, 1);
    r_rec(&r, "id", P->id, (uint64_t)n, 8);
    r_rec(&r, "cell", P->cell, (uint64_t)n, 4);
    r_rec(&r, "cells", s->cl.start, (uint64_t)nc + 1, 4);
    const uint64_t h = r.h;
    uint64_t hend = 0;
    r_rec(&r, "END", &hend, 1, 8);
    char extra;
    const int trailing = !r.bad && fread(&extra, 1, 1, r.f) == 1;
    fclose(r.f);
    if (r.bad) return 2;
    if (hend != h || trailing) {
        snprintf(err, (size_t)errlen, "%s: corrupt checkpoint (checksum %016llx, the contents give %016llx%s)", path,
                 (unsigned long long)hend, (unsigned long long)h, trailing ? ", bytes after the end" : "");
        return 2;
    }
    /* the values must be usable: inlet indices, cells within the grid */
    for (int i = 0; i < n; i++)
        if (P->kind[i] < KIND_FLUID || P->kind[i] > KIND_REMOVED ||
            (P->kind[i] == KIND_BUFFER && (P->inlet[i] < 0 || P->inlet[i] >= s->sc.ninlets)) || P->cell[i] < -1 ||
            P->cell[i] >= nc) {
            snprintf(err, (size_t)errlen, "%s: corrupt checkpoint (particle %d: kind %d, inlet %d, cell %d)", path, i,
                     P->kind[i], P->inlet[i], P->cell[i]);
            return 2;
        }
    for (int c = 0; c <= nc; c++)
        if (s->cl.start[c] < 0 || s->cl.start[c] > n || (c > 0 && s->cl.start[c] < s->cl.start[c - 1])) {
            snprintf(err, (size_t)errlen, "%s: corrupt checkpoint (cell list)", path);
            return 2;
        }
    P->n = n;
    s->S.n = 0;
    s->step = I[I_STEP], s->next_id = I[I_NEXT_ID], s->n_injected = I[I_INJ], s->n_removed = I[I_REM];
    s->n_lost = I[I_LOST], s->n_crossed = I[I_CROSSED], s->energy_on = (int)I[I_ENERGY_ON], s->n_split = I[I_SPLIT];
    s->warned_density = (int)I[I_WARNED], s->cell_builds = I[I_BUILDS];
    rs->last_snap_step = I[I_LAST_SNAP];
    rs->counts0[0] = (int)I[I_C0], rs->counts0[1] = (int)I[I_C1], rs->counts0[2] = (int)I[I_C2];
    rs->probes_bytes = I[I_PROBES_BYTES];
    rs->st.settled = (int)I[I_SETTLED];
    rs->resumed = (int)I[I_RESUMED] + 1;
    rs->resumed_step = s->step;
    s->t = F[F_T], s->dt = F[F_DT], s->dt_min = F[F_DTMIN], s->dt_max = F[F_DTMAX];
    s->particle_steps = F[F_PSTEPS], s->z_ref = F[F_ZREF], s->Eref = F[F_EREF], s->Emin = F[F_EMIN];
    s->gain_max = F[F_GAIN], s->rho_err_max = F[F_RHOERR], s->t_rho_err_max = F[F_TRHOERR];
    s->mach_max = F[F_MACH], s->t_mach_max = F[F_TMACH];
    rs->next_snap = F[F_NEXT_SNAP], rs->next_probe = F[F_NEXT_PROBE], rs->wall = F[F_WALL], rs->cpu = F[F_CPU];
    rs->st.t_settled = F[F_TSET], rs->st.w0 = F[F_W0], rs->st.w1 = F[F_W1], rs->st.mean = F[F_MEAN];
    rs->st.std = F[F_STD];
    return 0;
}
