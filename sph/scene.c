/* scene.c: read and check the resolved scene (RUN/scene.json, sph/SCENE.md) with cJSON.
 * Every error names scene.json and the key: "scene.json: KEY: problem (got VALUE)".
 * The keys, their kinds and their ranges are the rows of sph/scene_keys.toml, the table the front end
 * validates the scene file against: make build writes them into build/scene_keys.h (sph/schema.py), an
 * X-macro list expanded below into KEYS. check_table() requires every key of the table, refuses any other
 * and checks each value's kind and range from its row; scene_load() then reads the values and checks what
 * lies across keys (names, boxes, unit normals, counts). */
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

/* the rows of scene.json (build/scene_keys.h, generated from sph/scene_keys.toml) */
typedef enum { SK_STR, SK_NUMBER, SK_BOOL, SK_VEC2, SK_BOX, SK_POINTS, SK_OBJECT, SK_ARRAY } KeyKind;
typedef struct {
    const char *key; /* dotted path; "[]" marks the members of an array of objects */
    KeyKind kind;
    double lo, hi;   /* bounds of every number of the value */
    int lo_open;     /* lo excluded */
    int min_points;  /* SK_POINTS: the fewest [x, y] points */
} KeyRow;

static const KeyRow KEYS[] = {
#define SCENE_KEY(key, kind, lo, hi, lo_open, min_points) {key, SK_##kind, lo, hi, lo_open, min_points},
#include "scene_keys.h"
#undef SCENE_KEY
};
#define NKEYS (sizeof KEYS / sizeof *KEYS)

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

/* printable copy of at most n bytes of s (the JSON near a parse error may hold any byte) */
static void printable(char *out, const char *s, size_t n)
{
    size_t k = 0;
    for (; k < n && s[k]; k++) out[k] = (s[k] >= 0x20 && s[k] < 0x7f) ? s[k] : '?';
    out[k] = '\0';
}

static const KeyRow *key_row(const char *key)
{
    for (size_t k = 0; k < NKEYS; k++)
        if (!strcmp(KEYS[k].key, key)) return &KEYS[k];
    return NULL;
}

/* the leaf of `key` when it is a direct member of the table `generic` ("" is the root), else NULL */
static const char *member_of(const char *key, const char *generic)
{
    const size_t n = strlen(generic);
    if (n) {
        if (strncmp(key, generic, n) != 0 || key[n] != '.') return NULL;
        key += n + 1;
    }
    return strchr(key, '.') ? NULL : key;
}

static void join(char *out, size_t len, const char *a, const char *b)
{
    snprintf(out, len, "%s%s%s", a, a[0] ? "." : "", b);
}

static int in_range(const KeyRow *r, double d)
{
    return isfinite(d) && (r->lo_open ? d > r->lo : d >= r->lo) && d <= r->hi;
}

static void range_text(const KeyRow *r, char *out, size_t len)
{
    snprintf(out, len, "%c%g, %g]", r->lo_open ? '(' : '[', r->lo, r->hi);
}

/* an array of n numbers (n < 0: any length), each finite and in the row's range */
static int numbers(Ctx *c, const KeyRow *r, const cJSON *v, const char *path, int n, const cJSON *whole)
{
    if (!cJSON_IsArray(v) || (n >= 0 && cJSON_GetArraySize(v) != n)) {
        char msg[64];
        snprintf(msg, sizeof msg, "must be an array of %d numbers", n);
        fail(c, path, msg, whole);
        return -1;
    }
    for (const cJSON *e = v->child; e; e = e->next) {
        if (!cJSON_IsNumber(e) || !isfinite(e->valuedouble)) {
            fail(c, path, "must contain finite numbers", whole);
            return -1;
        }
        if (!in_range(r, e->valuedouble)) {
            char msg[96], rt[64];
            range_text(r, rt, sizeof rt);
            snprintf(msg, sizeof msg, "every number must be in %s", rt);
            fail(c, path, msg, whole);
            return -1;
        }
    }
    return 0;
}

static void check_table(Ctx *c, const cJSON *o, const char *generic, const char *concrete);

/* one value against its row: kind, shape and range */
static void check_value(Ctx *c, const KeyRow *r, const cJSON *v, const char *path)
{
    char msg[128], rt[64];
    switch (r->kind) {
    case SK_STR:
        if (!cJSON_IsString(v)) fail(c, path, "must be a string", v);
        break;
    case SK_BOOL:
        if (!cJSON_IsBool(v)) fail(c, path, "must be true or false", v);
        break;
    case SK_NUMBER:
        if (!cJSON_IsNumber(v)) {
            fail(c, path, "must be a number", v);
        } else if (!in_range(r, v->valuedouble)) {
            range_text(r, rt, sizeof rt);
            snprintf(msg, sizeof msg, "must be in %s", rt);
            fail(c, path, msg, v);
        }
        break;
    case SK_VEC2:
        numbers(c, r, v, path, 2, v);
        break;
    case SK_BOX:
        numbers(c, r, v, path, 4, v);
        break;
    case SK_POINTS:
        if (!cJSON_IsArray(v) || cJSON_GetArraySize(v) < r->min_points) {
            snprintf(msg, sizeof msg, "must be an array of at least %d [x, y] points", r->min_points);
            fail(c, path, msg, v);
            break;
        }
        for (const cJSON *e = v->child; e && !c->bad; e = e->next) numbers(c, r, e, path, 2, v);
        break;
    case SK_OBJECT:
        if (!cJSON_IsObject(v)) fail(c, path, "must be an object", v);
        else check_table(c, v, r->key, path);
        break;
    case SK_ARRAY: {
        if (!cJSON_IsArray(v)) {
            fail(c, path, "must be an array", v);
            break;
        }
        char g[96], p[224];
        snprintf(g, sizeof g, "%s[]", r->key);
        int i = 0;
        for (const cJSON *e = v->child; e && !c->bad; e = e->next, i++) {
            snprintf(p, sizeof p, "%s[%d]", path, i);
            if (!cJSON_IsObject(e)) fail(c, p, "must be an object", e);
            else check_table(c, e, g, p);
        }
        break;
    }
    }
}

/* the object `o` at schema path `generic` (concrete path `concrete`, for the messages): every key of the
 * table there present and valid (scene.json holds them all, resolved), no other key */
static void check_table(Ctx *c, const cJSON *o, const char *generic, const char *concrete)
{
    char path[192];
    for (size_t k = 0; k < NKEYS && !c->bad; k++) {
        const char *leaf = member_of(KEYS[k].key, generic);
        if (!leaf) continue;
        join(path, sizeof path, concrete, leaf);
        const cJSON *v = cJSON_GetObjectItemCaseSensitive(o, leaf);
        if (!v) fail(c, path, "missing: scene.json gives every key (python -m sph resolve writes them)", NULL);
        else check_value(c, &KEYS[k], v, path);
    }
    for (const cJSON *e = o->child; e && !c->bad; e = e->next) {
        char g[192], name[48];
        join(g, sizeof g, generic, e->string ? e->string : "");
        if (key_row(g)) continue;
        printable(name, e->string ? e->string : "", 40);
        for (char *q = name; *q; q++)
            if (*q == ':') *q = '?';
        join(path, sizeof path, concrete, name);
        fail(c, path, "unknown key (python -m sph scene --help-keys lists the keys)", e);
    }
}

/* a member of a checked object (check_table has required it) */
static const cJSON *get(const cJSON *o, const char *key)
{
    return cJSON_GetObjectItemCaseSensitive(o, key);
}

static double num(const cJSON *o, const char *key)
{
    return get(o, key)->valuedouble;
}

static void vec(const cJSON *v, double *out, int n)
{
    for (int i = 0; i < n; i++) out[i] = cJSON_GetArrayItem(v, i)->valuedouble;
}

/* a checked string, refused when too long for the core */
static void str(Ctx *c, const cJSON *o, const char *key, const char *path, char *out, int len)
{
    const cJSON *v = get(o, key);
    out[0] = '\0';
    if (c->bad) return;
    if (strlen(v->valuestring) >= (size_t)len) { /* refused, never cut: a cut name can collide with another */
        char msg[64];
        snprintf(msg, sizeof msg, "too long, at most %d characters", len - 1);
        fail(c, path, msg, v);
        return;
    }
    snprintf(out, (size_t)len, "%s", v->valuestring);
}

static int choice(Ctx *c, const cJSON *o, const char *key, const char *path, const SchemeName *tab)
{
    char s[SPH_MAX_NAME];
    str(c, o, key, path, s, sizeof s);
    if (c->bad) return 0;
    int k = scheme_lookup(tab, s);
    if (k < 0) {
        char list[256], msg[320];
        scheme_list(tab, list, sizeof list);
        snprintf(msg, sizeof msg, "unknown name, expected one of: %s", list);
        fail(c, path, msg, get(o, key));
        return 0;
    }
    return k;
}

/* a checked array of [x, y] points */
static double *points(const cJSON *v, const char *path, int *np)
{
    const int n = cJSON_GetArraySize(v);
    double *p = sph_alloc(sizeof(double) * 2 * (size_t)n, path);
    int i = 0;
    for (const cJSON *e = v->child; e; e = e->next, i++) vec(e, p + 2 * i, 2);
    *np = n;
    return p;
}

static void item_name(Ctx *c, const cJSON *e, const char *key, int i, char *out)
{
    char path[96];
    snprintf(path, sizeof path, "%s[%d].name", key, i);
    str(c, e, "name", path, out, SPH_MAX_NAME);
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

/* the named boxes of the array `key` (outlets, refine): at most max of them (`what` in the message), each box
 * ordered; their count in *n (0 once the scene is bad) */
static NamedBox *boxes(Ctx *c, const cJSON *arr, const char *key, int max, const char *what, int *n)
{
    *n = cJSON_GetArraySize(arr);
    if (!c->bad && *n > max) {
        char msg[64];
        snprintf(msg, sizeof msg, "too many %s (at most %d)", what, max);
        fail(c, key, msg, arr);
    }
    if (c->bad) *n = 0;
    NamedBox *out = sph_calloc((size_t)*n + 1, sizeof(NamedBox), key);
    for (int i = 0; i < *n && !c->bad; i++) {
        const cJSON *e = cJSON_GetArrayItem(arr, i);
        char p[96];
        item_name(c, e, key, i, out[i].name);
        snprintf(p, sizeof p, "%s[%d].box", key, i);
        double *bx = out[i].box;
        vec(get(e, "box"), bx, 4);
        if (!c->bad && (bx[2] <= bx[0] || bx[3] <= bx[1]))
            fail(c, p, "must be [xmin, ymin, xmax, ymax] with max > min", get(e, "box"));
    }
    if (c->bad) *n = 0;
    return out;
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
    check_table(&c, root, "", "");
    if (c.bad) {
        cJSON_Delete(root);
        return 2;
    }
    char fmt[64];
    str(&c, root, "format", "format", fmt, sizeof fmt);
    if (!c.bad && strcmp(fmt, SCENE_FORMAT) != 0)
        fail(&c, "format", "unsupported format, expected \"" SCENE_FORMAT "\"", get(root, "format"));
    str(&c, root, "name", "name", sc->name, sizeof sc->name);
    str(&c, root, "source", "source", sc->source, sizeof sc->source);

    const cJSON *ph = get(root, "physics");
    sc->rho0 = num(ph, "rho0");
    vec(get(ph, "gravity"), sc->g, 2);
    const double g_max = key_row("physics.gravity")->hi;
    if (!c.bad && hypot(sc->g[0], sc->g[1]) > g_max) {
        char msg[64];
        snprintf(msg, sizeof msg, "|g| must be at most %g m/s^2", g_max);
        fail(&c, "physics.gravity", msg, get(ph, "gravity"));
    }
    sc->gamma = num(ph, "gamma");
    sc->c0_in = num(ph, "c0");
    sc->c0_vmax = num(ph, "c0_vmax");
    sc->nu = num(ph, "nu");

    const cJSON *nm = get(root, "numerics");
    str(&c, nm, "preset", "numerics.preset", sc->preset, sizeof sc->preset);
    sc->dx = num(nm, "dx");
    sc->h_over_dx = num(nm, "h_over_dx");
    sc->cfl = num(nm, "cfl");
    sc->kernel = (KernelKind)choice(&c, nm, "kernel", "numerics.kernel", KERNEL_NAMES);
    sc->visc = (ViscKind)choice(&c, nm, "viscosity", "numerics.viscosity", VISC_NAMES);
    sc->alpha = num(nm, "alpha");
    sc->beta = num(nm, "beta");
    sc->boundary = (BoundaryKind)choice(&c, nm, "boundary", "numerics.boundary", BOUNDARY_NAMES);
    sc->density = (DensityKind)choice(&c, nm, "density", "numerics.density", DENSITY_NAMES);
    sc->delta = num(nm, "delta");
    sc->wall_contact = num(nm, "wall_contact");
    sc->integrator = (IntegratorKind)choice(&c, nm, "integrator", "numerics.integrator", INTEGRATOR_NAMES);
    sc->smoothing = (SmoothingKind)choice(&c, nm, "smoothing_length", "numerics.smoothing_length", SMOOTHING_NAMES);

    /* health checks (health.c, SCENE.md "Health checks") */
    const cJSON *ck = get(root, "checks");
    sc->chk_energy = num(ck, "energy_gain");
    sc->chk_mach = num(ck, "mach");
    sc->chk_density = num(ck, "density_error");

    const cJSON *rn = get(root, "run");
    sc->t_end = num(rn, "t_end");
    sc->snapshot_interval = num(rn, "snapshot_interval");
    sc->probe_interval = num(rn, "probe_interval");
    sc->until_steady = cJSON_IsTrue(get(rn, "until_steady"));
    const cJSON *st = get(rn, "steady");
    str(&c, st, "probe", "run.steady.probe", sc->steady_probe, sizeof sc->steady_probe);
    sc->steady_window = num(st, "window");
    sc->steady_tol = num(st, "tol");
    sc->steady_tmin = num(st, "t_min");

    const cJSON *dom = get(root, "domain");
    vec(dom, sc->domain, 4);
    if (!c.bad && (sc->domain[2] <= sc->domain[0] || sc->domain[3] <= sc->domain[1]))
        fail(&c, "domain", "must be [xmin, ymin, xmax, ymax] with xmax > xmin and ymax > ymin", dom);

    const cJSON *fl = get(root, "fluid");
    sc->nfluids = cJSON_GetArraySize(fl);
    if (!c.bad && sc->nfluids == 0) fail(&c, "fluid", "no fluid region", fl);
    sc->fluids = sph_calloc((size_t)sc->nfluids + 1, sizeof(FluidRegion), "fluid");
    for (int i = 0; i < sc->nfluids && !c.bad; i++) {
        const cJSON *e = cJSON_GetArrayItem(fl, i);
        FluidRegion *r = &sc->fluids[i];
        item_name(&c, e, "fluid", i, r->name);
        r->poly = points(get(e, "polygon"), "fluid", &r->nv);
        vec(get(e, "velocity"), r->vel, 2);
        r->free_surface = num(e, "free_surface");
    }
    const cJSON *wl = get(root, "walls");
    sc->nwalls = cJSON_GetArraySize(wl);
    sc->walls = sph_calloc((size_t)sc->nwalls + 1, sizeof(Wall), "walls");
    for (int i = 0; i < sc->nwalls && !c.bad; i++) {
        const cJSON *e = cJSON_GetArrayItem(wl, i);
        item_name(&c, e, "walls", i, sc->walls[i].name);
        sc->walls[i].pts = points(get(e, "polyline"), "walls", &sc->walls[i].nv);
    }
    const cJSON *il = get(root, "inlets");
    sc->ninlets = cJSON_GetArraySize(il);
    /* a buffer particle stores its inlet in an int8_t (sph.h) */
    if (!c.bad && sc->ninlets > SPH_MAX_INLETS) {
        char msg[64];
        snprintf(msg, sizeof msg, "too many inlets (at most %d)", SPH_MAX_INLETS);
        fail(&c, "inlets", msg, il);
    }
    if (c.bad) sc->ninlets = 0;
    sc->inlets = sph_calloc((size_t)sc->ninlets + 1, sizeof(Inlet), "inlets");
    for (int i = 0; i < sc->ninlets && !c.bad; i++) {
        const cJSON *e = cJSON_GetArrayItem(il, i);
        Inlet *in = &sc->inlets[i];
        char p[96];
        item_name(&c, e, "inlets", i, in->name);
        vec(get(e, "p0"), in->p0, 2);
        vec(get(e, "p1"), in->p1, 2);
        vec(get(e, "normal"), in->normal, 2);
        in->q = num(e, "q");
        in->free_surface = num(e, "free_surface");
        in->level = in->free_surface;
        in->follow_level = cJSON_IsTrue(get(e, "follow_level"));
        snprintf(p, sizeof p, "inlets[%d].follow_level", i);
        if (!c.bad && in->follow_level && fabs(in->normal[1]) > 1e-12)
            fail(&c, p, "needs a vertical inlet segment (a horizontal normal)", get(e, "follow_level"));
        if (c.bad) break;
        double L = hypot(in->p1[0] - in->p0[0], in->p1[1] - in->p0[1]);
        double nn = hypot(in->normal[0], in->normal[1]);
        snprintf(p, sizeof p, "inlets[%d].p1", i);
        if (L <= 0) fail(&c, p, "segment has zero length", get(e, "p1"));
        snprintf(p, sizeof p, "inlets[%d].normal", i);
        if (fabs(nn - 1.0) > 1e-6) fail(&c, p, "must be a unit vector", get(e, "normal"));
        in->speed = L > 0 ? in->q / L : 0.0;
    }
    /* every fluid particle is tested against every outlet at every step */
    sc->outlets = boxes(&c, get(root, "outlets"), "outlets", SPH_MAX_OUTLETS, "outlets", &sc->noutlets);
    sc->refine = boxes(&c, get(root, "refine"), "refine", SPH_MAX_REFINE, "refinement boxes", &sc->nrefine);
    /* the fine level's walls are dynamic boundary particles (refine.c); the other treatments have no fine level */
    if (!c.bad && sc->nrefine > 0 && sc->boundary != BOUNDARY_DYNAMIC) {
        fail(&c, "refine", "needs numerics.boundary = \"dynamic\" (the refined walls are dynamic boundary particles)",
             get(root, "refine"));
        sc->nrefine = 0;
    }
    const cJSON *pl = get(root, "probes");
    sc->nprobes = cJSON_GetArraySize(pl);
    if (!c.bad && sc->nprobes > SPH_MAX_PROBES) {
        char msg[64];
        snprintf(msg, sizeof msg, "too many probes (at most %d)", SPH_MAX_PROBES);
        fail(&c, "probes", msg, pl);
    }
    if (c.bad) sc->nprobes = 0;
    for (int i = 0; i < sc->nprobes && !c.bad; i++) {
        const cJSON *e = cJSON_GetArrayItem(pl, i);
        item_name(&c, e, "probes", i, sc->probes[i].name);
        probe_name_ok(&c, e, i, sc);
        sc->probes[i].x = num(e, "x");
    }
    if (!c.bad && sc->until_steady) {
        int found = 0;
        for (int i = 0; i < sc->nprobes; i++) found |= strcmp(sc->probes[i].name, sc->steady_probe) == 0;
        if (!found) fail(&c, "run.steady.probe", "names no probe in probes", get(st, "probe"));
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
    free(sc->refine);
    memset(sc, 0, sizeof *sc);
}
