/* sph.h: core types of the weakly-compressible SPH solver (2D), structure of arrays, double precision.
 * Units SI: m, s, kg (per metre of span in 2D). */
#ifndef SPH_SPH_H
#define SPH_SPH_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include "schemes.h"
#include "eos.h"

enum { KIND_FLUID = 0, KIND_BOUNDARY = 1, KIND_BUFFER = 2, KIND_REMOVED = 3 };

#define SPH_MAX_NAME 64
#define SPH_MAX_PROBES 16
#define SPH_MAX_INLETS 127              /* Particles.inlet is an int8_t */
#define SPH_MAX_OUTLETS 1000
#define SPH_MAX_REFINE 64               /* refinement boxes (refine.c) */
#define SPH_MAX_COORD 1e6               /* [m] bound of every coordinate in scene.json */
#define SPH_MAX_SCENE_BYTES (16 << 20)  /* scene.json size limit: cJSON needs ~10 x the text in memory */
#define SPH_MAX_PATH 4096               /* longest scene.json path (and `source`) the core accepts, bytes */

typedef struct {
    char name[SPH_MAX_NAME];
    double *poly;   /* vertices x0,y0,x1,y1,... [m] */
    int nv;
    double vel[2];  /* initial velocity [m/s] */
    double free_surface; /* level for the hydrostatic initial density [m] */
} FluidRegion;

typedef struct {
    char name[SPH_MAX_NAME];
    double *pts;    /* polyline vertices [m] */
    int nv;
} Wall;

typedef struct {
    char name[SPH_MAX_NAME];
    double p0[2], p1[2]; /* segment ends [m] */
    double normal[2];    /* unit normal into the domain [-] */
    double q;            /* flux per unit width [m^2/s] */
    double free_surface; /* [m] initial level for the hydrostatic density of the buffer */
    double level;        /* [m] current level beside the inlet (tracked each step, openbc.c) */
    double speed;        /* q / |p1 - p0| [m/s]; with follow_level q / (active rows x dx) */
    int nlayers;         /* buffer layers behind the segment */
    int follow_level;    /* 1: only the buffer rows below the tracked level feed the domain (openbc.c) */
    int nrows, nactive;  /* buffer rows across the segment, rows feeding now */
    double y_active;     /* [m] top of the feeding rows (follow_level) */
} Inlet;

/* a named box of the scene: an outlet (fluid entering it is removed) or a refinement box (refine.c: inside it the
 * particles are of the fine level, spacing dx / 2, a quarter of the mass and half the smoothing length) */
typedef struct {
    char name[SPH_MAX_NAME];
    double box[4]; /* xmin, ymin, xmax, ymax [m] */
} NamedBox;
typedef NamedBox Outlet;
typedef NamedBox Refine;

typedef struct {
    char name[SPH_MAX_NAME];
    double x; /* station [m] */
} Probe;


typedef struct {
    /* physics */
    double rho0;       /* reference density [kg/m^3] */
    double g[2];       /* body force per unit mass [m/s^2] */
    double gamma;      /* Tait exponent [-] (Eq. 7) */
    double c0_in;      /* speed of sound from scene.json [m/s]; 0 = automatic */
    double c0_vmax;    /* expected max |v| for the automatic c0 [m/s]; 0 = sqrt(2 g H) */
    double nu;         /* kinematic viscosity [m^2/s] (laminar only) */
    /* numerics */
    char preset[SPH_MAX_NAME];
    double dx;         /* initial particle spacing [m] */
    double h_over_dx;  /* smoothing length / dx [-] */
    double cfl;        /* Courant number [-] */
    KernelKind kernel;
    ViscKind visc;
    double alpha, beta; /* artificial viscosity coefficients [-] (Eq. 13) */
    BoundaryKind boundary;
    DensityKind density;
    double delta;      /* delta-SPH coefficient [-] */
    double wall_contact; /* range of the wall-contact force / dx [-] (boundary_contact.h); 0 = off */
    IntegratorKind integrator;
    SmoothingKind smoothing;
    /* health checks (health.c, SCENE.md "Health checks") */
    double chk_energy;  /* stop: closed-scene energy rise over its running minimum, fraction of E_ref [-] */
    double chk_mach;    /* stop: max |v| / c0 above this [-] */
    double chk_density; /* warn: max |rho/rho0 - 1| above this [-] */
    /* run */
    double t_end, snapshot_interval, probe_interval; /* [s] */
    int until_steady;
    char steady_probe[SPH_MAX_NAME];
    double steady_window, steady_tol, steady_tmin; /* [s], [m], [s] */
    double domain[4];  /* xmin, ymin, xmax, ymax [m] */
    char name[SPH_MAX_NAME];
    char source[SPH_MAX_PATH];
    FluidRegion *fluids; int nfluids;
    Wall *walls; int nwalls;
    Inlet *inlets; int ninlets;
    Outlet *outlets; int noutlets;
    Probe probes[SPH_MAX_PROBES]; int nprobes;
    Refine *refine; int nrefine;
} Scene;

/* Particle arrays (structure of arrays). Capacity cap >= n. */
typedef struct {
    int n, cap;
    double *x, *y, *vx, *vy, *rho;     /* state [m], [m/s], [kg/m^3] */
    double *x0, *y0, *vx0, *vy0, *rho0s; /* state at the start of the step (integrator) */
    double *ax, *ay, *drho;            /* derivatives [m/s^2], [kg/m^3/s] */
    double *p, *pr2, *c;               /* pressure [Pa], p/rho^2 [m^5/(kg s^2)], sound speed [m/s] */
    double *msph;                      /* mass as an SPH neighbour [kg/m] (0 for repulsive walls) */
    double *hs;                        /* smoothing length [m] (refine.c: two levels; else all s->h) */
    double *rep;                       /* 1 if the particle is a repulsive wall particle, else 0 */
    double *mumax;                     /* max |mu_ij| over the neighbours [m/s] (time step) */
    double *irho;                      /* 1/rho [m^3/kg] */
    double *celld;                     /* cell index of the last build, as a double (lane masks) */
    double *xr, *yr;                   /* position at the last cell build [m] (HUGE_VAL: added since) */
    int8_t *kind;
    int8_t *inlet;                     /* inlet index of a buffer particle, else -1 */
    int64_t *id;
    int *cell;                         /* cell index (scratch of the sort) */
} Particles;

/* Why a run stopped early (run.c writes it to summary.json "failure"). */
typedef enum { FAIL_NONE = 0, FAIL_NONFINITE, FAIL_WALL, FAIL_ENERGY, FAIL_MACH, FAIL_IO } FailKind;
typedef struct {
    FailKind kind;
    int index;      /* particle index (-1: none) */
    char what[400]; /* what was measured, one sentence */
    char path[SPH_MAX_PATH + 128]; /* FAIL_IO: the file that could not be written */
} Failure;

/* Whole-fluid diagnostics at one instant (probe.c), per unit width. */
typedef struct {
    int nfluid;
    double ekin;    /* sum 1/2 m |v|^2 over the fluid [J/m] */
    double energy;  /* ekin + sum m |g| (z - z_ref) over the fluid + Tait internal energy of every particle
                     * whose density evolves (Eq. 7 integrated, health.c) + the Lennard-Jones energy of
                     * repulsive walls (boundary_repulsive.h) [J/m]; z = height along -g */
    double vmax;    /* max |v| over the fluid [m/s] */
    double rho_err; /* max |rho/rho0 - 1| over the fluid [-] */
    int ivmax, irho; /* particle indices of vmax and rho_err (-1: no fluid) */
} Diagnostics;

/* Cell list: square cells of side 2h (1 + SPH_CELL_SKIN) (kernel support plus a skin) over a fixed box,
 * row-major; particles are physically sorted by cell at each build, cell c holds [start[c], start[c+1]).
 * A build serves every step until a particle has moved SPH_CELL_REBUILD of the skin (cells_update). */
#define SPH_CELL_SKIN 0.2     /* skin m = SPH_CELL_SKIN x 2h [-]: the fastest of 0.1, 0.2, 0.3 on the weir */
#define SPH_CELL_REBUILD 0.3  /* rebuild once a particle is this fraction of m from its build position [-] */
typedef struct {
    double x0, y0;   /* lower-left corner [m] */
    double size;     /* cell side [m] */
    int nx, ny;
    int *start;      /* nx*ny + 1 */
    int *count;      /* scratch */
    long gen;        /* builds so far (cells_rebuild): the pair list belongs to one (forces.c) */
} CellList;

/* refine.c: the depth inside the union of the refinement boxes on a raster (spacing ds), which grades the fine
 * level's smoothing length across a band of width W at the union's edge */
typedef struct {
    float *d;              /* depth [m], clipped at W; 0 outside every box */
    int nx, ny;
    double x0, y0, ds, W;  /* the raster's origin and spacing, the band's width [m] */
} HMap;

typedef struct {
    Scene sc;
    Particles P, S;    /* particles and the sort scratch (swapped) */
    CellList cl;
    double h;          /* smoothing length [m] (with refinement boxes: the coarse level's, the largest) */
    double mass;       /* particle mass rho0 dx^2 [kg/m] (the coarse level's) */
    int varh;          /* 1: refinement boxes, two levels of particles (refine.c) */
    double h_min;      /* the smallest smoothing length [m]: h, or h / 2 with refinement */
    double dx_fine, mass_fine; /* the fine level: spacing dx / 2 [m], mass rho0 dx^2 / 4 [kg/m] */
    long n_split;      /* coarse fluid particles split into four fine ones (refine.c) */
    HMap hmap;         /* the graded band of the fine level's h (refine.c) */
    double c0;         /* speed of sound [m/s] */
    char c0_rule[160];
    double B;          /* Tait coefficient c0^2 rho0 / gamma [Pa] (Eq. 8) */
    double Hmax;       /* deepest fluid column [m] */
    double D;          /* Lennard-Jones strength g Hmax [m^2/s^2] */
    double r0;         /* Lennard-Jones cut-off = repulsive wall spacing [m] */
    double gnorm;      /* |g| [m/s^2] */
    double t, dt, dt_min, dt_max;
    long step;
    long cell_builds;  /* cell-list builds of the time loop (cells_update) */
    int64_t next_id;
    long n_injected, n_removed, n_lost;
    long n_crossed;    /* fluid particles that crossed a wall polyline (the run stops at the first) */
    double *seg;       /* wall segments x0,y0,x1,y1 [m] */
    int *segw, nseg;   /* wall index of each segment */
    int *segstart, *seglist; /* CSR: the segments near each cell */
    double particle_steps; /* fluid particles advanced x steps */
    int threads;
    int *chunk;        /* the symmetric pair loop's chunks, nchunk + 1 boundaries (forces_chunks) */
    int nchunk, chunk_cap;
    int *pl;           /* the symmetric loop's pair list (forces.c, pairlist_build): particle i's candidates are
                        * pl[pl_off[i] ..), pl_len[i] of them, for the pl_n particles of the cell build pl_gen */
    long *pl_off;
    int *pl_len;
    size_t pl_cap;
    int pl_n, pl_off_cap;
    long pl_gen;
    FILE *log;
    int log_errno;     /* a write to log.txt failed (errno; output.c), the run stops with an io_error */
    Failure fail;      /* set when a check stops the run */
    /* health checks (health.c) */
    double z_ref;      /* lowest fluid height along -g at t = 0 [m] (energy datum) */
    double Eref, Emin; /* energy at t = 0 (the scale E_ref), running minimum [J/m] */
    int energy_on;     /* the energy check applies: no inlet and no outlet */
    double gain_max;   /* largest (E - Emin) / Eref seen [-] */
    double rho_err_max, t_rho_err_max; /* largest density error and when [-], [s] */
    double mach_max, t_mach_max;       /* largest max|v| / c0 and when [-], [s] */
    int warned_density; /* the density warning was given */
    char warning[400];  /* its text, without the "sph: warning: " prefix (summary.json health.warnings) */
} Sim;

/* refine.c: a particle of the fine level (a quarter of the coarse mass; its h varies across the graded band) */
static inline int sph_fine(const Sim *s, int i) { return s->P.msph[i] < 0.5 * s->mass; }

/* limits.c: size limits of a job, checked before anything is allocated (exit 2 with the estimate) */
#define SPH_MAX_PARTICLES 1e9  /* int indices and the doubling capacity (particles.c) */
#define SPH_MAX_CELLS 1e9      /* int cell indices */
#define SPH_MAX_VERTICES 1e7
#define SPH_MAX_SETUP_WORK 1e11 /* point-in-polygon tests of the set-up (minutes) */
#define SPH_MAX_STEPS 1e9
#define SPH_MAX_PROBE_ROWS 1e8
#define SPH_MAX_SNAPSHOTS 1e6
typedef struct {
    long max_particles; /* 0: SPH_MAX_PARTICLES */
    double memory;      /* bytes the job may use; 0: limits_memory_available() */
} LimitOptions;
double limits_memory_available(void); /* 0.8 x min(physical memory, RLIMIT_AS, RLIMIT_DATA) [bytes] */
int limits_check(const Scene *sc, const LimitOptions *lo, char *err, int errlen); /* 0 ok; 2 refused */

/* scene.c */
int scene_load(const char *path, Scene *sc, char *err, int errlen); /* 0 ok; 2 bad scene */
void scene_free(Scene *sc);

int limits_check_overlap(const Sim *s, char *err, int errlen); /* after sim_setup: overlapping fluid regions */

/* particles.c */
/* malloc/calloc that never return NULL: on failure they print "sph: out of memory: N bytes for WHAT" and
 * exit with status 1 (the size limits of limits.c refuse a scene that cannot fit before this can happen) */
void *sph_alloc(size_t bytes, const char *what);
void *sph_calloc(size_t n, size_t size, const char *what);
void *sph_realloc(void *p, size_t bytes, const char *what);
/* a count from a floating-point expression, for loops: v in [0, INT_MAX] as an int (truncated), NaN and
 * negative values give 0, larger ones INT_MAX (limits.c keeps the real counts far below it) */
int sph_icount(double v);
void particles_alloc(Particles *P, int cap);
void particles_free(Particles *P);
void particles_reserve(Sim *s, int need);
void particles_set_capacity(Sim *s, int cap); /* both particle sets to exactly cap (restart) */
#define SPH_PAD 16 /* padding entries after the last particle (>= the vector length, see forces_pairs.h) */
void particles_pad(Particles *P, double rho0);
/* fine: of the fine level (refine.c: a quarter of the mass, h from refine_h); the caller decides the level */
int particles_add(Sim *s, double x, double y, double vx, double vy, double rho, int kind, int inlet, int fine);

/* setup.c */
void polygon_bbox(const double *v, int n, double box[4]); /* [xmin, ymin, xmax, ymax] of n vertices */
double hydrostatic_density(const Sim *s, double depth); /* Tait inverted for p = rho0 g depth */
int sim_setup(Sim *s, char *err, int errlen);
void sim_free(Sim *s); /* every array sim_setup and the run allocated, and the scene */

/* cells.c */
void cells_init(CellList *cl, double x0, double y0, double x1, double y1, double size);
void cells_free(CellList *cl);
/* remove KIND_REMOVED particles, sort the rest by cell (physically); returns the number of particles
 * outside the cell box that were dropped (should be 0: the domain rule removes them first) */
int cells_rebuild(Sim *s);
/* cells_rebuild if the last build no longer holds every pair within 2h (a particle moved more than
 * SPH_CELL_REBUILD of the skin since, or was added since); returns 1 if it rebuilt */
int cells_update(Sim *s);
int cells_index(const CellList *cl, double x, double y);

/* forces.c */
void eos_update(Sim *s);  /* p, p/rho^2, c from rho (Eqs. 7-8, eos.h) */
void forces_compute(Sim *s);
#define FL_CHUNK_MIN 32 /* particles [-]: the smallest chunk of the symmetric pair loop */
void forces_chunks(Sim *s); /* the symmetric pair loop's chunks (s->chunk) for the current cell build */
void forces_compute_mode(Sim *s, int symmetric); /* 1: each pair once (default); 0: gather */
double sph_inv_sqrt(double x); /* the pair loop's 1/sqrt (tests) */
/* the pair loop of one scheme combination, each pair once (symmetric) or from both sides (gather); NULL if the
 * combination has none (tests call them on their own) */
typedef struct PairCtx PairCtx;
typedef void (*ForceFn)(Sim *, const PairCtx *);
ForceFn forces_loop_fn(KernelKind kern, ViscKind visc, BoundaryKind bnd, DensityKind dens, int symmetric,
                       int varh); /* varh = 1: the refined loops (h_ij = (h_i + h_j) / 2 per pair) */

/* The constants and arrays of one force evaluation (forces.c make_ctx), as the pair hooks see them. */
struct PairCtx {
    double h, invh, h2x4, eta2; /* [m], [1/m], (2h)^2 [m^2], eta^2 = 0.01 h^2 (Eq. 14) [m^2] */
    double alpha, beta;         /* Eq. 13 [-] */
    double nu4;                 /* 4 nu, Lo & Shao (2002) [m^2/s] */
    double dcoef, gc2;          /* delta-SPH 2 delta h c0 [m^2/s], rho0 |g| / c0^2 [kg/m^4] */
    double dcoef1;              /* 2 delta c0 [m/s]: dcoef per metre of h (the refined loops, h_ij per pair) */
    double D, r02;              /* Monaghan (1994) [m^2/s^2], r0^2 [m^2] */
    double inv;                 /* 1 / cell side [1/m] */
    const double *X, *Y, *VX, *VY, *RHO, *PR2, *C, *MS, *REP, *IRHO, *CELLD;
    const double *H;            /* per-particle smoothing lengths [m] (the refined loops) */
    const int *cell;
    const CellList *cl;
    const int *PL, *PLN;  /* the pair list (Sim.pl): particle i's candidates are PL[PLS[i] .. PLS[i] + PLN[i]),
                                * for the pl_n particles of the last cell build */
    const long *PLS;
    int pl_n;
    int pad; /* a padding particle (index n, particles_pad): pads the symmetric loop's pair lists */
};

/* integrator.c */
int sim_step(Sim *s); /* one time step; returns 0, or 1 + the index of the particle that stopped it: non-finite
                       * state or a zero time step (s->fail.kind FAIL_NONFINITE), or a wall crossing (FAIL_WALL) */
double sim_timestep(Sim *s);

/* walls.c: wall-crossing detection */
void walls_index(Sim *s);
int walls_check(Sim *s); /* 0, or 1 + the index of the first fluid particle that crossed a wall (s->fail set) */
void walls_free(Sim *s);
/* 1: the path (x0, y0) -> (x1, y1), shorter than a cell, crosses a wall segment (or starts outside the cells) */
int walls_path_crosses(const Sim *s, double x0, double y0, double x1, double y1);

/* contact.c: the short-range contact force of the wall polylines (boundary_contact.h) */
void contact_forces(Sim *s);        /* adds it to the fluid accelerations */
double contact_energy(const Sim *s); /* its potential energy, sum m U(d) [J/m] */

/* openbc.c */
void openbc_apply(Sim *s); /* inlet conversion/creation, outlet and domain removal */
void openbc_follow_level(Sim *s, Inlet *in); /* follow_level: the rows below in->level feed, at q / (rows dx) */

/* refine.c: two levels of particles (Feldman & Bonet 2007; Vacondio et al. 2013, splitting only) */
int refine_inside(const Scene *sc, double x, double y); /* 1: (x, y) lies in a refinement box */
int refine_split(Sim *s); /* split the coarse fluid particles inside a box into four; returns how many split */
void refine_snap(Sim *s);   /* the boxes' edges onto the coarse lattice's cell boundaries (setup) */
int refine_prepare(Sim *s); /* the depth raster of the boxes' union (setup); -1: out of memory */
double refine_h(const Sim *s, double x, double y); /* a fine particle's smoothing length at (x, y) [m] */
void refine_grade(Sim *s); /* each fine fluid particle's h from where it is now (after every step) */

/* probe.c */
double probe_surface(const Sim *s, double x);

/* health.c: whole-fluid diagnostics and the physical checks at every probe row (SCENE.md "Health checks") */
void sim_diagnostics(const Sim *s, Diagnostics *d);
void health_init(Sim *s);                        /* after sim_setup: datum, E_ref, which checks apply */
int health_check(Sim *s, const Diagnostics *d);  /* 1: stop (s->fail filled); warnings go to the log */

/* output.c: every file is written to PATH.tmp, flushed, fsync'ed and renamed, so a final name never holds a
 * partial file; on failure the temporary file is removed, errno tells why and -1 is returned */
int write_vtp(const Sim *s, const char *path);
int write_pvd(const char *dir, const double *times, int n);
int write_file_atomic(const char *path, const void *data, size_t n); /* also fsyncs the directory */
int fsync_dir_of(const char *path);
void logmsg(Sim *s, const char *fmt, ...)
#ifdef __GNUC__
    __attribute__((format(printf, 2, 3)))
#endif
    ;

/* steady.c: the shared steady rule (weirlab/settle.py) over a probe series */
typedef struct {
    int settled;
    double t_settled, w0, w1, mean, std;
} SteadyResult;
int steady_check(const double *t, const double *y, int n, double window, double tol, double tmin,
                 SteadyResult *res);

/* schemes.c: the parts' hooks outside the pair loops, for the part the scene chose (schemes.h) */
double visc_dt(const Sim *s);             /* the viscosity's time-step limit [s] (INFINITY: none) */
void boundary_layout(BoundaryKind b, double h, double dx, WallLayout *L);
void boundary_particle(const Sim *s, double *msph, double *rep);
typedef double (*WallRhoFn)(double rho, double rho0);
WallRhoFn boundary_wall_rho(BoundaryKind b); /* the wall density update; NULL: wall densities do not evolve */
void boundary_init(Sim *s);
double boundary_energy(const Sim *s);
int boundary_params(const Sim *s, SchemeParam out[SCHEME_MAX_PARAMS]);
int integrator_step(Sim *s);              /* integrator.c: one step of the chosen integrator */

/* the parts' headers, once, after the types their hooks use: schemes.def includes each part's header */
#define SCHEME_HEADERS 1
#define SCHEME(G, E, N, P)
#include "schemes.def"
#undef SCHEME

#endif
