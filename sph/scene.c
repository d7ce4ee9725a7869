/* scene.c: read and check the resolved scene (RUN/scene.json, sph/SCENE.md) with cJSON.
 * Every error names scene.json and the key: "scene.json: KEY: problem (got VALUE)". */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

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
    double *p = malloc(sizeof(double) * 2 * (size_t)n);
    for (int i = 0; i < n; i++)
        if (vec(c, cJSON_GetArrayItem(v, i), path, p + 2 * i, 2)) {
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

int scene_load(const char *path, Scene *sc, char *err, int errlen)
{
    memset(sc, 0, sizeof *sc);
    Ctx c = {err, errlen, 0};
    FILE *f = fopen(path, "rb");
    if (!f) {
        snprintf(err, (size_t)errlen, "%s: cannot open", path);
        return 2;
    }
    fseek(f, 0, SEEK_END);
    long len = ftell(f);
    fseek(f, 0, SEEK_SET);
    char *buf = malloc((size_t)len + 1);
    size_t got = fread(buf, 1, (size_t)len, f);
    fclose(f);
    buf[got] = '\0';
    cJSON *root = cJSON_Parse(buf);
    free(buf);
    if (!root) {
        const char *e = cJSON_GetErrorPtr();
        snprintf(err, (size_t)errlen, "scene.json: not valid JSON near: %.40s", e ? e : "?");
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
        if (g) vec(&c, g, "physics.gravity", sc->g, 2);
        else sc->g[0] = 0.0, sc->g[1] = -9.81;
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
    if (!c.bad && vec(&c, dom, "domain", sc->domain, 4) == 0 &&
        (sc->domain[2] <= sc->domain[0] || sc->domain[3] <= sc->domain[1]))
        fail(&c, "domain", "must be [xmin, ymin, xmax, ymax] with xmax > xmin and ymax > ymin", dom);

    const cJSON *fl = list(&c, root, "fluid", 1);
    if (!c.bad) {
        sc->nfluids = cJSON_GetArraySize(fl);
        if (sc->nfluids == 0) fail(&c, "fluid", "no fluid region", fl);
        sc->fluids = calloc((size_t)sc->nfluids + 1, sizeof(FluidRegion));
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
        sc->walls = calloc((size_t)sc->nwalls + 1, sizeof(Wall));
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
        sc->inlets = calloc((size_t)sc->ninlets + 1, sizeof(Inlet));
        for (int i = 0; i < sc->ninlets && !c.bad; i++) {
            const cJSON *e = cJSON_GetArrayItem(il, i);
            Inlet *in = &sc->inlets[i];
            char p[96];
            item_name(&c, e, "inlets", i, in->name);
            snprintf(p, sizeof p, "inlets[%d].p0", i);
            vec(&c, cJSON_GetObjectItemCaseSensitive(e, "p0"), p, in->p0, 2);
            snprintf(p, sizeof p, "inlets[%d].p1", i);
            vec(&c, cJSON_GetObjectItemCaseSensitive(e, "p1"), p, in->p1, 2);
            snprintf(p, sizeof p, "inlets[%d].normal", i);
            vec(&c, cJSON_GetObjectItemCaseSensitive(e, "normal"), p, in->normal, 2);
            snprintf(p, sizeof p, "inlets[%d].q", i);
            in->q = num(&c, e, "q", p, 0.0, 1e4, 1, 0.0);
            snprintf(p, sizeof p, "inlets[%d].free_surface", i);
            in->free_surface = num(&c, e, "free_surface", p, -1e6, 1e6, 1, 0.0);
            in->level = in->free_surface;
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
        sc->outlets = calloc((size_t)sc->noutlets + 1, sizeof(Outlet));
        for (int i = 0; i < sc->noutlets && !c.bad; i++) {
            const cJSON *e = cJSON_GetArrayItem(ol, i);
            char p[96];
            item_name(&c, e, "outlets", i, sc->outlets[i].name);
            snprintf(p, sizeof p, "outlets[%d].box", i);
            const cJSON *b = cJSON_GetObjectItemCaseSensitive(e, "box");
            double *bx = sc->outlets[i].box;
            if (vec(&c, b, p, bx, 4) == 0 && (bx[2] <= bx[0] || bx[3] <= bx[1]))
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
