/* scene.c: read and check the resolved scene (RUN/scene.json, sph/SCENE.md) with cJSON.
 * Every error names scene.json and the key: "scene.json: KEY: problem (got VALUE)". */
#define _POSIX_C_SOURCE 200809L /* fstat, fileno */
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include <cjson/cJSON.h>

#include "sph.h"

typedef struct {
    char *err;
    int len;
    int bad;
} Ctx;

static void fail(Ctx *c, const char *key, const char *problem, const cJSON *got)
{
    if (c->bad) return;
    c->bad = 1;
    char *v = got ? cJSON_PrintUnformatted(got) : NULL;
    /* the value is quoted at most 200 characters long, so the message always ends in ")" */
    if (v && strlen(v) > 200) memcpy(v + 197, "...", 4);
    snprintf(c->err, (size_t)c->len, "scene.json: %s: %s (got %s)", key, problem, v ? v : "nothing");
    free(v);
}

static const cJSON *obj(Ctx *c, const cJSON *o, const char *key, const char *path)
{
    const cJSON *v = cJSON_GetObjectItemCaseSensitive(o, key);
    if (!cJSON_IsObject(v)) fail(c, path, "missing or not an object", v);
    return v;
}

static double num(Ctx *c, const cJSON *o, const char *key, const char *path, double lo, double hi, int need,
                  double def)
{
    const cJSON *v = cJSON_GetObjectItemCaseSensitive(o, key);
    if (!v) {
        if (need) fail(c, path, "missing", NULL);
        return def;
    }
    if (!cJSON_IsNumber(v)) {
        fail(c, path, "must be a number", v);
        return def;
    }
    double d = v->valuedouble;
    if (!isfinite(d) || d < lo || d > hi) {
        char msg[128];
        snprintf(msg, sizeof msg, "must be in [%g, %g]", lo, hi);
        fail(c, path, msg, v);
    }
    return d;
}

static void str(Ctx *c, const cJSON *o, const char *key, const char *path, char *out, int len, const char *def)
{
    const cJSON *v = cJSON_GetObjectItemCaseSensitive(o, key);
    if (!v && def) {
        snprintf(out, (size_t)len, "%s", def);
        return;
    }
    if (!cJSON_IsString(v)) {
        fail(c, path, "must be a string", v);
        out[0] = '\0';
        return;
    }
    if (strlen(v->valuestring) >= (size_t)len) { /* refused, never cut: a cut name can collide with another */
        char msg[64];
        snprintf(msg, sizeof msg, "too long, at most %d characters", len - 1);
        fail(c, path, msg, v);
        out[0] = '\0';
        return;
    }
    snprintf(out, (size_t)len, "%s", v->valuestring);
}

static int choice(Ctx *c, const cJSON *o, const char *key, const char *path, const SchemeName *tab,
                  const char *def)
{
    char s[SPH_MAX_NAME];
    str(c, o, key, path, s, sizeof s, def);
    if (c->bad) return 0;
    int k = scheme_lookup(tab, s);
    if (k < 0) {
        char list[256], msg[320];
        scheme_list(tab, list, sizeof list);
        snprintf(msg, sizeof msg, "unknown name, expected one of: %s", list);
        fail(c, path, msg, cJSON_GetObjectItemCaseSensitive(o, key));
        return 0;
    }
    return k;
}

/* fixed-length numeric array */
static int vec(Ctx *c, const cJSON *v, const char *path, double *out, int n)
{
    if (!cJSON_IsArray(v) || cJSON_GetArraySize(v) != n) {
        char msg[64];
        snprintf(msg, sizeof msg, "must be an array of %d numbers", n);
        fail(c, path, msg, v);
        return -1;
    }
    for (int i = 0; i < n; i++) {
        const cJSON *e = cJSON_GetArrayItem(v, i);
        if (!cJSON_IsNumber(e) || !isfinite(e->valuedouble)) {
            fail(c, path, "must contain finite numbers", v);
            return -1;
        }
        out[i] = e->valuedouble;
    }
    return 0;
}

/* coordinates are bounded (SPH_MAX_COORD): the cell grid and the sample counts derived from them stay
 * finite and within int (sph/limits.c estimates them before anything is allocated) */
static int coords(Ctx *c, const cJSON *v, const char *path, const double *x, int n)
{
    for (int i = 0; i < n; i++)
        if (fabs(x[i]) > SPH_MAX_COORD) {
            char msg[96];
            snprintf(msg, sizeof msg, "coordinates must be within [-%g, %g] m", SPH_MAX_COORD, SPH_MAX_COORD);
            fail(c, path, msg, v);
            return -1;
        }
    return 0;
}

/* array of [x, y] points */
static double *points(Ctx *c, const cJSON *v, const char *path, int minpts, int *np)
{
    *np = 0;
    if (!cJSON_IsArray(v) || cJSON_GetArraySize(v) < minpts) {
        char msg[64];
        snprintf(msg, sizeof msg, "must be an array of at least %d [x, y] points", minpts);
        fail(c, path, msg, v);
        return NULL;
    }
    int n = cJSON_GetArraySize(v);
    double *p = sph_alloc(sizeof(double) * 2 * (size_t)n, path);
    for (int i = 0; i < n; i++)
        if (vec(c, cJSON_GetArrayItem(v, i), path, p + 2 * i, 2) || coords(c, cJSON_GetArrayItem(v, i), path, p + 2 * i, 2)) {
            free(p);
            return NULL;
        }
    *np = n;
    return p;
}

static const cJSON *list(Ctx *c, const cJSON *root, const char *key, int need)
{
    const cJSON *v = cJSON_GetObjectItemCaseSensitive(root, key);
    if (!v) {
        if (need) fail(c, key, "missing", NULL);
        return NULL;
    }
    if (!cJSON_IsArray(v)) fail(c, key, "must be an array", v);
    return v;
}

static void item_name(Ctx *c, const cJSON *e, const char *key, int i, char *out)
{
    char path[96];
    snprintf(path, sizeof path, "%s[%d].name", key, i);
    str(c, e, "name", path, out, SPH_MAX_NAME, "");
}

/* printable copy of at most n bytes of s (the JSON near a parse error may hold any byte) */
static void printable(char *out, const char *s, size_t n)
{
    size_t k = 0;
    for (; k < n && s[k]; k++) out[k] = (s[k] >= 0x20 && s[k] < 0x7f) ? s[k] : '?';
    out[k] = '\0';
}

/* a probe name is a column of probes.csv: no separator, quote or control character, not empty, not the
 * name of another column */
static void probe_name_ok(Ctx *c, const cJSON *e, int i, const Scene *sc)
{
    static const char *const FIXED[] = {"t", "step", "dt", "n_fluid", "n_injected", "n_removed", "n_lost", "ekin",
                                        "vmax", "rho_err", "energy"};
    if (c->bad) return;
    const char *nm = sc->probes[i].name;
    char path[64];
    snprintf(path, sizeof path, "probes[%d].name", i);
    const cJSON *got = cJSON_GetObjectItemCaseSensitive(e, "name");
    if (!nm[0]) {
        fail(c, path, "must be a non-empty column name for probes.csv", got);
        return;
    }
    for (const unsigned char *q = (const unsigned char *)nm; *q; q++)
        if (*q < 0x20 || *q == 0x7f || *q == ',' || *q == '"') {
            fail(c, path, "must not hold a comma, a double quote or a control character (it is a probes.csv column)", got);
            return;
        }
    for (size_t k = 0; k < sizeof FIXED / sizeof *FIXED; k++)
        if (!strcmp(nm, FIXED[k])) {
            fail(c, path, "is the name of a fixed probes.csv column", got);
            return;
        }
    for (int j = 0; j < i; j++)
        if (!strcmp(nm, sc->probes[j].name)) {
            fail(c, path, "duplicate probe name (each is a probes.csv column)", got);
            return;
        }
}

/* offset of the first byte that is not well-formed UTF-8 (RFC 3629: no overlongs, no surrogates, at most
 * U+10FFFF), or n: JSON is UTF-8 (RFC 8259), and the names go back out into summary.json and probes.csv */
static size_t utf8_bad(const unsigned char *s, size_t n)
{
    size_t i = 0;
    while (i < n) {
        const unsigned c = s[i];
        size_t k;
        unsigned cp;
        if (c < 0x80) {
            i++;
            continue;
        }
        if (c >= 0xc2 && c <= 0xdf) k = 1, cp = c & 0x1f;
        else if (c >= 0xe0 && c <= 0xef) k = 2, cp = c & 0x0f;
        else if (c >= 0xf0 && c <= 0xf4) k = 3, cp = c & 0x07;
        else return i;
        for (size_t j = 1; j <= k; j++) {
            if (i + j >= n || (s[i + j] & 0xc0) != 0x80) return i;
            cp = cp << 6 | (s[i + j] & 0x3f);
        }
        if ((k == 2 && (cp < 0x800 || (cp >= 0xd800 && cp <= 0xdfff))) || (k == 3 && (cp < 0x10000 || cp > 0x10ffff)))
            return i;
        i += k + 1;
    }
    return n;
}

int scene_load(const char *path, Scene *sc, char *err, int errlen)
{
    memset(sc, 0, sizeof *sc);
    Ctx c = {err, errlen, 0};
    FILE *f = fopen(path, "rb");
    if (!f) {
        snprintf(err, (size_t)errlen, "scene.json: cannot open %s (%s)", path, strerror(errno));
        return 2;
    }
    /* a directory, a FIFO or a device (/dev/zero) is not a scene; the size is bounded before reading */
    struct stat stt;
    if (fstat(fileno(f), &stt) != 0 || !S_ISREG(stt.st_mode)) {
        snprintf(err, (size_t)errlen, "scene.json: not a regular file (got %s)", path);
        fclose(f);
        return 2;
    }
    if (stt.st_size > SPH_MAX_SCENE_BYTES) {
        snprintf(err, (size_t)errlen, "scene.json: file too large, at most %d bytes (got %lld bytes)",
                 SPH_MAX_SCENE_BYTES, (long long)stt.st_size);
        fclose(f);
        return 2;
    }
    const size_t len = (size_t)stt.st_size;
    char *buf = sph_alloc(len + 1, "scene.json");
    const size_t got = fread(buf, 1, len, f);
    const int rerr = ferror(f);
    fclose(f);
    if (rerr || got != len) {
        snprintf(err, (size_t)errlen, "scene.json: byte %zu: read error (got %zu of %zu bytes of %s)", got, got, len,
                 path);
        free(buf);
        return 2;
    }
    buf[got] = '\0';
    if (strlen(buf) != got) {
        snprintf(err, (size_t)errlen, "scene.json: byte %zu: not valid JSON, a NUL byte (got %zu bytes)", strlen(buf),
                 got);
        free(buf);
        return 2;
    }
    const size_t bad8 = utf8_bad((const unsigned char *)buf, got);
    if (bad8 < got) {
        char near[48];
        printable(near, buf + bad8, 40);
        snprintf(err, (size_t)errlen, "scene.json: byte %zu: not valid UTF-8 (got \"%s\")", bad8, near);
        free(buf);
        return 2;
    }
    const char *end = NULL;
    /* length + 1 takes in the NUL, so that text after the JSON value is refused */
    cJSON *root = cJSON_ParseWithLengthOpts(buf, got + 1, &end, 1);
    if (!root) {
        /* the text near the error is copied before the buffer is freed */
        char near[48];
        size_t off = end && end >= buf && end <= buf + got ? (size_t)(end - buf) : 0;
        printable(near, buf + off, 40);
        snprintf(err, (size_t)errlen, "scene.json: byte %zu: not valid JSON (got \"%s\")", off, near);
        free(buf);
        return 2;
    }
    free(buf);
    if (!cJSON_IsObject(root)) {
        fail(&c, "scene.json", "must be a JSON object", root);
        cJSON_Delete(root);
        return 2;
    }
    char fmt[64];
    str(&c, root, "format", "format", fmt, sizeof fmt, NULL);
    if (!c.bad && strcmp(fmt, "weirlab-sph-scene/1") != 0)
        fail(&c, "format", "unsupported format, expected \"weirlab-sph-scene/1\"",
             cJSON_GetObjectItemCaseSensitive(root, "format"));
    str(&c, root, "name", "name", sc->name, sizeof sc->name, "run");
    str(&c, root, "source", "source", sc->source, sizeof sc->source, "");

    const cJSON *ph = obj(&c, root, "physics", "physics");
    if (!c.bad) {
        sc->rho0 = num(&c, ph, "rho0", "physics.rho0", 1e-3, 1e6, 0, 1000.0);
        const cJSON *g = cJSON_GetObjectItemCaseSensitive(ph, "gravity");
        if (g) {
            if (vec(&c, g, "physics.gravity", sc->g, 2) == 0 && hypot(sc->g[0], sc->g[1]) > 1e4)
                fail(&c, "physics.gravity", "|g| must be at most 1e4 m/s^2", g);
        } else {
            sc->g[0] = 0.0, sc->g[1] = -9.81;
        }
        sc->gamma = num(&c, ph, "gamma", "physics.gamma", 1.0, 20.0, 0, 7.0);
        sc->c0_in = num(&c, ph, "c0", "physics.c0", 0.0, 1e5, 0, 0.0);
        sc->c0_vmax = num(&c, ph, "c0_vmax", "physics.c0_vmax", 0.0, 1e4, 0, 0.0);
        sc->nu = num(&c, ph, "nu", "physics.nu", 0.0, 1e3, 0, 1e-6);
    }
    const cJSON *nm = obj(&c, root, "numerics", "numerics");
    if (!c.bad) {
        str(&c, nm, "preset", "numerics.preset", sc->preset, sizeof sc->preset, "custom");
        sc->dx = num(&c, nm, "dx", "numerics.dx", 1e-5, 10.0, 1, 0.0);
        if (!c.bad && sc->dx <= 0) fail(&c, "numerics.dx", "must be > 0", cJSON_GetObjectItem(nm, "dx"));
        sc->h_over_dx = num(&c, nm, "h_over_dx", "numerics.h_over_dx", 0.8, 3.0, 0, 1.3);
        sc->cfl = num(&c, nm, "cfl", "numerics.cfl", 1e-3, 1.0, 0, 0.2);
        sc->kernel = (KernelKind)choice(&c, nm, "kernel", "numerics.kernel", KERNEL_NAMES, "cubic_spline");
        sc->visc = (ViscKind)choice(&c, nm, "viscosity", "numerics.viscosity", VISC_NAMES, "artificial");
        sc->alpha = num(&c, nm, "alpha", "numerics.alpha", 0.0, 10.0, 0, 0.1);
        sc->beta = num(&c, nm, "beta", "numerics.beta", 0.0, 10.0, 0, 0.0);
        sc->boundary = (BoundaryKind)choice(&c, nm, "boundary", "numerics.boundary", BOUNDARY_NAMES, "repulsive");
        sc->density = (DensityKind)choice(&c, nm, "density", "numerics.density", DENSITY_NAMES, "continuity");
        sc->delta = num(&c, nm, "delta", "numerics.delta", 0.0, 1.0, 0, 0.1);
        sc->wall_contact = num(&c, nm, "wall_contact", "numerics.wall_contact", 0.0, 0.5, 0, 0.0);
        sc->volume_relax = num(&c, nm, "volume_relax", "numerics.volume_relax", 0.0, 1e6, 0, 0.0);
        sc->integrator = (IntegratorKind)choice(&c, nm, "integrator", "numerics.integrator", INTEGRATOR_NAMES, "rk2");
        sc->smoothing = (SmoothingKind)choice(&c, nm, "smoothing_length", "numerics.smoothing_length",
                                              SMOOTHING_NAMES, "constant");
    }
    /* health checks (health.c): optional table, defaults as in SCENE.md */
    sc->chk_energy = 0.01, sc->chk_mach = 1.0, sc->chk_density = 0.2;
    const cJSON *ck = cJSON_GetObjectItemCaseSensitive(root, "checks");
    if (!c.bad && ck) {
        if (!cJSON_IsObject(ck)) fail(&c, "checks", "must be an object", ck);
        else {
            sc->chk_energy = num(&c, ck, "energy_gain", "checks.energy_gain", 1e-6, 1e3, 0, 0.01);
            sc->chk_mach = num(&c, ck, "mach", "checks.mach", 1e-3, 1e3, 0, 1.0);
            sc->chk_density = num(&c, ck, "density_error", "checks.density_error", 1e-6, 1e3, 0, 0.2);
        }
    }
    const cJSON *rn = obj(&c, root, "run", "run");
    if (!c.bad) {
        sc->t_end = num(&c, rn, "t_end", "run.t_end", 0.0, 1e6, 1, 0.0);
        sc->snapshot_interval = num(&c, rn, "snapshot_interval", "run.snapshot_interval", 1e-6, 1e6, 0, 0.05);
        sc->probe_interval = num(&c, rn, "probe_interval", "run.probe_interval", 1e-7, 1e6, 0, 0.01);
        const cJSON *us = cJSON_GetObjectItemCaseSensitive(rn, "until_steady");
        if (us && !cJSON_IsBool(us)) fail(&c, "run.until_steady", "must be true or false", us);
        sc->until_steady = us ? cJSON_IsTrue(us) : 0;
        const cJSON *st = cJSON_GetObjectItemCaseSensitive(rn, "steady");
        sc->steady_window = 2.0, sc->steady_tol = 0.003, sc->steady_tmin = 4.0;
        snprintf(sc->steady_probe, sizeof sc->steady_probe, "head");
        if (st) {
            if (!cJSON_IsObject(st)) fail(&c, "run.steady", "must be an object", st);
            else {
                str(&c, st, "probe", "run.steady.probe", sc->steady_probe, sizeof sc->steady_probe, "head");
                sc->steady_window = num(&c, st, "window", "run.steady.window", 1e-6, 1e6, 0, 2.0);
                sc->steady_tol = num(&c, st, "tol", "run.steady.tol", 1e-12, 1e3, 0, 0.003);
                sc->steady_tmin = num(&c, st, "t_min", "run.steady.t_min", 0.0, 1e6, 0, 4.0);
            }
        }
    }
    const cJSON *dom = cJSON_GetObjectItemCaseSensitive(root, "domain");
    if (!c.bad && vec(&c, dom, "domain", sc->domain, 4) == 0 && coords(&c, dom, "domain", sc->domain, 4) == 0 &&
        (sc->domain[2] <= sc->domain[0] || sc->domain[3] <= sc->domain[1]))
        fail(&c, "domain", "must be [xmin, ymin, xmax, ymax] with xmax > xmin and ymax > ymin", dom);

    const cJSON *fl = list(&c, root, "fluid", 1);
    if (!c.bad) {
        sc->nfluids = cJSON_GetArraySize(fl);
        if (sc->nfluids == 0) fail(&c, "fluid", "no fluid region", fl);
        sc->fluids = sph_calloc((size_t)sc->nfluids + 1, sizeof(FluidRegion), "fluid");
        for (int i = 0; i < sc->nfluids && !c.bad; i++) {
            const cJSON *e = cJSON_GetArrayItem(fl, i);
            char p[96];
            FluidRegion *r = &sc->fluids[i];
            item_name(&c, e, "fluid", i, r->name);
            snprintf(p, sizeof p, "fluid[%d].polygon", i);
            r->poly = points(&c, cJSON_GetObjectItemCaseSensitive(e, "polygon"), p, 3, &r->nv);
            snprintf(p, sizeof p, "fluid[%d].velocity", i);
            const cJSON *v = cJSON_GetObjectItemCaseSensitive(e, "velocity");
            if (v) vec(&c, v, p, r->vel, 2);
            snprintf(p, sizeof p, "fluid[%d].free_surface", i);
            r->free_surface = num(&c, e, "free_surface", p, -1e6, 1e6, 1, 0.0);
        }
    }
    const cJSON *wl = list(&c, root, "walls", 0);
    if (!c.bad && wl) {
        sc->nwalls = cJSON_GetArraySize(wl);
        sc->walls = sph_calloc((size_t)sc->nwalls + 1, sizeof(Wall), "walls");
        for (int i = 0; i < sc->nwalls && !c.bad; i++) {
            const cJSON *e = cJSON_GetArrayItem(wl, i);
            char p[96];
            item_name(&c, e, "walls", i, sc->walls[i].name);
            snprintf(p, sizeof p, "walls[%d].polyline", i);
            sc->walls[i].pts = points(&c, cJSON_GetObjectItemCaseSensitive(e, "polyline"), p, 2, &sc->walls[i].nv);
        }
    }
    const cJSON *il = list(&c, root, "inlets", 0);
    if (!c.bad && il) {
        sc->ninlets = cJSON_GetArraySize(il);
        /* a buffer particle stores its inlet in an int8_t (sph.h) */
        if (sc->ninlets > SPH_MAX_INLETS) fail(&c, "inlets", "too many inlets (at most 127)", il);
        sc->inlets = sph_calloc((size_t)sc->ninlets + 1, sizeof(Inlet), "inlets");
        for (int i = 0; i < sc->ninlets && !c.bad; i++) {
            const cJSON *e = cJSON_GetArrayItem(il, i);
            Inlet *in = &sc->inlets[i];
            char p[96];
            item_name(&c, e, "inlets", i, in->name);
            snprintf(p, sizeof p, "inlets[%d].p0", i);
            if (vec(&c, cJSON_GetObjectItemCaseSensitive(e, "p0"), p, in->p0, 2) == 0)
                coords(&c, cJSON_GetObjectItemCaseSensitive(e, "p0"), p, in->p0, 2);
            snprintf(p, sizeof p, "inlets[%d].p1", i);
            if (vec(&c, cJSON_GetObjectItemCaseSensitive(e, "p1"), p, in->p1, 2) == 0)
                coords(&c, cJSON_GetObjectItemCaseSensitive(e, "p1"), p, in->p1, 2);
            snprintf(p, sizeof p, "inlets[%d].normal", i);
            vec(&c, cJSON_GetObjectItemCaseSensitive(e, "normal"), p, in->normal, 2);
            snprintf(p, sizeof p, "inlets[%d].q", i);
            in->q = num(&c, e, "q", p, 0.0, 1e4, 1, 0.0);
            snprintf(p, sizeof p, "inlets[%d].free_surface", i);
            in->free_surface = num(&c, e, "free_surface", p, -1e6, 1e6, 1, 0.0);
            in->level = in->free_surface;
            const cJSON *fo = cJSON_GetObjectItemCaseSensitive(e, "follow_level");
            snprintf(p, sizeof p, "inlets[%d].follow_level", i);
            if (fo && !cJSON_IsBool(fo)) fail(&c, p, "must be true or false", fo);
            in->follow_level = fo ? cJSON_IsTrue(fo) : 0;
            if (in->follow_level && fabs(in->normal[1]) > 1e-12)
                fail(&c, p, "needs a vertical inlet segment (a horizontal normal)", fo);
            if (c.bad) break;
            double L = hypot(in->p1[0] - in->p0[0], in->p1[1] - in->p0[1]);
            double nn = hypot(in->normal[0], in->normal[1]);
            snprintf(p, sizeof p, "inlets[%d].p1", i);
            if (L <= 0) fail(&c, p, "segment has zero length", cJSON_GetObjectItemCaseSensitive(e, "p1"));
            snprintf(p, sizeof p, "inlets[%d].normal", i);
            if (fabs(nn - 1.0) > 1e-6)
                fail(&c, p, "must be a unit vector", cJSON_GetObjectItemCaseSensitive(e, "normal"));
            in->speed = L > 0 ? in->q / L : 0.0;
        }
    }
    const cJSON *ol = list(&c, root, "outlets", 0);
    if (!c.bad && ol) {
        sc->noutlets = cJSON_GetArraySize(ol);
        /* every fluid particle is tested against every outlet at every step */
        if (sc->noutlets > SPH_MAX_OUTLETS) fail(&c, "outlets", "too many outlets (at most 1000)", ol);
        sc->outlets = sph_calloc((size_t)sc->noutlets + 1, sizeof(Outlet), "outlets");
        for (int i = 0; i < sc->noutlets && !c.bad; i++) {
            const cJSON *e = cJSON_GetArrayItem(ol, i);
            char p[96];
            item_name(&c, e, "outlets", i, sc->outlets[i].name);
            snprintf(p, sizeof p, "outlets[%d].box", i);
            const cJSON *b = cJSON_GetObjectItemCaseSensitive(e, "box");
            double *bx = sc->outlets[i].box;
            if (vec(&c, b, p, bx, 4) == 0 && coords(&c, b, p, bx, 4) == 0 && (bx[2] <= bx[0] || bx[3] <= bx[1]))
                fail(&c, p, "must be [xmin, ymin, xmax, ymax] with max > min", b);
        }
    }
    const cJSON *pl = list(&c, root, "probes", 0);
    if (!c.bad && pl) {
        sc->nprobes = cJSON_GetArraySize(pl);
        if (sc->nprobes > SPH_MAX_PROBES) fail(&c, "probes", "too many probes (at most 16)", pl);
        for (int i = 0; i < sc->nprobes && !c.bad; i++) {
            const cJSON *e = cJSON_GetArrayItem(pl, i);
            char p[96];
            item_name(&c, e, "probes", i, sc->probes[i].name);
            probe_name_ok(&c, e, i, sc);
            snprintf(p, sizeof p, "probes[%d].x", i);
            sc->probes[i].x = num(&c, e, "x", p, -1e6, 1e6, 1, 0.0);
        }
    }
    if (!c.bad && sc->until_steady) {
        int found = 0;
        for (int i = 0; i < sc->nprobes; i++) found |= strcmp(sc->probes[i].name, sc->steady_probe) == 0;
        if (!found)
            fail(&c, "run.steady.probe", "names no probe in probes",
                 cJSON_GetObjectItemCaseSensitive(cJSON_GetObjectItemCaseSensitive(rn, "steady"), "probe"));
    }
    cJSON_Delete(root);
    return c.bad ? 2 : 0;
}

void scene_free(Scene *sc)
{
    for (int i = 0; i < sc->nfluids; i++) free(sc->fluids[i].poly);
    for (int i = 0; i < sc->nwalls; i++) free(sc->walls[i].pts);
    free(sc->fluids);
    free(sc->walls);
    free(sc->inlets);
    free(sc->outlets);
    memset(sc, 0, sizeof *sc);
}
