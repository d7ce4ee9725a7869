"""The sharp-crested weir scene (Lodomez et al. 2014, Sect. 3.3) built from ``meshes/weir.geo``.

The geometry is read through the gmsh API only: parameters with ``gmsh.parser.getNumber``, the boundary
pieces from the physical curves (``walls``, ``weir``, ``inlet``, ``outlet``, ``atmosphere``) and their end
points (``getParametrizationBounds`` + ``getValue``, in the curve's own direction). No number of the
weir is typed here; the model choices are documented in sph/WEIR.md.

Public API::

    g = read_geo("meshes/weir.geo", {"L_res": 3.0})     # -> Geometry (parameters, oriented segments)
    b = build(scene_dict, "sph/scenes/weir.toml")       # -> Built (fluid, walls, inlets, outlets, probes, ...)

The weir is an extension of the generic scene (sph/scene.py, which knows nothing of it): importing this
module registers its section, the keys of ``[weir]`` (``sph/weir_keys.toml``), their cross-key checks
(:func:`check`) and the resolution (:func:`build`).
"""
from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from weirlab.reference import CASES as TABLE1
from weirlab.reference import LOWER_RANGE, lower_nappe, measured_head, paper_sph, upper_nappe
from weirlab.reference import weir_equation_head as _weq_head
from weirlab.settle import RULE
from weirlab.sound import MACH_RULE

from . import schema as _schema
from . import scene as _scene
from .scene import REPO, SceneError

Point = tuple[float, float]
Segment = tuple[Point, Point]
GROUPS = ("inlet", "outlet", "atmosphere", "walls", "weir")  # the physical curves of weir.geo (2D)


@dataclass(frozen=True)
class Geometry:
    """What a .geo file says: its parameters and, per physical curve, its segments (start, end) in the
    direction of the curve (weir.geo's outline is counter-clockwise: the fluid is on the left)."""

    path: str
    params: dict[str, float]
    curves: dict[str, list[Segment]]


@dataclass
class Built:
    """The resolved pieces of a weir scene (scene.json's fluid, walls, inlets, outlets, probes)."""

    fluid: list[dict]
    walls: list[dict]
    inlets: list[dict]
    outlets: list[dict]
    probes: list[dict]
    domain: list[float]
    c0: float = 0.0        # [m/s] explicit speed of sound (0: the core's automatic rule)
    c0_vmax: float = 0.0   # [m/s] expected max |v| for the automatic rule
    info: dict[str, Any] = field(default_factory=dict)  # Q, q, z, level, parameters: for the CLI
    t_min: float | None = None  # [s] the steady rule's t_min this scene needs (None: the scene's run.steady.t_min)
    refine: list[dict] = field(default_factory=list)  # refinement boxes (scene.json's refine[])


def read_geo(path: str | os.PathLike, overrides: dict[str, float] | None = None,
             scene_file: str | os.PathLike = "<scene>", key: str = "weir.geometry",
             geo_key: str = "weir.*.geo") -> Geometry:
    """Open a .geo with ``-setnumber`` overrides and read its parameters and physical curves.

    gmsh keeps ``-setnumber`` values for the life of the process (``finalize`` and ``onelab.clear`` do not
    drop them), so every read runs the gmsh API in a fresh child process (results cached per file state)."""
    overrides = {k: float(v) for k, v in (overrides or {}).items()}
    path = Path(path)
    if not path.is_file():
        raise SceneError(scene_file, key, "no such geometry file", str(path))
    st = path.stat()
    ck = (str(path.resolve()), st.st_mtime_ns, st.st_size, tuple(sorted(overrides.items())))
    if ck not in _CACHE:
        code = "import json, sys; from sph.weir import _read_here; print(json.dumps(_read_here(*json.loads(sys.argv[1]))))"
        env = {**os.environ, "PYTHONPATH": str(REPO) + os.pathsep + os.environ.get("PYTHONPATH", "")}
        r = subprocess.run([sys.executable, "-c", code, json.dumps([str(path), overrides])], capture_output=True,
                           text=True, env=env)
        if r.returncode != 0:
            raise SceneError(scene_file, key, "gmsh cannot read it: " + (r.stderr.strip().splitlines() or ["?"])[-1],
                             str(path))
        _CACHE[ck] = json.loads(r.stdout.strip().splitlines()[-1])
    d = _CACHE[ck]
    params = d["params"]
    unknown = [k for k in overrides if k not in params]
    if unknown:
        raise SceneError(scene_file, f"{geo_key}.{unknown[0]}",
                         f"not a parameter of {path.name}; known: " + ", ".join(sorted(params)), overrides[unknown[0]])
    curves = {n: [(tuple(a), tuple(b)) for a, b in segs] for n, segs in d["curves"].items()}
    missing = [g for g in GROUPS if g not in curves]
    if missing:
        raise SceneError(scene_file, key, f"{path.name} has no physical curve {missing[0]!r} (2D mode, dim3 = 0)",
                         sorted(curves))
    return Geometry(str(path), params, curves)


_CACHE: dict[tuple, dict] = {}


def _read_here(path: str, overrides: dict[str, float]) -> dict:
    """The gmsh API reading itself (run in a child process by :func:`read_geo`)."""
    import gmsh  # noqa: PLC0415

    gmsh.initialize([""], readConfigFiles=False)  # first the file's own parameter names, no override
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.open(path)
        names = set(gmsh.parser.getNames())
    finally:
        gmsh.finalize()
    args = [""]
    for k, v in overrides.items():
        args += ["-setnumber", k, repr(float(v))]
    gmsh.initialize(args, readConfigFiles=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.open(path)
        params = {}
        for n in sorted(names):
            v = gmsh.parser.getNumber(n)
            if len(v) == 1:
                params[n] = float(v[0])
        curves: dict[str, list] = {}
        for dim, tag in gmsh.model.getPhysicalGroups(1):
            name = gmsh.model.getPhysicalName(dim, tag)
            segs = []
            for e in gmsh.model.getEntitiesForPhysicalGroup(dim, tag):
                lo, hi = gmsh.model.getParametrizationBounds(1, int(e))
                a = gmsh.model.getValue(1, int(e), [lo[0]])  # the curve's start ...
                b = gmsh.model.getValue(1, int(e), [hi[0]])  # ... and end, in its own direction
                segs.append([[float(a[0]), float(a[1])], [float(b[0]), float(b[1])]])
            curves[name] = segs
    finally:
        gmsh.finalize()
    return {"params": params, "curves": curves}


def _chain(segs: list[Segment]) -> list[list[Point]]:
    """Join segments end to start into polylines (in the curves' direction)."""
    left = list(segs)
    out: list[list[Point]] = []
    while left:
        line = list(left.pop(0))
        grown = True
        while grown:
            grown = False
            for i, (a, b) in enumerate(left):
                if _same(a, line[-1]):
                    line.append(b)
                    left.pop(i)
                    grown = True
                    break
                if _same(b, line[0]):
                    line.insert(0, a)
                    left.pop(i)
                    grown = True
                    break
        out.append(line)
    return out


def _same(a: Point, b: Point) -> bool:
    return abs(a[0] - b[0]) < 1e-9 and abs(a[1] - b[1]) < 1e-9


def _join(a: list[Point], b: list[Point]) -> list[Point]:
    """a then b, sharing the end point of a and the start of b."""
    if not _same(a[-1], b[0]):
        raise ValueError(f"weir.geo: the floor ends at {a[-1]} but the plate starts at {b[0]}")
    return list(a) + list(b[1:])


def _split_plate(line: list[Point]) -> tuple[list[Point], list[Point]]:
    """Split the plate's polyline after the crest (its highest vertex farthest downstream): the upstream
    face with the crest, and the downstream face, each with the fluid on its left."""
    ymax = max(p[1] for p in line)
    k = max(i for i, p in enumerate(line) if abs(p[1] - ymax) < 1e-12)
    return line[: k + 1], line[k:]


def _check_params(prm: dict[str, float], scene_file: str | os.PathLike, key: str) -> None:
    """The .geo parameters the scene is built from: positive sizes, the outlet below the crest and not
    below the floor, the gauge in the reservoir (else SceneError naming the override key)."""
    def need(name: str, ok: bool, what: str) -> None:
        if name in prm and not ok:
            raise SceneError(scene_file, f"{key}.{name}", what, prm[name])
    for name in ("width", "P", "L_res", "t_plate", "y_top"):
        need(name, math.isfinite(prm.get(name, 1.0)) and prm.get(name, 1.0) > 0, "must be > 0 [m]")
    need("x_down", prm.get("x_down", 1.0) > prm.get("t_plate", 0.0), "must lie downstream of the plate (> t_plate)")
    need("y_down", -prm.get("P", 1.0) <= prm.get("y_down", -1.0) < 0,
         f"must lie below the crest (< 0) and not below the reservoir floor (-P = {-prm.get('P', 0.0):g} m)")


def cases_of(w: dict) -> dict[str, dict[str, float]]:
    """The cases weir.case may name: the paper's Table 1 (weirlab.reference, its one source) and any the scene
    adds or redefines under [weir.cases]."""
    return {**{n: {"Q": r.Q, "z": r.z} for n, r in TABLE1.items()}, **w.get("cases", {})}


def resolve_case(w: dict, scene_file: str | os.PathLike) -> tuple[float, float, str]:
    """(Q [m^3/s], z [m], case name or '') of a weir table: Q and z override the named case."""
    case = w.get("case", "")
    c = cases_of(w).get(case, {}) if case else {}
    Q = w.get("Q", c.get("Q"))
    z = w.get("z", c.get("z"))
    if Q is None:
        raise SceneError(scene_file, "weir.Q", "missing value (give it or weir.case)")
    if z is None:
        raise SceneError(scene_file, "weir.z", "missing value (give it or weir.case)")
    return float(Q), float(z), case


def build(scene: dict, scene_file: str | os.PathLike) -> Built:
    """Expand a validated weir scene into scene.json pieces (fluid, walls, inlet, outlet, probes, c0)."""
    w = scene["weir"]
    num = scene["numerics"]
    dx = num["dx"]
    h = num["h_over_dx"] * dx  # [m] smoothing length
    g = math.hypot(*scene["physics"]["gravity"])  # [m/s^2]
    Q, z, case = resolve_case(w, scene_file)
    geo_path = Path(w["geometry"])
    if not geo_path.is_absolute():
        geo_path = REPO / geo_path
    dom = w["domain"]
    full = read_geo(geo_path, w.get("full", {}).get("geo", {}), scene_file, geo_key="weir.full.geo")
    geo = full if dom == "full" else read_geo(geo_path, w.get("trim", {}).get("geo", {}), scene_file,
                                              geo_key="weir.trim.geo")
    for which, g_ in (("full", full), (dom, geo)):
        _check_params(g_.params, scene_file, f"weir.{which}.geo")
    prm = geo.params
    width = prm["width"]  # [m] flume width: a 2D run carries q = Q / width
    q = Q / width  # [m^2/s]
    # initial level above the crest: z is the depth above the FULL reservoir's floor (Table 1)
    level = round(z - full.params["P"], 12)  # [m]

    (floor_line,) = _chain(geo.curves["walls"])
    (plate,) = _chain(geo.curves["weir"])
    (inlet_line,) = _chain(geo.curves["inlet"])
    (outlet_line,) = _chain(geo.curves["outlet"])
    up, down = _split_plate(plate)
    y_floor = min(p[1] for p in floor_line)
    x_in = inlet_line[0][0]
    x_face = min(p[0] for p in up)  # upstream face of the plate
    y_top = max(p[1] for p in inlet_line)
    y_down = outlet_line[0][1]
    if not (y_floor < level < y_top):
        raise SceneError(scene_file, "weir.z", f"initial level z - P = {level:g} m must lie between the "
                         f"floor ({y_floor:g} m) and the top ({y_top:g} m) of the domain", z)
    top_in = w["inflow_top"]
    if not (y_floor < top_in <= y_top):
        raise SceneError(scene_file, "weir.inflow_top", f"must lie between the floor ({y_floor:g} m) and "
                         f"the top ({y_top:g} m)", top_in)
    x_gauge = prm["x_gauge"]
    if not (x_in < x_gauge < x_face):
        raise SceneError(scene_file, f"weir.{dom}.geo.x_gauge", "the gauge must lie in the reservoir", x_gauge)

    start = w.get("start", "table")
    if start == "run" and not w.get("start_run"):
        raise SceneError(scene_file, "weir.start_run", "start = \"run\" needs the run to start from", "")
    # [s] L (P + h) / q at the weir equations' head: the time the reservoir's water takes to be replaced once
    h_we = weir_equation_head(q, prm["P"], g)  # [m] the weir equations' head at the model's P
    t_turnover = (x_face - x_in) * (h_we - y_floor) / q
    t_min = None
    mapped: dict = {}
    x_right = max(p[0] for segs in geo.curves.values() for s in segs for p in s)
    if start == "weir_equations":
        level = h_we
        fluid = warm_start(x_in, y_floor, x_face, level, q, prm["P"], g, dx, y_top)
        # the approach flow the warm start sets (uniform) is not the developed one: the head stands on a
        # plateau below the steady head until the reservoir's water has been replaced once, which the 2 s
        # windows of the steady rule cannot see (sph/WEIR.md): the rule begins after that turnover
        t_min = max(scene["run"]["steady"]["t_min"], t_turnover)
    elif start == "run":
        fluid, mapped = _mapped_start(w["start_run"], scene, scene_file, dx, q, (x_in, y_floor),
                                      [x_in, min(y_down, y_floor), x_right, y_top], x_face,
                                      max(p[0] for p in plate), h, g)
        level = mapped["level"]  # the level beside the inlet (the inflow buffer's initial free surface)
        # the head keeps the old run's memory for about one turnover too (sph/WEIR.md, "Start"): the rule waits
        t_min = max(scene["run"]["steady"]["t_min"], t_turnover)
    else:
        fluid = [{"name": "reservoir",
                  "polygon": [[x_in, y_floor], [x_face, y_floor], [x_face, level], [x_in, level]],
                  "velocity": [0.0, 0.0], "free_surface": level}]
    # walls, the fluid on the left of each polyline. The floor and the plate form ONE polyline (no doubled
    # particle at the joins). Repulsive walls are one line of particles, so the 2 mm plate keeps both faces.
    # Layered (dynamic) walls put their layers to the right: the downstream face's layers would land in the
    # reservoir, so the plate ends after the crest; the upstream face's layers, mitred at the crest, fill a
    # 45-degree bevel under the crest (the experiment's bevelled edge) where the ventilated nappe never is.
    wall_line = _join(floor_line, up if num.get("boundary", "repulsive") == "dynamic" else plate)
    m = 4.0 * h  # [m] margin: inlet buffer (2h + dx behind the inlet), boundary layers, the outlet box
    # the floor continues under the inflow buffer (else particles slip back under it, below the floor)
    wall_line = [(wall_line[0][0] - m, wall_line[0][1])] + wall_line[1:]
    walls = [{"name": "walls+weir", "polyline": [list(p) for p in wall_line]}]
    # inflow segment: from the floor up to inflow_top, unit normal into the domain (left of the curve)
    (a, b) = inlet_line[0], inlet_line[-1]
    n = (-(b[1] - a[1]), b[0] - a[0])
    ln = math.hypot(*n)
    # the inflow height is rounded to whole particle spacings: the core fills the segment with
    # round(height / dx) particles per layer moving at q / height, so the injected flux is exactly q
    top_in = round(y_floor + max(1, round((top_in - y_floor) / dx)) * dx, 12)
    follow = bool(w.get("inflow_follows_level", False))
    if follow:  # the core feeds the rows below the level it tracks; the buffer starts at the initial level's
        top_in = min(top_in, round(y_floor + math.floor((y_top - y_floor) / dx + 1e-9) * dx, 12))
    inlets = [{"name": "inlet", "p0": [x_in, y_floor], "p1": [x_in, top_in],
               "normal": [n[0] / ln, n[1] / ln], "q": q,
               "free_surface": w.get("inflow_level", level) if follow else max(w.get("inflow_level", level), top_in),
               "follow_level": follow}]
    if top_in < y_top:  # the upstream end above the inflow segment is closed
        walls.append({"name": "inlet_cap", "polyline": [[x_in, y_top], [x_in, top_in]]})
    xs = [p[0] for p in outlet_line]
    outlets = [{"name": "outlet", "box": [min(xs), y_down - m, max(xs), y_down]}]
    probes = [{"name": "head", "x": x_gauge}]
    # the removal box: a margin m around the geometry, also above its top (open air: the start-up surge beside
    # the inlet at 200 l/s throws spray above y_top, which would count as lost)
    domain = [x_in - m, min(y_down, y_floor) - m, x_right, y_top + m]

    # speed of sound: 10 x the fastest expected speed (Monaghan 1994). The fastest particle is the jet at
    # the outlet, having fallen from at most the top of the domain: v_fall = sqrt(2 g (y_top - y_down)).
    v_fall = math.sqrt(2.0 * g * (y_top - y_down))  # [m/s]
    rule = w.get(dom, {}).get("c0_rule", "paper" if dom == "full" else "fall")
    c0 = 0.0
    if rule == "fall":
        # the still reservoir needs only c0 >= 10 sqrt(g H) for a hydrostatic compression g H / c0^2 <= 1 %
        c0 = 10.0 * max(v_fall, math.sqrt(g * (y_top - y_floor)))
    if w["mach"] > MACH_RULE:  # the lever: a slower sound, c0 = v_fall / mach, dt = cfl h / c0 grows with it
        c0 = v_fall / w["mach"]
    info = {"case": case, "Q": Q, "q": q, "z": z, "level": level, "start": start, "domain": dom, "c0_rule": rule,
            "v_fall": v_fall, "params": prm, "geometry": str(geo_path), "y_down": y_down,
            "measured": measured_head(Q),
            "h_sph_paper": next((r.head for r in paper_sph(Q) if r.name == case), None)}
    info["t_turnover"] = t_turnover
    if mapped:
        info["mapped"] = mapped
    if w["steady_after"] >= 0.0:  # the user's t_min instead of the start's own
        t_min = w["steady_after"]
    refine = []
    if w["refine"] > 0.0:
        # the fine level where the head is decided and the jet falls: the crest zone, R heads upstream of the
        # face over the whole depth (water that sinks beside the plate stays in it: fine particles are never
        # merged back), and everything downstream of the face; the reservoir upstream and the gauge stay
        # coarse (sph/WEIR.md, Refinement)
        reach = w["refine"] * h_we  # [m]
        y_crest = max(p[1] for p in up)
        depth = w["refine_depth"] * h_we  # [m] below the crest; 0: the whole depth
        x0, y0 = x_face - reach, (y_crest - depth if depth > 0.0 else y_floor - m)
        if not x0 > x_gauge + 2.0 * h:
            raise SceneError(scene_file, "weir.refine", f"the refined crest zone ({reach:g} m upstream of the face) "
                             f"must end downstream of the gauge (x = {x_gauge:g} m) by 2 h", w["refine"])
        # the crest box reaches m past the face, over the plate's wall layers at the crest; the jet box starts
        # there, so that the plate's layers below the crest box are of the reservoir's level (the water beside
        # a wall and the wall are of one level: a pair of two levels does not sum to zero in still water)
        refine = [{"name": "crest", "box": [x0, y0, x_face + m, y_top + m]},
                  {"name": "jet", "box": [x_face + m, domain[1], domain[2], domain[3]]}]
        info["refine"] = {"R": w["refine"], "reach": reach, "depth": w["refine_depth"], "dx_fine": 0.5 * dx}
    return Built(fluid, walls, inlets, outlets, probes, domain, c0=c0, c0_vmax=v_fall, info=info, t_min=t_min,
                 refine=refine)


def _mapped_start(run: str, scene: dict, scene_file, dx: float, q: float, origin: tuple[float, float],
                  domain: list[float], x_face: float, x_back: float, h: float, g: float) -> tuple[list[dict], dict]:
    """``weir.start = "run"``: the fluid of the run's last snapshot on this run's lattice (sph/remap.py), where
    this scene holds water: not on or below the floor, nor at the plate or in its wall layers under the crest
    (x_face <= x <= x_back + 4h below the crest). The run must be of this weir at this discharge (its
    inlet's q). Its steady rule waits one turnover, as after the warm start (build)."""
    from .remap import RemapError, as_fluid_regions, map_run

    path = Path(run)
    if not path.is_absolute():
        path = REPO / path
    try:
        old = json.loads((path / "scene.json").read_text())
        q_old = float(old["inlets"][0]["q"])
    except (OSError, ValueError, KeyError, IndexError, TypeError) as exc:
        raise SceneError(scene_file, "weir.start_run", f"{path}: not an SPH weir run ({exc})", run) from exc
    if abs(q_old - q) > 1e-9 * q:
        raise SceneError(scene_file, "weir.start_run", f"{path} carries q = {q_old:g} m^2/s, this run "
                         f"{q:g}: start from a run of the same discharge", run)
    y_floor = origin[1]

    def allowed(x, y):  # the lattice lies dx/2 off the floor and the plate's face: dx/4 tells them apart
        wall = (y < y_floor + 0.25 * dx) | ((x > x_face - 0.25 * dx) & (x < x_back + 4.0 * h) & (y < 0.25 * dx))
        return ~wall

    try:
        m = map_run(path, dx, origin, tuple(domain), allowed)
    except RemapError as exc:
        raise SceneError(scene_file, "weir.start_run", str(exc), run) from exc
    rho0 = float(scene["physics"].get("rho0", 1000.0))
    fluid = as_fluid_regions(m, dx, rho0, g)
    near = m.y[m.x < origin[0] + 0.2]  # the water column beside the inlet
    info = {"run": str(path), "snapshot": str(m.snapshot), "t": m.t, "dx_old": m.dx_old, "n_old": m.n_old,
            "level": float(near.max() + 0.5 * dx) if near.size else float(m.y.max() + 0.5 * dx)}
    return fluid, info


def weir_equation_head(q: float, P: float, g: float) -> float:
    """The head [m] over a sharp crest of height P [m] at q [m^2/s]: the mean of the weir equations
    (weirlab.reference: Rehbock, Kindsvater-Carter, SIA, which agree within about 1.5 %)."""
    return _weq_head(q, P, 1.0)


def warm_start(x_in: float, y_floor: float, x_face: float, h: float, q: float, P: float, g: float, dx: float,
               y_top: float) -> list[dict]:
    """Fluid regions near the steady state of a head h [m] (``weir.start = "weir_equations"``): the reservoir
    filled to h and moving at the approach velocity U = q / (P + h) (the inflow's, so that no surge runs from
    the inlet at the start), its surface drawn down towards the crest along Eq. 1 (the upper nappe, x/h in
    [-1, 0], joined linearly to h at x = -3h), and the nappe between Eq. 2 (lower) and Eq. 1 (upper) for
    x/h in [0, 1.5] in strips 2 dx wide, each moving along the nappe's mid-line at the Bernoulli speed
    sqrt(2 g (H - y)) of its mid-point, H = h + (q / (P + h))^2 / 2g the energy head above the crest."""
    top: list[list[float]] = []
    xa = max(x_in, x_face - 3.0 * h)
    for x in _ticks(x_in, xa, 4.0 * dx)[:-1]:
        top.append([x, h])
    y1 = h * float(upper_nappe(-1.0))
    for x in _ticks(xa, x_face - h, 2.0 * dx)[:-1]:
        top.append([x, h + (y1 - h) * (x - xa) / ((x_face - h - xa) or 1.0)])
    for x in _ticks(x_face - h, x_face, dx / 2.0):
        top.append([x, min(h * float(upper_nappe((x - x_face) / h)), y_top - dx)])
    poly = [[x_in, y_floor], [x_face, y_floor]] + top[::-1]
    U = q / (P + h)  # [m/s] the approach velocity of the uniform inflow over the water column (floor at -P)
    fluid = [{"name": "reservoir", "polygon": poly, "velocity": [U, 0.0], "free_surface": h}]
    H = h + U ** 2 / (2.0 * g)  # [m] energy head above the crest
    w = 2.0 * dx
    x = x_face
    k = 0
    while x + w <= x_face + LOWER_RANGE[1] * h + 1e-12:
        xs = _ticks(x, x + w, dx / 2.0)
        lo = [h * float(lower_nappe((t - x_face) / h)) for t in xs]
        up = [min(h * float(upper_nappe((t - x_face) / h)), y_top - dx) for t in xs]
        xm = x + w / 2.0
        ym = 0.5 * h * (float(lower_nappe((xm - x_face) / h)) + float(upper_nappe((xm - x_face) / h)))
        # mid-line slope from the two curves at the strip's ends
        dy = 0.5 * ((lo[-1] + up[-1]) - (lo[0] + up[0])) / w
        speed = math.sqrt(max(2.0 * g * (H - ym), 0.0))
        n = math.hypot(1.0, dy)
        poly = [[t, y] for t, y in zip(xs, lo)] + [[t, y] for t, y in zip(xs[::-1], up[::-1])]
        fluid.append({"name": f"nappe{k}", "polygon": poly, "velocity": [speed / n, speed * dy / n],
                      "free_surface": min(lo)})  # at rho0: a free jet
        x += w
        k += 1
    return fluid


def _ticks(a: float, b: float, step: float) -> list[float]:
    """a, ..., b at about `step` apart (both ends included)."""
    n = max(1, math.ceil((b - a) / step - 1e-9))
    return [a + (b - a) * i / n for i in range(n + 1)]


def check(path: Path, s: dict) -> None:
    """The weir section's cross-key checks of a validated scene: no geometry of its own, a known case, Q and
    z given or set by the case."""
    for key in ("fluid", "walls", "inlets", "outlets"):
        if s.get(key):
            raise SceneError(path, key, "a weir scene takes its geometry from weir.geometry; remove it", s[key])
    w = s["weir"]
    if w["case"] and w["case"] not in cases_of(w):
        raise SceneError(path, "weir.case", "no such case (Table 1 or weir.cases); known: " + ", ".join(cases_of(w)),
                         w["case"])
    for k in ("Q", "z"):
        if k not in w and not w["case"]:
            raise SceneError(path, f"weir.{k}", "missing value (give it or weir.case)")


KEYS_FILE = Path(__file__).resolve().parent / "weir_keys.toml"
ROWS, _ = _schema.read_keys(KEYS_FILE)
# the keys a message about the resolved pieces names: the geometry comes from weir.geometry, the inlet from
# weir.inflow_*
USER_KEYS = {"fluid[].free_surface": "weir.geometry", "fluid[].polygon": "weir.geometry",
             "fluid[].box": "weir.geometry", "domain": "weir.geometry",
             "inlets[].follow_level": "weir.inflow_follows_level", "inlets[].free_surface": "weir.inflow_level"}
# the steady rule of the head, the one of both solvers (weirlab.settle.RULE), unless the scene sets its own
_scene.register(_scene.Section("weir", ROWS, check, build, USER_KEYS,
                               defaults={f"run.steady.{k}": v for k, v in RULE.items()}))
