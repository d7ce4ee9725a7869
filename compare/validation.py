"""The validation document: every measured head of the project, regenerated from run directories.

``python -m compare validation [RUN ...] [-o docs/validation.md]`` (``make validation``) reads each run directory
(default: every run under ``runs/sph`` and ``runs/foam`` that has a summary.json) and writes one Markdown page:
per run the solver, case, discharge, domain and its weir height P, resolution, scheme, status, the settled head
(the steady rule's value; for a run that ran its whole t_end, also the mean over its last ``--tail`` seconds),
the weir-equation band at the run's own P (Rehbock, Kindsvater-Carter, SIA: weirlab.reference) and the
head's distance to it, the measured head and the paper's SPH head where there are ones, the time to the
settled head, the core-seconds, the particle books, and the commit and date of the run. A second table scores
the nappes of every settled run over its settled window (compare.analysis + compare.scores, as the report):
the RMS distance of the upper and lower nappe from Eqs. 1 and 2 (in units of the run's own head h), and the
lower nappe's apex against Eq. 2's and the WES crest's. A third pairs each SPH run that differs from another of
the same discharge and spacing in one setting only (CFL, the speed of sound, P, start, scheme or the whole preset)
with that base: the levers
of the cost, each measured on its own (its head against the base's, and the core-seconds of both). A fourth
gives the head's convergence in the resolution: the observed order, the extrapolated head and the GCI of each
sequence of runs that differ in their resolution only (compare.convergence); a fifth the memory of the start:
the heads of the runs that differ in their start only; a sixth the cheapest run of each solver and discharge
within 1 % of the band (a mapped start paying for the runs it was mapped from); the last the state of each SPH
nappe (compare.nappe_state: its pressure, the share under suction, its thickness, the wall's push at the crest).

The page's record (``-o`` with .json: docs/validation.json) holds every row it shows; the next page carries the
recorded rows of the runs it does not read (their directories are on another machine, or gone), marked so, and a
run directory that is read replaces its row (``--fresh``: no carried rows).

``python -m studies weir-runs`` (``make weir-runs``) makes such run directories.
"""
from __future__ import annotations

import argparse
import datetime as _dt
import json
import math
import sys
from collections.abc import Container
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .analysis import analyse
from .nappe_state import APPROACH, CREST_ZONE, FACE_ROWS, JET_ZONE, MARGIN, STATIONS, SUCTION, nappe_state
from .convergence import describe, extrapolate_two, fit_order
from .readers import RunError, read_run
from .scores import LOWER_REACHES, UPPER_REACHES, reach_bias, score_run, wes_score
from weirlab import rundir
from weirlab.geometry import read_geo
from weirlab.readers import MAPPED_REGION_PREFIX
from weirlab.reference import (MEASURED_HEAD, PAPER_SPH, WEIR_HEIGHT, WES_APEX, WES_RANGE, band_error, lower_nappe,
                               weir_band)
from weirlab.sound import MACH_RULE

REPO = Path(__file__).resolve().parent.parent
DEFAULT_OUT = REPO / "docs" / "validation.md"
TAIL_S = 6.0  # [s] mean over the last TAIL_S of a run that ran its whole t_end (a fixed-length run)
NAPPE_FRAMES = 20  # frames of the settled window the nappes are scored on (evenly spread)

# a recorded row without the key: its run was made before the key, by the rules (one level of particles)
SETTING_DEFAULTS = {"mach": MACH_RULE, "reservoir_dx": 1.0, "refined_to": "floor"}


def mach_of(phys: dict) -> float:
    """the speed-of-sound lever of an SPH run: v_max / c0 of its fastest expected particle (physics.c0_vmax, the
    weir's v_fall), MACH_RULE where c0 is at least the rules' 10 v_max (the automatic rules: a faster sound only
    costs time steps)"""
    c0, vmax = phys.get("c0") or 0.0, phys.get("c0_vmax") or 0.0
    return round(max(MACH_RULE, vmax / c0), 3) if c0 > 0 and vmax > 0 else MACH_RULE


@dataclass
class Row:
    run: str
    solver: str
    case: str
    Q: float | None
    P: float | None
    domain: str
    resolution: float
    scheme: str
    start: str
    status: str
    head: float | None
    t_settled: float | None
    t_end: float | None
    tail: float | None
    band: tuple[float, float] | None
    measured: float | None
    paper: float | None
    core_s: float | None
    particles: str
    commit: str
    date: str
    mesh: str = ""  # VOF: lc_jet, the largest cell where the nappe falls
    nappe: dict | None = None  # {frames, upper, lower, apex, apex_eq2, apex_wes} of the settled window
    settings: dict | None = None  # SPH: what a lever changes (compare_levers): scheme keys, P, start, threads
    rho_err: float | None = None  # SPH: the largest density error max|rho/rho0 - 1| [-]
    mtime: float = 0.0  # [s since the epoch] when summary.json was written (pairs a lever with its base)
    family: tuple = ()  # every setting but the resolution: runs of one family form a convergence sequence
    level: float | None = None  # SPH table start: the initial level above the crest [m] (z - P)
    carried: bool = False  # from the page's record (RECORD): its run directory is not among those read

    @property
    def best_head(self) -> float | None:
        """the tail mean where the run ran on past its settling (the later, better head), else the settled head"""
        return self.tail if self.tail is not None else self.head


RECORD_SUFFIX = ".json"  # the page's record beside it (docs/validation.json): every row, to carry runs not here
RECORD_VERSION = 1


def row_to_json(r: Row) -> dict:
    """a row of the record: every field but carried, and but an SPH row's family (its settings give it)"""
    d = {k: getattr(r, k) for k in Row.__dataclass_fields__ if k != "carried"}
    if r.settings is not None:
        del d["family"]
    else:
        d["family"] = [list(kv) for kv in r.family]
    return d


def row_from_json(d: dict) -> Row:
    """a row of the record (row_to_json), marked carried"""
    d = dict(d)
    unknown = set(d) - set(Row.__dataclass_fields__)
    if unknown:
        raise ValueError(f"unknown row fields {sorted(unknown)}")
    if d.get("settings") is not None:
        d["settings"] = {**SETTING_DEFAULTS, **d["settings"]}
    d["family"] = (sph_family(d["settings"], d.get("level")) if d.get("settings") is not None
                   else tuple(tuple(kv) for kv in d.get("family") or ()))
    if d.get("band") is not None:
        d["band"] = tuple(d["band"])
    return Row(**{**d, "carried": True})


def read_record(path: Path) -> list[Row]:
    """The rows of the record at path ([] if there is none); a record this module cannot read fails loudly."""
    if not path.exists():
        return []
    try:
        doc = json.loads(path.read_text())
        if doc.get("version") != RECORD_VERSION:
            raise ValueError(f"version {doc.get('version')!r}, expected {RECORD_VERSION}")
        return [row_from_json(d) for d in doc["rows"]]
    except (ValueError, KeyError, TypeError, AttributeError) as exc:
        raise RunError(f"{path}: not a validation record this version reads ({exc}); move it away or use --fresh")


def record_text(rows: list[Row]) -> str:
    """the record's JSON, one row per line (a new run changes one line of it)"""
    body = ",\n".join(json.dumps(row_to_json(r), sort_keys=True) for r in rows)
    return f'{{"version": {RECORD_VERSION}, "rows": [\n{body}\n]}}\n'


def merge_record(rows: list[Row], record: list[Row]) -> list[Row]:
    """The rows read from run directories, and the record's rows of every run not among them (by solver and
    run name): a run directory that is here replaces its recorded row."""
    here = {(r.solver, r.run) for r in rows}
    return rows + [r for r in record if (r.solver, r.run) not in here]


band = weir_band  # the name this page's callers and tests use


def _case(name: str, Q: float | None) -> str:
    for r in PAPER_SPH:
        if name.startswith(r.name + "-") and Q is not None and abs(Q - r.Q) < 1e-6:
            return r.name
    return ""


def _status(s: dict) -> str:
    """the run's status; an SPH run's health as well: its largest density error (the core warns past
    checks.density_error) and how many warnings it wrote"""
    st = str(s.get("status", "?"))
    h = s.get("health")
    if isinstance(h, dict) and h.get("rho_err_max") is not None:
        w = len(h.get("warnings") or [])
        st += f", max density error {100 * h['rho_err_max']:.1f} %" + (f", {w} warning{'s' if w > 1 else ''}" if w else "")
    return st


def _commit(s: dict) -> str:
    """the commit a run ran (summary.json's git_commit, 10 digits), -dirty where its tracked files differed"""
    return str(s.get("git_commit", "?"))[:10] + ("-dirty" if s.get("git_dirty") else "")


def read_row(path: Path, tail_s: float = TAIL_S, nappe_frames: int = NAPPE_FRAMES) -> Row:
    run = read_run(path)
    s = run.summary
    num = s.get("numerics", {}) if run.solver == "sph" else {}
    start, level, boxes = "-", None, None
    resolution = run.resolution
    if run.solver == "sph":
        scheme = (f"{num.get('preset', '?')} ({num.get('integrator', '?')}, {num.get('boundary', '?')} walls, "
                  f"CFL {num.get('cfl', '?')})")
        if num.get("dx_fine"):  # refined (sph/refine.c): the row's spacing is the crest's, the reservoir's beside
            resolution = num["dx_fine"]
            scheme += f", reservoir at dx = {num['dx']:g} m"
        try:
            scene = json.loads((path / "scene.json").read_text())
            inl = (scene.get("inlets") or [{}])[0]
            fluid = scene.get("fluid", [])
            boxes = scene.get("refine")  # as given: the core moves their edges onto its lattice (summary.json)
            if len(fluid) == 1:  # a table start: the reservoir at rest up to this level [m]
                level = fluid[0].get("free_surface")
            mapped = bool(fluid) and str(fluid[0].get("name", "")).startswith(MAPPED_REGION_PREFIX)
            start = ("mapped (another run's state)" if mapped else "warm (weir equations)" if len(fluid) > 1
                     else "table (at rest)") + (
                ", inflow over the water column" if inl.get("follow_level") else
                f", inflow below y = {inl.get('p1', [0, 0])[1]:g} m")
        except (OSError, ValueError, AttributeError, IndexError):
            start = "?"
        core_s = s.get("cpu_time_s")
        pc = s.get("particles", {})
        particles = (f"{pc.get('fluid_final', '?')} fluid, lost {pc.get('lost', '?')}, "
                     f"through a wall {pc.get('crossed_wall', '?')}")
    else:
        scheme = "interFoam (VOF)"
        core_s = s.get("cpu_time_s") or (s.get("wall_time_s", 0) * s.get("np", 1) if s.get("wall_time_s") else None)
        particles = f"{s.get('cells', '?')} cells"
    P = run.P if run.P is not None else WEIR_HEIGHT
    domain = "full" if abs(P - WEIR_HEIGHT) < 1e-6 else "trim"
    st = run.steady
    t, y = np.asarray(run.probe_t, float), np.asarray(run.probe_head, float)
    ok = np.isfinite(t) & np.isfinite(y)
    t, y = t[ok], y[ok]
    t_end = float(t[-1]) if t.size else None
    tail = None
    ran_on = st.settled and st.t_settled is not None and t_end is not None and t_end >= st.t_settled + tail_s
    if t.size and t_end is not None and t_end > tail_s and (s.get("status") == "completed" or ran_on):
        tail = float(np.mean(y[t >= t_end - tail_s]))  # a fixed-length run, or one continued past its settling
    date, mtime = "", 0.0
    sj = path / "summary.json"
    if sj.exists():
        mtime = sj.stat().st_mtime
        date = _dt.datetime.fromtimestamp(mtime, _dt.timezone.utc).strftime("%Y-%m-%d")
    mesh, family = "", ()
    if run.solver != "sph":
        prm = s.get("parameters") or {}
        lj, tp, lp = prm.get("lc_jet"), prm.get("t_plate"), prm.get("lc_plate")
        family = (("lc_jet / cell", round(lj / run.resolution, 6) if lj and run.resolution else None),
                  ("t_plate", tp))
        mesh = f"nappe cells <= {lj:g} m" if lj else "nappe cells up to lc_far"
        if tp is not None:
            mesh += ", plate a baffle" if tp == 0 else f", plate {1000 * tp:g} mm"
        if lp and run.resolution and abs(lp / run.resolution - LC_PLATE_RATIO) > 1e-9:
            # cells beside the plate narrower or wider than the mesh's usual cell / 2: another family
            family += (("lc_plate / cell", round(lp / run.resolution, 6)),)
            mesh += f", cells beside the plate {1000 * lp:g} mm wide"
        scheme = f"{scheme}, {mesh}"
        # a lever away from its usual value (the outlet at the floor's level, MULES' cAlpha 1): another family
        for key, usual, text in (("y_down", -prm.get("P", WEIR_HEIGHT), "outlet at y = {:g} m"),
                                 ("cAlpha", 1.0, "interface compression cAlpha {:g}")):
            v = prm.get(key)
            if v is not None and abs(v - usual) > 1e-9:
                family += ((key, v),)
                scheme += ", " + text.format(v)
    nappe = None
    if st.settled and nappe_frames > 0:
        try:
            a = analyse(run, max_frames=nappe_frames)
            sc = score_run(a)
            nappe = {"frames": sc.n_frames, "upper": sc.upper.rms if sc.upper else None,
                     "lower": sc.lower.rms if sc.lower else None, "apex": sc.apex, "apex_eq2": sc.apex_eq2,
                     "apex_wes": sc.apex_wes}
            up, lo = a.profiles.stat("upper")[0], a.profiles.stat("lower")[0]
            nappe["upper_reach"] = reach_bias(a.profiles.x, up, a.head, "upper")
            nappe["lower_reach"] = reach_bias(a.profiles.x, lo, a.head, "lower")
            nappe["h"] = a.head  # [m] the head the nappes are scored in units of
            nappe["shift"] = {"upper": sc.upper_shift, "lower": sc.lower_shift}
            w = sc.lower_wes
            nappe["lower_wes"] = [w.rms, w.bias] if w and w.n else None
            j = int(np.argmin(np.abs(a.profiles.x + a.head)))  # x = -h: Eq. 1's upstream end, in the drawdown
            nappe["level_minus_h"] = float(up[j]) if math.isfinite(up[j]) else None
            if run.solver == "sph":
                nappe["state"] = nappe_state(a).to_json()
        except (RunError, OSError, ValueError) as exc:
            nappe = {"error": str(exc)}
    settings = _settings(num, P, start, s, boxes) if run.solver == "sph" else None
    if settings is not None:
        family = sph_family(settings, level)
    return Row(run.name, "SPH" if run.solver == "sph" else "VOF", _case(run.name, run.Q), run.Q, P, domain,
               resolution, scheme, start, _status(s), st.mean if st.settled else None,
               st.t_settled if st.settled else None, t_end, tail,
               band(run.Q, P) if run.Q else None, MEASURED_HEAD.get(round(run.Q, 3)) if run.Q else None,
               next((r.head for r in PAPER_SPH if r.name == _case(run.name, run.Q)), None),
               core_s, particles, _commit(s), date, mesh, nappe,
               settings, (s.get("health") or {}).get("rho_err_max") if run.solver == "sph" else None, mtime, family,
               level)


def _model(settings: dict, *leave_out: str) -> tuple:
    """An SPH run's settings but its thread count (which changes the cost, not the model) and leave_out, as a
    hashable key"""
    return tuple(sorted((k, repr(v)) for k, v in settings.items() if k != "threads" and k not in leave_out))


def sph_family(settings: dict, level: float | None) -> tuple:
    """An SPH run's model settings and its table start's level (every setting but the resolution): the runs of
    one family form a convergence sequence."""
    return _model({**settings, "level": level})


_GEO = read_geo()
LC_PLATE_RATIO = _GEO["lc_plate"] / _GEO["lc"]  # the VOF mesh's usual width of the cells beside the plate [lc]
SCHEME_KEYS = ("kernel", "viscosity", "boundary", "density", "integrator")  # what a preset sets (sph/scene_keys.toml)
LEVER_KEYS = ("preset", *SCHEME_KEYS, "cfl", "h_over_dx")


def _settings(num: dict, P: float, start: str, s: dict, boxes: list | None = None) -> dict:
    """what may differ between two SPH runs of one discharge and spacing: a lever of the cost. boxes: the
    refinement boxes as the scene gave them (scene.json; else summary.json's, whose edges the core has moved onto
    its lattice, by up to dx / 2: not a setting that differs between spacings)"""
    out = {k: num.get(k) for k in LEVER_KEYS}
    out["mach"] = mach_of(s.get("physics") or {})
    # refinement (sph/refine.c): the spacing outside the boxes in units of the spacing inside them (1: one level)
    out["reservoir_dx"] = round(num["dx"] / num["dx_fine"], 6) if num.get("dx_fine") else 1.0
    # how deep the refined crest zone reaches (weir.refine_depth): to the floor (and one level: "floor" too, so
    # that refinement over the whole depth is one lever), or its bottom's depth below the crest [m]
    crest = next((b["box"] for b in (boxes if boxes is not None else num.get("refine")) or []
                  if b.get("name") == "crest"), None)
    out["refined_to"] = "floor" if crest is None or crest[1] <= -P else f"{-crest[1]:.3g} m below the crest"
    begin, _, inflow = start.partition(", ")
    out.update({"P": round(P, 6), "start": begin, "inflow": inflow, "threads": s.get("threads")})
    return out


@dataclass
class Lever:
    run: Row
    base: Row
    key: str  # the one setting that differs


# settings that come together as one lever: a preset sets the scheme keys (sph/scene_keys.toml), a refinement
# the reservoir's spacing and how deep the refined crest zone reaches (weir.refine, weir.refine_depth)
LEVER_GROUPS = {"preset": SCHEME_KEYS, "reservoir_dx": ("refined_to",)}


def _one_lever(diff: list[str]) -> list[str]:
    """the settings two runs differ in, with a group of LEVER_GROUPS (its lead setting and any of the others)
    counted as its lead setting alone"""
    for lead, rest in LEVER_GROUPS.items():
        if lead in diff and all(k == lead or k in rest for k in diff):
            return [lead]
    return diff


def compare_levers(rows: list[Row]) -> list[Lever]:
    """Each SPH run that differs from another run of the same discharge and spacing in exactly one setting,
    the other holding the usual value of it (the most common among the page's SPH runs): the lever and its
    base, both with a head (settled, or a tail mean). Of several bases of one lever, the one whose run ended
    nearest in time (the same batch, the same machine load). A run may be the lever of two settings (a refined
    crest zone of limited depth: against the one-level run, and against the refinement to the floor)."""
    sph = [r for r in rows if r.settings is not None and r.Q is not None]
    usual: dict[str, object] = {}
    for k in (sph[0].settings if sph else {}):
        vals = [repr(r.settings[k]) for r in sph]
        usual[k] = max(sorted(set(vals)), key=vals.count)
    out = []
    for r in sph:
        for b in sph:
            if b is r or abs(b.Q - r.Q) > 1e-9 or abs(b.resolution - r.resolution) > 1e-12:
                continue
            if r.best_head is None or b.best_head is None:
                continue  # a run that never settled says nothing of what its lever gives
            if r.level is not None and b.level is not None and abs(r.level - b.level) > 1e-9:
                continue  # two table starts at different levels differ in their start too (A1 / A2 / A3)
            diff = [k for k in r.settings if r.settings[k] != b.settings.get(k)
                    and r.settings[k] is not None and b.settings.get(k) is not None]  # None: not recorded
            diff = _one_lever(diff)  # the scheme keys come with the preset, the zone's depth with the refinement
            if len(diff) == 1 and repr(b.settings[diff[0]]) == usual[diff[0]]:
                out.append(Lever(r, b, diff[0]))
    best: dict[tuple[str, str], Lever] = {}
    for lv in out:
        cur = best.get((lv.run.run, lv.key))
        if cur is None or abs(lv.base.mtime - lv.run.mtime) < abs(cur.base.mtime - cur.run.mtime):
            best[(lv.run.run, lv.key)] = lv
    return sorted(best.values(), key=lambda lv: (lv.key, lv.run.Q, -lv.run.resolution, lv.run.run))


def _keep_newest(group: dict, key, r: Row) -> None:
    """group[key] = r unless the run there is newer (of several runs with one key, the newest counts)"""
    if key not in group or r.mtime > group[key].mtime:
        group[key] = r


@dataclass
class Sequence:
    rows: list[Row]  # one run per resolution, coarsest first
    fit: dict | None  # compare.convergence.fit_order of their settled heads (three or more resolutions)


def convergence_sequences(rows: list[Row]) -> list[Sequence]:
    """The settled runs of one solver and discharge that differ in their resolution only (the same
    ``family``: every other setting equal), two or more resolutions: the head's convergence. Of several runs
    at one resolution, the newest."""
    groups: dict[tuple, dict[float, Row]] = {}
    for r in rows:
        if r.head is None or r.Q is None or not r.family:
            continue
        g = groups.setdefault((r.solver, round(r.Q, 6), r.family), {})
        _keep_newest(g, round(r.resolution, 9), r)
    out = []
    for g in groups.values():
        if len(g) < 2:
            continue
        seq = sorted(g.values(), key=lambda r: -r.resolution)
        out.append(Sequence(seq, fit_order([r.resolution for r in seq], [r.head for r in seq])))
    return sorted(out, key=lambda q: (q.rows[0].solver, q.rows[0].Q, q.rows[0].run))


def _asymptotic(q: Sequence) -> bool:
    return bool(q.fit and q.fit["p"] is not None and not q.fit["at_bound"])


def borrowed_order(q: Sequence, seqs: list[Sequence]) -> Sequence | None:
    """For a sequence of two resolutions: the sequence of the same solver and settings (``family``) at
    another discharge whose order was observed (three or more resolutions, monotone, not at the search
    bound), the nearest in discharge; None if there is none."""
    fam, solver, Q = q.rows[0].family, q.rows[0].solver, q.rows[0].Q
    donors = [d for d in seqs if d is not q and _asymptotic(d) and d.rows[0].solver == solver
              and d.rows[0].family == fam]
    return min(donors, key=lambda d: abs(d.rows[0].Q - Q), default=None)


def _render_convergence(seqs: list[Sequence]) -> list[str]:
    if not seqs:
        return []
    lines = ["## Convergence in the resolution", "",
             "The settled heads of the runs of one solver and discharge that differ in their resolution only (the "
             "newest run at each): the observed order p of h(dx) = h0 + C dx^p through three or more of them "
             "(generalised Richardson extrapolation; Roache 1998, Celik et al. 2008), the extrapolated head h0, "
             "and the grid convergence index of the finest head (GCI, Celik et al. 2008, safety factor 1.25): the "
             "finest head is within it of h0 if the sequence is asymptotic. An order at the search bound, or an "
             "oscillatory sequence, says the heads are not yet in the asymptotic range (no h0 or GCI is given "
             "then): their differences are of the size of the settled head's own scatter (a few mm for the SPH). "
             "Two resolutions give no order; where the same solver with the same settings has an observed order "
             "at another discharge, h0 and the GCI of two resolutions use it (Richardson extrapolation with an "
             "assumed order, Roache 1998, safety factor 3): an estimate, marked (assumed).",
             ""]
    hdr = ["solver", "Q [l/s]", "runs (coarsest first)", "dx / cell [m]", "settled heads [m]", "observed order",
           "extrapolated h0 [m]", "GCI of the finest", "finest vs band at P", "h0 vs band at P"]
    lines.append("| " + " | ".join(hdr) + " |")
    lines.append("|" + "---|" * len(hdr))
    for q in seqs:
        f, fine = q.fit, q.rows[-1]
        asymptotic = _asymptotic(q)
        h0 = f["h0"] if asymptotic else None  # an order at the search bound extrapolates nothing
        gci = f["gci_fine"] if asymptotic else None
        order = describe(f) if f else "two resolutions: no order"
        donor = borrowed_order(q, seqs) if f is None else None
        if donor is not None:
            two = extrapolate_two([r.resolution for r in q.rows], [r.head for r in q.rows], donor.fit["p"])
            if two is not None:
                h0, gci = two["h0"], two["gci_fine"]
                order = f"two resolutions; p = {donor.fit['p']:.2f} of {donor.rows[0].Q * 1000:.0f} l/s (assumed)"
        lines.append("| " + " | ".join([
            fine.solver, _f(fine.Q * 1000, ".0f"), ", ".join(r.run for r in q.rows),
            " / ".join(f"{r.resolution:g}" for r in q.rows), " / ".join(_f(r.head) for r in q.rows),
            order, _f(h0), _pct(gci).lstrip("+") if gci is not None else "-",
            _pct(band_error(fine.head, fine.band)), _pct(band_error(h0, fine.band)) if h0 else "-"]) + " |")
    lines.append("")
    return lines


def start_memory(rows: list[Row]) -> list[list[Row]]:
    """The settled SPH runs of one discharge and spacing that differ in their start only (table start at
    another level, or warm start): does the head remember where the run began? Of several runs with one
    start, the newest; groups of two or more starts, each ordered by start."""
    groups: dict[tuple, dict[tuple, Row]] = {}
    for r in rows:
        if r.settings is None or r.head is None or r.Q is None:
            continue
        rest = _model(r.settings, "start")
        g = groups.setdefault((round(r.Q, 6), round(r.resolution, 9), rest), {})
        _keep_newest(g, (r.settings["start"], -1.0 if r.level is None else r.level), r)
    out = [[g[k] for k in sorted(g)] for g in groups.values() if len(g) >= 2]
    return sorted(out, key=lambda g: (g[0].Q, -g[0].resolution, g[0].run))


WITHIN = 0.01  # [-] the distance to the band of a head the cheapest-run table counts as on the weir equations


def source_of(row: Row, names: Container[str] = frozenset()) -> str | None:
    """The run a mapped start began from, by its name (<name>-from-<source>[-after<s>][-mach<M>]; sph.__main__
    .run_name): of the source's name with and without the suffixes, the longest that is among names (else the
    shortest); None for a run that was not mapped"""
    if "-from-" not in row.run:
        return None
    cands = [row.run.split("-from-", 1)[1]]
    for suffix in ("-mach", "-after"):  # the suffixes run_name appends after the source's name, last first
        head, sep, tail = cands[-1].rpartition(suffix)
        if sep and tail and tail.replace(".", "", 1).isdigit():
            cands.append(head)
    return next((c for c in cands if c in names), cands[-1])


def chain_cost(row: Row, by_name: dict[str, Row]) -> tuple[float | None, list[str]]:
    """The core-seconds of a run and of the runs its start was mapped from (a chain), and their names; None
    where one of them is not on the page (its cost is unknown)"""
    total, names, r = 0.0, [], row
    while r is not None and r.run not in names:
        if r.core_s is None:
            return None, names
        total += r.core_s
        names.append(r.run)
        src = source_of(r, by_name.keys())
        if src is None:
            return total, names
        r = by_name.get(src)
    return (None if r is None else total), names


def cheapest_within(rows: list[Row], within: float = WITHIN) -> list[tuple[Row, float, list[str], int, int]]:
    """Per discharge and solver, the run of the least core-seconds (its own and its start's chain) whose head
    (the tail mean where it ran on, else the settled head) is within `within` of the weir-equation band at its
    own P: (run, core-s of the chain, the chain's runs, and of the runs of its solver, discharge and resolution:
    those within, those with a head)"""
    by_name = {r.run: r for r in rows if r.solver == "SPH"}
    groups: dict[tuple, list[tuple[Row, float, list[str]]]] = {}
    counts: dict[tuple, list[int]] = {}
    for r in rows:
        h = r.best_head
        if r.Q is None or h is None or r.band is None:
            continue
        e = band_error(h, r.band)
        c = counts.setdefault((round(r.Q, 6), r.solver, round(r.resolution, 9)), [0, 0])
        c[1] += 1
        if e is None or abs(e) > within:
            continue
        c[0] += 1
        cost, chain = chain_cost(r, by_name) if r.solver == "SPH" else (r.core_s, [r.run])
        if cost is not None:
            groups.setdefault((round(r.Q, 6), r.solver), []).append((r, cost, chain))
    out = []
    for key in sorted(groups):
        r, cost, chain = min(groups[key], key=lambda g: (g[1], g[0].run))
        n_in, n = counts[(*key, round(r.resolution, 9))]
        out.append((r, cost, chain, n_in, n))
    return out


def _render_cheapest(found: list[tuple[Row, float, list[str], int, int]]) -> list[str]:
    if not found:
        return []
    lines = ["## The cheapest run on the weir equations", "",
             f"Per discharge and solver, the run of this page with the fewest core-seconds whose head (the tail mean "
             f"where it ran on past its settling, else the settled head) lies within {100 * WITHIN:g} % of the "
             "weir-equation band at its own P. A start mapped from another run counts the core-seconds of the "
             "runs it was mapped from as well (the chain, named). The last column counts the runs of that solver, "
             "discharge and resolution that land within it: a resolution whose runs land within by chance is "
             "cheap but not reliable.", ""]
    hdr = ["Q [l/s]", "solver", "run", "dx / cell [m]", "head [m]", "vs band at own P", "core-s (chain)",
           "runs at its dx within / all"]
    lines.append("| " + " | ".join(hdr) + " |")
    lines.append("|" + "---|" * len(hdr))
    for r, cost, chain, n_in, n in found:
        h = r.best_head
        lines.append("| " + " | ".join([
            _f(r.Q * 1000, ".0f"), r.solver, r.run, f"{r.resolution:g}", _f(h), _pct(band_error(h, r.band)),
            f"{cost:.0f}" + (f" ({' + '.join(chain)})" if len(chain) > 1 else ""), f"{n_in} / {n}"]) + " |")
    lines.append("")
    return lines


def _render_start_memory(groups: list[list[Row]]) -> list[str]:
    if not groups:
        return []
    lines = ["## Memory of the start", "",
             "SPH runs of one discharge and spacing that differ in their start only: the table start (the reservoir "
             "at rest up to the level z - P above the crest) at different levels, and the warm start (the weir "
             "equations' level and nappe). A model without memory of its start settles to one head from each: the "
             "spread is (largest - smallest) / mean, of the settled heads and, where two or more runs ran on past "
             "their settling, of their tail means. Beside them the time-mean surface at x = -h (h the run's head; "
             "Eq. 1's upstream end, in the drawdown towards the crest) over the settled window: where those agree "
             "and the heads at the gauge do not, the runs pass the discharge over the crest alike and differ in "
             "the reservoir between the gauge and the crest (its surface slope).", ""]
    hdr = ["Q [l/s]", "dx [m]", "runs", "starts", "settled heads [m]", "spread", "tail heads [m]", "tail spread",
           "surface at x = -h [m]", "spread at -h"]
    lines.append("| " + " | ".join(hdr) + " |")
    lines.append("|" + "---|" * len(hdr))
    spread = lambda v: f"{100 * (max(v) - min(v)) / (sum(v) / len(v)):.1f} %" if len(v) >= 2 else "-"  # noqa: E731
    for g in groups:
        heads = [r.head for r in g]
        tails = [r.tail for r in g if r.tail is not None]
        starts = [r.settings["start"].split(" (")[0] + (f" at {r.level:g} m" if r.level is not None else "")
                  for r in g]
        near = [(r.nappe or {}).get("level_minus_h") for r in g]
        lines.append("| " + " | ".join([
            _f(g[0].Q * 1000, ".0f"), f"{g[0].resolution:g}", ", ".join(r.run for r in g), "; ".join(starts),
            " / ".join(_f(h) for h in heads), spread(heads), " / ".join(_f(r.tail) for r in g), spread(tails),
            " / ".join(_f(v) for v in near), spread([v for v in near if v is not None])]) + " |")
    lines.append("")
    return lines


def _f(v, fmt=".4f") -> str:
    return "-" if v is None or (isinstance(v, float) and not math.isfinite(v)) else format(v, fmt)


def _pct(v) -> str:
    return "-" if v is None else f"{100 * v:+.1f} %"


def render(rows: list[Row]) -> str:
    lines = ["# Validation: every measured head, from run directories", "",
             "Generated by `make validation` (`python -m compare validation`) from the run directories listed; "
             "regenerate it after new runs. Heads are the free-surface elevation above the crest 1.5 m upstream. "
             "`settled` is the steady rule's value (weirlab/settle.py); `tail` the mean over the last "
             f"{TAIL_S:g} s of a run that ran its whole t_end or ran on at least that long past its settling "
             "(`python -m sph weir --resume RUN --fixed`): where the two differ, the rule stopped during a slow "
             "transient. The yardstick of a model is the band of the "
             "weir equations (Rehbock 1929, Kindsvater-Carter, SIA) at the model's OWN weir height P (the trimmed "
             "domain's is 2.0 m, the full one's 2.8 m): `vs band` is 0 inside it. The measured heads (0.565 / 0.474 / "
             "0.406 m at 156 / 111 / 89 l/s) sit 4-6 % above every weir equation at 89 and 111 l/s: they are shown, "
             "not used as targets. core-s = CPU seconds of the solver (all threads; for a VOF run whose summary.json has "
             "no cpu_time_s, the driver's wall seconds times its ranks). An SPH run's status gives its largest density "
             "error max|rho/rho0 - 1| (the weakly compressible model wants about 1 %; the core warns past the "
             "scene's checks.density_error). `commit` is the source a run ran, `-dirty` where its tracked files "
             "differed from that commit (a run whose summary.json has git_dirty read both when it started; an older "
             "one read its commit when it ended).", ""]
    carried = sum(r.carried for r in rows)
    if carried:
        lines[-2] += (f" {carried} of the {len(rows)} rows (dated in *italics*) are carried from the page's record, "
                      "docs/validation.json: their run directories were not on the machine that wrote this page (each "
                      "row names the commit and date of its run; `make weir-runs`, `make run-sph` and `make run-foam` "
                      "make them again, and a run directory that is here replaces its recorded row; "
                      "`python -m compare validation --fresh` drops them).")
    hdr = ["run", "solver", "case", "Q [l/s]", "domain (P [m])", "dx / cell [m]", "scheme", "start, inflow", "status",
           "settled head [m]", "t_settled [s]", "tail head [m] (t_end)", "band at P [m]", "settled vs band",
           "tail vs band", "measured [m] (vs)", "paper SPH [m]", "core-s", "particles", "commit", "date"]
    lines.append("| " + " | ".join(hdr) + " |")
    lines.append("|" + "---|" * len(hdr))
    key = lambda r: (r.solver, r.Q or 0, r.domain, -r.resolution, r.run)  # noqa: E731
    for r in sorted(rows, key=key):
        h = r.head if r.head is not None else r.tail
        meas = f"{r.measured:.3f} ({_pct((h - r.measured) / r.measured)})" if (r.measured and h) else "-"
        lines.append("| " + " | ".join([
            r.run, r.solver, r.case or "-", _f(r.Q * 1000 if r.Q else None, ".0f"), f"{r.domain} ({_f(r.P, 'g')})",
            f"{r.resolution:g}", r.scheme, r.start, r.status, _f(r.head), _f(r.t_settled, ".1f"),
            f"{_f(r.tail)} ({_f(r.t_end, '.0f')} s)" if r.tail is not None else "-",
            f"{r.band[0]:.4f}-{r.band[1]:.4f}" if r.band else "-", _pct(band_error(r.head, r.band)),
            _pct(band_error(r.tail, r.band)), meas, _f(r.paper, ".3f"), _f(r.core_s, ".0f"), r.particles,
            r.commit, f"*{r.date}*" if r.carried else r.date]) + " |")
    lines.append("")
    lines += _render_levers(compare_levers(rows))
    lines += _render_convergence(convergence_sequences(rows))
    lines += _render_start_memory(start_memory(rows))
    lines += _render_cheapest(cheapest_within(rows))
    if not any(r.nappe for r in rows):
        return "\n".join(lines)
    lines += ["## Nappes", "",
              "Every settled run's nappes over its settled window (up to "
              f"{NAPPE_FRAMES} frames): the RMS distance of the upper nappe from Eq. 1 (-1 < x/h < 2) and of the lower "
              "nappe from Eq. 2 (0 < x/h < 1.5), in units of the run's own head h, and the lower nappe's apex "
              "(x/h, y/h) beside Eq. 2's and the WES crest's. Eqs. 1-2 are fits to the experiment's nappes. Where along "
              "the nappe a misfit lies: the mean deviation (> 0 above the equation) on the reaches of each range, "
              f"x/h = {_reaches(UPPER_REACHES)} of the upper nappe and {_reaches(LOWER_REACHES)} of the lower "
              "(`-`: a row recorded before the page read them).", ""]
    nh = ["run", "solver", "Q [l/s]", "dx / cell [m]", "frames", "upper RMS / h", "lower RMS / h",
          "upper bias / h by reach", "lower bias / h by reach",
          "lower apex (x/h, y/h)", "Eq. 2 apex", "WES apex"]
    lines.append("| " + " | ".join(nh) + " |")
    lines.append("|" + "---|" * len(nh))
    ap = lambda a: f"({a[0]:.3f}, {a[1]:.3f})" if a else "-"  # noqa: E731
    for r in sorted(rows, key=key):
        n = r.nappe
        if not n:
            continue
        if "error" in n:
            lines.append("| " + " | ".join([r.run, r.solver, _f(r.Q * 1000 if r.Q else None, ".0f"),
                                            f"{r.resolution:g}", "-", f"not scored: {n['error']}", "-", "-", "-",
                                            "-", "-", "-"]) + " |")
            continue
        lines.append("| " + " | ".join([r.run, r.solver, _f(r.Q * 1000 if r.Q else None, ".0f"), f"{r.resolution:g}"
                                        + (f" ({r.mesh})" if r.mesh else ""), str(n["frames"]),
                                        _f(n["upper"], ".3f"), _f(n["lower"], ".3f"),
                                        " / ".join(_f(b, "+.3f") for b in n.get("upper_reach") or [None]),
                                        " / ".join(_f(b, "+.3f") for b in n.get("lower_reach") or [None]),
                                        ap(n["apex"]),
                                        ap(n["apex_eq2"]), ap(WES_APEX)]) + " |")
    lines.append("")
    lines += _render_nappe_shift(sorted(rows, key=key))
    lines += _render_nappe_state(sorted(rows, key=key))
    return "\n".join(lines)


def _render_nappe_shift(rows: list[Row]) -> list[str]:
    rows = [r for r in rows if r.nappe and r.nappe.get("shift")]
    if not rows:
        return []
    eq2_wes = _wes_eq2_bias()
    lines = ["## Where the nappes miss: a shift, and the other yardstick", "",
             "Two readings of the same time-mean nappes as the table above. First, the horizontal shift s of Eq. 1 and "
             "of Eq. 2 that brings each closest to the run's nappe (compare.scores.nappe_shift; s < 0: the run's "
             "nappe is the equation moved upstream by |s| h), the RMS left at that shift, and s in units of the "
             "run's spacing: a misfit that one shift removes lies in where the jet leaves the crest, not in how it "
             "falls, and a shift that scales with dx is the model's resolution of the crest. Second, the lower nappe "
             f"against the WES standard crest from its apex ({WES_APEX[0]:.3f} h, {WES_APEX[1]:.3f} h) to x = "
             f"{WES_RANGE[1]:g} h (weirlab.reference.wes_lower_nappe: the lower nappe of a ventilated sharp-crested "
             "weir from the USBR / WES measurements, not this experiment's): its RMS and mean deviation. Eq. 2 itself "
             f"lies {abs(eq2_wes):.3f} h {'above' if eq2_wes > 0 else 'below'} it on that range "
             "(mean), so the two yardsticks differ by as much as the fine runs miss either.", ""]
    hdr = ["run", "solver", "Q [l/s]", "dx / cell [m]", "upper: shift / h (RMS at it)", "lower: shift / h (RMS at it)",
           "shift / dx (upper, lower)", "lower vs WES: RMS / bias [h]"]
    lines.append("| " + " | ".join(hdr) + " |")
    lines.append("|" + "---|" * len(hdr))
    cell = lambda v: f"{v[0]:+.3f} ({v[1]:.3f})" if v else "-"  # noqa: E731
    for r in rows:
        n = r.nappe
        sh = n["shift"]
        # in units of the run's nominal dx (numerics.dx): the shift is the whole profile's, not the crest particles'
        per_dx = " / ".join(_f(v[0] * n["h"] / r.resolution if v and n.get("h") else None, "+.2f")
                            for v in (sh.get("upper"), sh.get("lower")))
        w = n.get("lower_wes")
        lines.append("| " + " | ".join([r.run, r.solver, _f(r.Q * 1000 if r.Q else None, ".0f"), f"{r.resolution:g}",
                                        cell(sh.get("upper")), cell(sh.get("lower")), per_dx,
                                        f"{w[0]:.3f} / {w[1]:+.3f}" if w else "-"]) + " |")
    lines.append("")
    return lines


def _wes_eq2_bias() -> float:
    """the mean of Eq. 2 - WES over WES_RANGE [h]: Eq. 2 scored as a lower nappe against the WES crest"""
    xh = np.linspace(WES_RANGE[0], WES_RANGE[1], 401)
    return wes_score(xh, lower_nappe(xh), 1.0).bias


def _render_nappe_state(rows: list[Row]) -> list[str]:
    rows = [r for r in rows if r.nappe and r.nappe.get("state")]
    if not rows:
        return []
    lines = ["## The nappe's state (SPH)", "",
             "What the water in each settled SPH nappe feels, read off its fluid particles over the settled window "
             "(compare/nappe_state.py): in the crest zone "
             f"({CREST_ZONE[0]:g} <= x/h < {CREST_ZONE[1]:g}) and in the jet ({JET_ZONE[0]:g} <= x/h < {JET_ZONE[1]:g}), "
             f"between {MARGIN:g} h below Eq. 2 and {MARGIN:g} h above Eq. 1, the mean pressure, its 5 % quantile and "
             f"the share of the particles under suction (p < -{SUCTION:g} rho0 g h); the thickness of the nappe (upper "
             f"minus lower of the time-mean profiles) at x = {' and '.join(f'{s:.1f} h' for s in STATIONS)} in units of "
             "h, beside Eqs. 1-2's; and how hard the wall within 2 h of the crest pushes on the water (a dynamic "
             "wall: its particles' mean pressure; a repulsive wall, whose particles carry none: its Lennard-Jones force on "
             "the fluid per length of that wall; `-`: a row recorded before the page read it). A "
             "ventilated nappe is a free jet at about the atmosphere's pressure: suction in it is the model's, not "
             "the flow's (the tensile side of the equation of state), and draws the jet in towards the weir. Last, "
             "the mean Bernoulli head E = y + |u|^2 / 2g + p / (rho0 g) above the crest, in units of h, of the "
             f"approach (the fluid column within {APPROACH:g} h of the head gauge), the crest zone and the jet: an "
             "inviscid flow carries the approach's E (1 plus the approach velocity's head, 1.003 to 1.011 from 56 to 200 l/s at P = 2 m) into the jet, so "
             "a jet's E below that is head the model lost on the way; the approach column's own E scatters by several "
             "per cent, its pressure carrying the weakly compressible model's acoustic noise (`-`: a row recorded "
             "before the page read it). Last, how far the water keeps from the plate's upstream face below the crest "
             f"(y/h = {FACE_ROWS[0]:g} to {FACE_ROWS[1]:g}: per row of height dx, the fluid particle nearest the face), "
             "in units of that particle's spacing (dx; dx/2 inside a refinement box): 0.5 is the lattice with the "
             "wall line half-way; more is a gap the wall holds open, "
             "which moves the face the flow turns up along upstream by the excess (`-`: a row recorded before the "
             "page read it).", ""]
    hdr = ["run", "Q [l/s]", "dx [m]", "scheme", "head [m]", "crest p mean / q05 [kPa]", "crest suction",
           "jet p mean / q05 [kPa]", "jet suction",
           f"thickness / h at {', '.join(f'{s:.1f} h' for s in STATIONS)} (Eqs. 1-2)",
           "wall's push at the crest [kPa]", "Bernoulli head / h: approach, crest, jet",
           "water's distance from the upstream face [spacing]"]
    lines.append("| " + " | ".join(hdr) + " |")
    lines.append("|" + "---|" * len(hdr))
    kpa = lambda v: _f(None if v is None or not math.isfinite(v) else v / 1000.0, ".2f")  # noqa: E731
    for r in rows:
        s = r.nappe["state"]
        c, j = s["crest"], s["jet"]
        th = " / ".join(_f(s["thickness"].get(k), ".3f") for k in sorted(s["thickness"], key=float))
        te = " / ".join(_f(s["thickness_eq"].get(k), ".3f") for k in sorted(s["thickness_eq"], key=float))
        lines.append("| " + " | ".join([
            r.run, _f(r.Q * 1000 if r.Q else None, ".0f"), f"{r.resolution:g}", r.scheme.split(" (")[0],
            _f(r.head), f"{kpa(c['p_mean'])} / {kpa(c['p_q05'])}", _pct(c["suction"]).lstrip("+"),
            f"{kpa(j['p_mean'])} / {kpa(j['p_q05'])}", _pct(j["suction"]).lstrip("+"), f"{th} ({te})",
            kpa(s["wall_p_crest"]),
            " / ".join(_f((z or {}).get("energy"), ".3f") for z in (s.get("approach"), c, j)),
            _f(s.get("face_gap"), ".2f")]) + " |")
    lines.append("")
    return lines


def _reaches(edges: tuple[float, ...]) -> str:
    return ", ".join(f"{a:g} to {b:g}" for a, b in zip(edges[:-1], edges[1:]))


def _val(x) -> str:
    return f"{x:g}" if isinstance(x, float) else str(x)


def _lever_label(lv: Lever) -> str:
    """'key: base -> run', and for the refinement the depth of its refined zone where it is not the floor"""
    b, r = lv.base.settings, lv.run.settings
    label = f"{lv.key}: {_val(b[lv.key])} -> {_val(r[lv.key])}"
    if lv.key == "reservoir_dx" and r.get("refined_to") != b.get("refined_to"):
        label += f", refined to {r['refined_to']}"
    return label


def _render_levers(levers: list[Lever]) -> list[str]:
    if not levers:
        return []
    lines = ["## Levers of the cost", "",
             "Each SPH run that differs from another of the same discharge and spacing in one setting only (the other "
             "holding the setting's usual value, the most common on this page; a run of another preset that differs "
             "in the scheme keys only, kernel, viscosity, boundary, density and integrator, counts as one lever: the preset; "
             "mach is the speed-of-sound lever, v_max / c0 of the fastest expected particle, 0.1 by the automatic rules; "
             "reservoir_dx is the refinement lever, the spacing outside the refinement boxes over the crest and the jet "
             "in units of the spacing inside them, 1 for one level, and its run is listed at the crest's spacing; a refined "
             "run whose crest zone ends above the floor counts as that lever against the one-level run; refined_to "
             "is how deep the refined crest zone reaches, against the refinement to the floor), beside that base: the head each "
             "gives (the tail mean where the run ran on past its settling, else the settled head), their difference, the lever's head against the band at its own P, "
             "the simulated time to the settled head, the core-seconds and their ratio (base / lever: above 1 the "
             "lever is cheaper), and the largest density error of each. Of several bases, the one that ran nearest "
             "in time (the same machine load): core-s ratios of runs made far apart are rough. A start mapped from "
             "another run's state counts its own core-s only; the run it started from (named in its scene's name, "
             "-from-RUN) is listed on this page with its own.", ""]
    hdr = ["run", "lever", "base run", "Q [l/s]", "dx [m]", "head [m] (base)", "vs base", "vs band at own P",
           "t_settled [s] (base)", "core-s (base)", "cheaper by", "max density error (base)"]
    lines.append("| " + " | ".join(hdr) + " |")
    lines.append("|" + "---|" * len(hdr))
    for lv in levers:
        r, b = lv.run, lv.base
        hr, hb = r.best_head, b.best_head
        lines.append("| " + " | ".join([
            r.run, _lever_label(lv), b.run,
            _f(r.Q * 1000, ".0f"), f"{r.resolution:g}", f"{_f(hr)} ({_f(hb)})",
            _pct((hr - hb) / hb) if hr and hb else "-", _pct(band_error(hr, r.band)),
            f"{_f(r.t_settled, '.1f')} ({_f(b.t_settled, '.1f')})", f"{_f(r.core_s, '.0f')} ({_f(b.core_s, '.0f')})",
            f"{b.core_s / r.core_s:.2f}x" if r.core_s and b.core_s else "-",
            f"{_f(None if r.rho_err is None else 100 * r.rho_err, '.1f')} % ({_f(None if b.rho_err is None else 100 * b.rho_err, '.1f')} %)",
        ]) + " |")
    lines.append("")
    return lines


def _default_runs() -> list[Path]:
    out = []
    for sub in ("sph", "foam"):
        d = REPO / "runs" / sub
        if d.is_dir():
            out += sorted(p for p in d.iterdir() if (p / "summary.json").is_file())
    return out


def write_atomic(path: Path, text: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    rundir.write_atomic(path, text)


def main_validation(argv: list[str]) -> int:
    ap = argparse.ArgumentParser(prog="python -m compare validation",
                                 description="Write the validation page (every head, its yardsticks) from run "
                                             "directories.")
    ap.add_argument("runs", nargs="*", type=Path, metavar="RUN", help="run directories (default: runs/sph/*, runs/foam/*)")
    ap.add_argument("-o", "--out", type=Path, default=DEFAULT_OUT, help="the page (default: docs/validation.md)")
    ap.add_argument("--fresh", action="store_true",
                    help="only the runs read now: do not carry the rows of the page's record (OUT with .json) "
                         "whose run directories are not here")
    ap.add_argument("--nappe-frames", type=int, default=NAPPE_FRAMES, metavar="N",
                    help="frames of each settled window the nappes are scored on (0: no nappe table; default "
                         "%(default)s)")
    a = ap.parse_args(argv)
    if a.nappe_frames < 0:
        print(f"compare validation: --nappe-frames: must be >= 0 (got {a.nappe_frames})", file=sys.stderr)
        return 2
    runs = a.runs or _default_runs()
    if not runs:
        print("compare validation: no run directory (make weir-runs, make run-sph, make run-foam)", file=sys.stderr)
        return 1
    rows, bad = [], []
    for p in runs:
        try:
            rows.append(read_row(p, nappe_frames=a.nappe_frames))
        except (RunError, OSError, ValueError, KeyError) as exc:
            bad.append(f"{p}: {exc}")
    for b in bad:
        print(f"compare validation: skipped {b}", file=sys.stderr)
    record_path = a.out.with_suffix(RECORD_SUFFIX)
    try:
        record = [] if a.fresh else read_record(record_path)
    except RunError as exc:
        print(f"compare validation: {exc}", file=sys.stderr)
        return 2
    n_read = len(rows)
    rows = merge_record(rows, record)
    if not rows:
        return 1
    write_atomic(record_path, record_text(rows))
    write_atomic(a.out, render(rows))
    print(f"compare validation: {n_read} runs read, {len(rows) - n_read} carried from {record_path} -> {a.out}")
    return 0
