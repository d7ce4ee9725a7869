/* output.c: VTK XML PolyData snapshots (binary, base64 inline), the series.pvd collection (written to a
 * temporary file then renamed, so it is always complete), and the log. */
#define _POSIX_C_SOURCE 200809L /* fsync, fileno, open */
#include <errno.h>
#include <fcntl.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "sph.h"

/* fsync the directory holding path, so a rename in it is on disk (SQLite's rule for atomic commits) */
int fsync_dir_of(const char *path)
{
    char dir[SPH_MAX_PATH + 16];
    snprintf(dir, sizeof dir, "%s", path);
    char *sl = strrchr(dir, '/');
    if (sl) *(sl == dir ? sl + 1 : sl) = '\0';
    else snprintf(dir, sizeof dir, ".");
    const int fd = open(dir, O_RDONLY);
    if (fd < 0) return -1;
    int rc = fsync(fd);
    /* some file systems cannot fsync a directory (EINVAL): the rename is still atomic there */
    if (rc != 0 && (errno == EINVAL || errno == EROFS)) rc = 0;
    close(fd);
    return rc;
}

/* finish a file written to tmp: any error of the stream, fflush, fsync, fclose, then rename to path; on
 * failure the temporary file is removed (we wrote it) and errno is kept */
static int commit(FILE *f, const char *tmp, const char *path)
{
    int err = 0;
    if (ferror(f)) err = errno ? errno : EIO;
    if (!err && fflush(f) != 0) err = errno;
    if (!err && fsync(fileno(f)) != 0 && errno != EINVAL) err = errno;
    if (fclose(f) != 0 && !err) err = errno;
    if (!err && rename(tmp, path) != 0) err = errno;
    if (err) {
        remove(tmp);
        errno = err;
        return -1;
    }
    return 0;
}

int write_file_atomic(const char *path, const void *data, size_t n)
{
    char tmp[SPH_MAX_PATH + 16];
    snprintf(tmp, sizeof tmp, "%s.tmp", path);
    FILE *f = fopen(tmp, "wb");
    if (!f) return -1;
    errno = 0;
    fwrite(data, 1, n, f);
    if (commit(f, tmp, path) != 0) return -1;
    return fsync_dir_of(path);
}

static const char B64[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

/* base64 of (uint64 byte count header + data), the VTK "binary" inline encoding with header_type UInt64 */
static void b64_block(FILE *f, const void *data, size_t nbytes)
{
    size_t tot = nbytes + 8;
    unsigned char *buf = sph_alloc(tot + 3, "a snapshot");
    uint64_t hdr = nbytes;
    memcpy(buf, &hdr, 8);
    memcpy(buf + 8, data, nbytes);
    buf[tot] = buf[tot + 1] = buf[tot + 2] = 0;
    char out[4 * 1024 + 4];
    int o = 0;
    for (size_t i = 0; i < tot; i += 3) {
        unsigned v = (unsigned)buf[i] << 16 | (unsigned)buf[i + 1] << 8 | buf[i + 2];
        out[o++] = B64[(v >> 18) & 63];
        out[o++] = B64[(v >> 12) & 63];
        out[o++] = i + 1 < tot ? B64[(v >> 6) & 63] : '=';
        out[o++] = i + 2 < tot ? B64[v & 63] : '=';
        if (o >= 4 * 1024) fwrite(out, 1, (size_t)o, f), o = 0;
    }
    fwrite(out, 1, (size_t)o, f);
    free(buf);
}

int write_vtp(const Sim *s, const char *path)
{
    const Particles *P = &s->P;
    int m = 0;
    for (int i = 0; i < P->n; i++) m += P->kind[i] != KIND_REMOVED;
    float *pts = sph_alloc(sizeof(float) * 3 * (size_t)(m + 1), "a snapshot");
    float *vel = sph_alloc(sizeof(float) * 3 * (size_t)(m + 1), "a snapshot");
    float *pr = sph_alloc(sizeof(float) * (size_t)(m + 1), "a snapshot");
    float *rho = sph_alloc(sizeof(float) * (size_t)(m + 1), "a snapshot");
    int32_t *kind = sph_alloc(sizeof(int32_t) * (size_t)(m + 1), "a snapshot");
    int64_t *id = sph_alloc(sizeof(int64_t) * (size_t)(m + 1), "a snapshot");
    int64_t *conn = sph_alloc(sizeof(int64_t) * (size_t)(m + 1), "a snapshot");
    /* with refinement boxes (refine.c) each particle's smoothing length and mass too */
    float *hs = s->varh ? sph_alloc(sizeof(float) * (size_t)(m + 1), "a snapshot") : NULL;
    float *ms = s->varh ? sph_alloc(sizeof(float) * (size_t)(m + 1), "a snapshot") : NULL;
    const double rho0 = s->sc.rho0;
    int k = 0;
    for (int i = 0; i < P->n; i++) {
        if (P->kind[i] == KIND_REMOVED) continue;
        pts[3 * k] = (float)P->x[i], pts[3 * k + 1] = (float)P->y[i], pts[3 * k + 2] = 0.0f;
        vel[3 * k] = (float)P->vx[i], vel[3 * k + 1] = (float)P->vy[i], vel[3 * k + 2] = 0.0f;
        rho[k] = (float)P->rho[i];
        pr[k] = (float)eos_pressure(P->rho[i], rho0, s->B, s->sc.gamma); /* Eq. 7 */
        kind[k] = P->kind[i];
        id[k] = P->id[i];
        if (hs) hs[k] = (float)P->hs[i], ms[k] = (float)P->msph[i];
        conn[k] = k;
        k++;
    }
    char tmp[SPH_MAX_PATH + 32];
    snprintf(tmp, sizeof tmp, "%s.tmp", path);
    FILE *f = fopen(tmp, "wb");
    if (!f) {
        free(pts), free(vel), free(pr), free(rho), free(kind), free(id), free(conn), free(hs), free(ms);
        return -1;
    }
    errno = 0;
    fprintf(f, "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\" "
               "header_type=\"UInt64\">\n<PolyData>\n<Piece NumberOfPoints=\"%d\" NumberOfVerts=\"%d\" "
               "NumberOfLines=\"0\" NumberOfStrips=\"0\" NumberOfPolys=\"0\">\n", m, m);
    fprintf(f, "<PointData Scalars=\"pressure\" Vectors=\"velocity\">\n");
    fprintf(f, "<DataArray type=\"Float32\" Name=\"velocity\" NumberOfComponents=\"3\" format=\"binary\">\n");
    b64_block(f, vel, sizeof(float) * 3 * (size_t)m);
    fprintf(f, "\n</DataArray>\n<DataArray type=\"Float32\" Name=\"pressure\" format=\"binary\">\n");
    b64_block(f, pr, sizeof(float) * (size_t)m);
    fprintf(f, "\n</DataArray>\n<DataArray type=\"Float32\" Name=\"density\" format=\"binary\">\n");
    b64_block(f, rho, sizeof(float) * (size_t)m);
    fprintf(f, "\n</DataArray>\n<DataArray type=\"Int32\" Name=\"kind\" format=\"binary\">\n");
    b64_block(f, kind, sizeof(int32_t) * (size_t)m);
    fprintf(f, "\n</DataArray>\n<DataArray type=\"Int64\" Name=\"id\" format=\"binary\">\n");
    b64_block(f, id, sizeof(int64_t) * (size_t)m);
    if (hs) {
        fprintf(f, "\n</DataArray>\n<DataArray type=\"Float32\" Name=\"h\" format=\"binary\">\n");
        b64_block(f, hs, sizeof(float) * (size_t)m);
        fprintf(f, "\n</DataArray>\n<DataArray type=\"Float32\" Name=\"mass\" format=\"binary\">\n");
        b64_block(f, ms, sizeof(float) * (size_t)m);
    }
    fprintf(f, "\n</DataArray>\n</PointData>\n<Points>\n"
               "<DataArray type=\"Float32\" Name=\"Points\" NumberOfComponents=\"3\" format=\"binary\">\n");
    b64_block(f, pts, sizeof(float) * 3 * (size_t)m);
    fprintf(f, "\n</DataArray>\n</Points>\n<Verts>\n"
               "<DataArray type=\"Int64\" Name=\"connectivity\" format=\"binary\">\n");
    b64_block(f, conn, sizeof(int64_t) * (size_t)m);
    for (int i = 0; i < m; i++) conn[i] = i + 1;
    fprintf(f, "\n</DataArray>\n<DataArray type=\"Int64\" Name=\"offsets\" format=\"binary\">\n");
    b64_block(f, conn, sizeof(int64_t) * (size_t)m);
    fprintf(f, "\n</DataArray>\n</Verts>\n</Piece>\n</PolyData>\n</VTKFile>\n");
    free(pts), free(vel), free(pr), free(rho), free(kind), free(id), free(conn), free(hs), free(ms);
    return commit(f, tmp, path);
}

int write_pvd(const char *dir, const double *times, int n)
{
    char tmp[SPH_MAX_PATH + 32], path[SPH_MAX_PATH + 32];
    snprintf(path, sizeof path, "%s/series.pvd", dir);
    snprintf(tmp, sizeof tmp, "%s/series.pvd.tmp", dir);
    FILE *f = fopen(tmp, "w");
    if (!f) return -1;
    errno = 0;
    fprintf(f, "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"1.0\" byte_order=\"LittleEndian\">\n"
               "<Collection>\n");
    for (int i = 0; i < n; i++)
        fprintf(f, "<DataSet timestep=\"%.9g\" group=\"\" part=\"0\" file=\"snapshots/particles_%06d.vtp\"/>\n",
                times[i], i);
    fprintf(f, "</Collection>\n</VTKFile>\n");
    return commit(f, tmp, path);
}

void logmsg(Sim *s, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vprintf(fmt, ap);
    va_end(ap);
    fflush(stdout);
    if (s && s->log && !s->log_errno) {
        va_start(ap, fmt);
        errno = 0;
        const int w = vfprintf(s->log, fmt, ap);
        va_end(ap);
        /* a failed write to log.txt stops the run (run.c): errno, or EIO when the stream gives none */
        if (w < 0 || fflush(s->log) != 0) s->log_errno = errno ? errno : EIO;
    }
}
