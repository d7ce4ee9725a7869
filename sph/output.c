/* output.c: VTK XML PolyData snapshots (binary, base64 inline), the series.pvd collection (written to a
 * temporary file then renamed, so it is always complete), and the log. */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "sph.h"

static const char B64[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

/* base64 of (uint64 byte count header + data), the VTK "binary" inline encoding with header_type UInt64 */
static void b64_block(FILE *f, const void *data, size_t nbytes)
{
    size_t tot = nbytes + 8;
    unsigned char *buf = malloc(tot + 3);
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
    float *pts = malloc(sizeof(float) * 3 * (size_t)(m + 1));
    float *vel = malloc(sizeof(float) * 3 * (size_t)(m + 1));
    float *pr = malloc(sizeof(float) * (size_t)(m + 1)), *rho = malloc(sizeof(float) * (size_t)(m + 1));
    int32_t *kind = malloc(sizeof(int32_t) * (size_t)(m + 1));
    int64_t *id = malloc(sizeof(int64_t) * (size_t)(m + 1)), *conn = malloc(sizeof(int64_t) * (size_t)(m + 1));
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
        conn[k] = k;
        k++;
    }
    char tmp[1100];
    snprintf(tmp, sizeof tmp, "%s.tmp", path);
    FILE *f = fopen(tmp, "wb");
    if (!f) return -1;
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
    int ok = fclose(f) == 0;
    free(pts), free(vel), free(pr), free(rho), free(kind), free(id), free(conn);
    if (!ok || rename(tmp, path) != 0) return -1;
    return 0;
}

int write_pvd(const char *dir, const double *times, int n)
{
    char tmp[1100], path[1100];
    snprintf(path, sizeof path, "%s/series.pvd", dir);
    snprintf(tmp, sizeof tmp, "%s/series.pvd.tmp", dir);
    FILE *f = fopen(tmp, "w");
    if (!f) return -1;
    fprintf(f, "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"1.0\" byte_order=\"LittleEndian\">\n"
               "<Collection>\n");
    for (int i = 0; i < n; i++)
        fprintf(f, "<DataSet timestep=\"%.9g\" group=\"\" part=\"0\" file=\"snapshots/particles_%06d.vtp\"/>\n",
                times[i], i);
    fprintf(f, "</Collection>\n</VTKFile>\n");
    if (fclose(f) != 0) return -1;
    return rename(tmp, path);
}

void logmsg(Sim *s, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vprintf(fmt, ap);
    va_end(ap);
    fflush(stdout);
    if (s && s->log) {
        va_start(ap, fmt);
        vfprintf(s->log, fmt, ap);
        va_end(ap);
        fflush(s->log);
    }
}
