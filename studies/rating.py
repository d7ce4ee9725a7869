"""The rating curve: the head h against the discharge Q of both solvers, beside the weir equations.

``python -m studies.rating`` (``make rating``) runs or reuses one SPH and one VOF run per discharge (default
56, 89, 111, 133, 156, 200 l/s), dispatched as independent jobs through studies.engine, and writes a page
beside the report (``reports/rating/``: index.html, rating.md, rating.png, cd.png, rating.json), written under
a temporary name and renamed:
- h(Q) of each run (the settled head at the gauge 1.5 m upstream), the band of the weir equations (Rehbock
  1929, Kindsvater-Carter, SIA: weirlab.reference) at each model's OWN weir height P (read from the run: the
  trimmed SPH domain's is 2.0 m, the full domain's and the VOF's 2.8 m), and the three measured heads (0.565 /
  0.474 / 0.406 m at 156 / 111 / 89 l/s; they sit 4-6 % above every weir equation at 89 and 111 l/s: shown,
  not used as targets);
- the discharge coefficient of each run, Cd = Q / ((2/3) b sqrt(2 g) h^1.5) (the weir formula, Rehbock's
  form), against h/P, beside each equation's Cd in the same form (Kindsvater-Carter's head correction folded
  in: Cd_eff = Q_eq(h) / ((2/3) b sqrt(2 g) h^1.5));
- a table with every number.

Reuse: a run directory under ``--runs`` (default runs/; its sph/ and foam/ folders are searched too) holding a
finished run with the same resolved parameters (SPH: the resolved scene.json but for name, t_end and
until_steady; VOF: summary.json parameters but for endTime, writeInterval, nProcs) is used as it is, whatever
its name. z: Table 1's where the discharge is a Table 1 case (A2 at 156, B2 at 111, B1 at 89 l/s), else the
weir equations' highest head at P = 2.8 m plus 0.05 m above the crest, as ``compare weir-runs``.
"""
from __future__ import annotations

import argparse
import base64
import datetime as _dt
import html
import json
import math
import subprocess
import sys
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

# ---- the bottom layer (weirlab) and the post-processing layer (compare) ----
from compare.readers import RunError, read_run  # noqa: E402
from weirlab.reference import (FLUME_WIDTH, G, MEASURED_HEAD, WEIR_EQUATIONS, WEIR_HEIGHT,  # noqa: E402
                               band_error, start_of, weir_band)
# --------------------------------------------------------------------------------------------------------------

from weirlab.rundir import staged_dir
from .engine import FINISHED, Job, JobResult, add_cli_options, cli_options, run_jobs
from .sweep.matching import foam_matches, sph_matches  # the same reuse rule as the sweep's

REPO = Path(__file__).resolve().parent.parent
DEFAULT_Q = (0.056, 0.089, 0.111, 0.133, 0.156, 0.2)  # [m^3/s]
PAGE_FILES = ("index.html", "rating.md", "rating.json", "rating.png", "cd.png")
SOLVERS = ("sph", "vof")


class UsageError(Exception):
    """Bad option: the message names it; exit status 2."""


# ------------------------------------------------------------------------------------------ the jobs
def _g(v: float) -> str:
    return f"{v:g}"


def sph_args(Q: float, dx: float, domain: str, start: str = "table") -> list[str]:
    case, z = start_of(Q)
    where = ["--case", case] if case else ["--Q", repr(Q), "--z", f"{z:.3f}"]
    return [*where, "--dx", repr(dx), "--domain", domain, "--start", start]


def sph_name(Q: float, dx: float, domain: str, start: str = "table") -> str:
    from sph.__main__ import run_name  # noqa: PLC0415

    case, z = start_of(Q)
    return run_name(case or f"Q{_g(Q)}-z{_g(z)}", dx, domain, start)  # python -m sph weir's default name


def foam_args(Q: float, cell: float) -> list[str]:
    case, z = start_of(Q)
    return (["--case", case] if case else ["--Q", repr(Q), "--z", f"{z:.3f}"]) + ["--cell", repr(cell)]


def foam_name(Q: float, cell: float) -> str:
    case, z = start_of(Q)
    return f"{case or f'Q{Q * 1000:g}-z{_g(z)}'}-cell{_g(cell)}"  # python -m foam_cases's default name


def sph_wanted(Q: float, dx: float, domain: str, start: str = "table") -> dict:
    """The resolved scene.json that ``python -m sph weir`` writes for this point."""
    from sph import scene as _scene  # noqa: PLC0415
    from sph.__main__ import WEIR_SCENE, start_overrides  # noqa: PLC0415

    case, z = start_of(Q)
    ov = [f'weir.case="{case}"'] if case else [f"weir.Q={Q!r}", f"weir.z={z!r}"]
    ov += [f"numerics.dx={dx!r}", f'weir.domain="{domain}"', *start_overrides(start), "run.until_steady=true"]
    return _scene.resolve(_scene.load(WEIR_SCENE, ov), WEIR_SCENE)


def foam_wanted(Q: float, cell: float) -> dict:
    """The parameters ``python -m foam_cases`` writes into summary.json for this point (its defaults)."""
    from foam_cases.parameters import Parameters  # noqa: PLC0415

    _, z = start_of(Q)
    return Parameters.for_cell(cell, Q=Q, z=z).as_dict()  # the driver's defaults (geometry from meshes/weir.geo)


def _json(path: Path) -> dict:
    try:
        d = json.loads(path.read_text())
    except (OSError, ValueError):
        return {}
    return d if isinstance(d, dict) else {}


def finished(run: Path) -> bool:
    return _json(run / "summary.json").get("status") in FINISHED


def candidates(dirs: list[Path]) -> list[Path]:
    """Run directories in dirs and in their sph/ and foam/ folders."""
    out: list[Path] = []
    for d in dirs:
        for sub in (d, d / "sph", d / "foam"):
            if sub.is_dir():
                out += [p for p in sorted(sub.iterdir()) if p.is_dir() and (p / "summary.json").is_file()]
    return out


@dataclass
class Planned:
    solver: str  # "sph" | "vof"
    Q: float  # [m^3/s]
    resolution: float  # SPH dx or VOF cell [m]
    run: Path
    reused: bool  # a matching finished run was found
    job: Job | None = None


def plan(Qs: list[float], solvers: list[str], dx: float, domain: str, cell: float, runs: list[Path],
         new_runs: Path, threads: int, start: str = "table") -> list[Planned]:
    """For each discharge and solver: a matching finished run, else a job that makes one."""
    cands = candidates(runs)
    out: list[Planned] = []
    py = sys.executable
    for Q in Qs:
        for solver in solvers:
            if solver == "sph":
                wanted, match = sph_wanted(Q, dx, domain, start), sph_matches
                name, sub, res = sph_name(Q, dx, domain, start), "sph", dx
                argv = [py, "-m", "sph", "weir", *sph_args(Q, dx, domain, start), "--threads", str(threads),
                        "--quiet"]
                threads_job = threads
            else:
                wanted, match = foam_wanted(Q, cell), foam_matches
                name, sub, res = foam_name(Q, cell), "foam", cell
                argv = [py, "-m", "foam_cases", *foam_args(Q, cell), "--quiet"]
                threads_job = 1
            hit = next((c for c in cands if finished(c) and match(c, wanted)), None)
            if hit is not None:
                out.append(Planned(solver, Q, res, hit, True))
                continue
            target = new_runs / sub / name
            if target.exists() and finished(target):  # a finished run of other parameters: never replaced
                target = new_runs / sub / (name + "-rating")
                if target.exists() and finished(target):
                    raise UsageError(f"{new_runs / sub / name} and {target} hold finished runs of other "
                                     "parameters; give another --new-runs")
            job = Job(f"{solver} Q={Q * 1000:g} l/s", tuple(argv + ["-o", str(target)]), target,
                      threads=threads_job, cwd=REPO, resume=tuple(argv + ["--resume", str(target)]))
            out.append(Planned(solver, Q, res, target, False, job))
    return out


# ---------------------------------------------------------------------------------- the curve's points
def cd_of(Q: float, h: float, b: float = FLUME_WIDTH) -> float:
    """Discharge coefficient of the weir formula Q = (2/3) Cd b sqrt(2 g) h^1.5 [-] (Rehbock's form)."""
    return Q / ((2.0 / 3.0) * b * math.sqrt(2.0 * G) * h ** 1.5)


def cd_equations(h: float, P: float) -> dict[str, float]:
    """Each weir equation's Cd in the form of cd_of (Kindsvater-Carter's head correction folded in)."""
    return {e.name: cd_of(e.discharge(h, P), h) for e in WEIR_EQUATIONS}


@dataclass
class Point:
    solver: str
    Q: float  # [m^3/s]
    resolution: float  # [m]
    run: str
    status: str  # reused / done / failed / interrupted / unreadable
    P: float | None = None  # [m] the model's weir height
    head: float | None = None  # [m] settled head (the second half's mean when not settled)
    settled: bool = False
    t_settled: float | None = None  # [s]
    band: tuple[float, float] | None = None  # [m] weir equations' heads at (Q, P)
    vs_band: float | None = None  # [-] 0 inside the band
    measured: float | None = None  # [m]
    vs_measured: float | None = None  # [-]
    cd: float | None = None  # [-]
    cd_rehbock: float | None = None  # [-] Rehbock's Cd at the run's h/P
    core_s: float | None = None  # [CPU s]
    message: str = ""
    cd_equations: dict[str, float] = field(default_factory=dict)


def point_of(p: Planned, result: JobResult | None) -> Point:
    status = "reused" if p.reused else (result.status if result else "interrupted")
    pt = Point(p.solver, p.Q, p.resolution, str(p.run), status, message=result.message if result else "")
    if status in ("failed", "interrupted") and not finished(p.run):
        return pt
    try:
        run = read_run(p.run)
    except RunError as exc:
        pt.status, pt.message = "unreadable", str(exc)
        return pt
    s = run.summary
    pt.P = float(run.P) if run.P is not None else WEIR_HEIGHT
    st = run.steady
    if st.settled and st.mean is not None:
        pt.head, pt.settled, pt.t_settled = float(st.mean), True, st.t_settled
    else:
        t, y = np.asarray(run.probe_t, float), np.asarray(run.probe_head, float)
        ok = np.isfinite(t) & np.isfinite(y)
        if ok.any():
            t, y = t[ok], y[ok]
            pt.head = float(np.mean(y[t >= 0.5 * (t[0] + t[-1])]))
        pt.message = (pt.message + "; " if pt.message else "") + "NOT SETTLED: mean of the second half"
    pt.band = weir_band(p.Q, pt.P)
    pt.vs_band = band_error(pt.head, pt.band)
    pt.measured = MEASURED_HEAD.get(round(p.Q, 3))
    if pt.head and pt.head > 0:
        pt.vs_measured = (pt.head - pt.measured) / pt.measured if pt.measured else None
        pt.cd = cd_of(p.Q, pt.head)
        pt.cd_equations = cd_equations(pt.head, pt.P)
        pt.cd_rehbock = pt.cd_equations[WEIR_EQUATIONS[0].name]
    pt.core_s = s.get("cpu_time_s") or (s["wall_time_s"] * int(s.get("np") or s.get("threads") or 1)
                                        if s.get("wall_time_s") else None)
    return pt


# --------------------------------------------------------------------------------------------- the page
def _pct(v: float | None) -> str:
    return "-" if v is None else f"{100 * v:+.1f} %"


def _f(v, fmt: str = ".4f") -> str:
    return "-" if v is None or (isinstance(v, float) and not math.isfinite(v)) else format(v, fmt)


HEADER = ["Q [l/s]", "solver", "dx / cell [m]", "P [m]", "status", "head [m]", "t_settled [s]",
          "band at P [m]", "vs band", "measured [m]", "vs measured", "Cd", "Cd Rehbock at h/P", "core-s", "run"]


def rows(points: list[Point]) -> list[list[str]]:
    out = []
    for p in sorted(points, key=lambda p: (p.Q, p.solver)):
        out.append([f"{p.Q * 1000:g}", p.solver.upper(), f"{p.resolution:g}", _f(p.P, "g"),
                    p.status + ("" if p.settled or p.head is None else " (NOT SETTLED)"), _f(p.head),
                    _f(p.t_settled, ".1f"), f"{p.band[0]:.4f}-{p.band[1]:.4f}" if p.band else "-",
                    _pct(p.vs_band), _f(p.measured, ".3f"), _pct(p.vs_measured), _f(p.cd, ".4f"),
                    _f(p.cd_rehbock, ".4f"), _f(p.core_s, ".0f"), Path(p.run).name])
    return out


def equation_rows(Qs: list[float], Ps: list[float]) -> list[list[str]]:
    out = []
    for Q in Qs:
        for P in Ps:
            hs = [e.head(Q, P) for e in WEIR_EQUATIONS]
            out.append([f"{Q * 1000:g}", f"{P:g}", *[f"{h:.4f}" for h in hs],
                        _f(MEASURED_HEAD.get(round(Q, 3)), ".3f")])
    return out


def _colour(solver: str) -> str:
    return {"sph": "0.25", "vof": "tab:blue"}[solver]


def figures(points: list[Point], Ps: list[float], out: Path) -> None:
    import matplotlib  # noqa: PLC0415

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # noqa: PLC0415

    Qs = sorted({p.Q for p in points}) or list(DEFAULT_Q)
    qq = np.linspace(0.8 * min(Qs), 1.05 * max(Qs), 80)
    fig, ax = plt.subplots(figsize=(7.5, 5.0))
    styles = {WEIR_EQUATIONS[0].name: "-", WEIR_EQUATIONS[1].name: "--", WEIR_EQUATIONS[2].name: ":"}
    band_col = {2.0: "0.6", 2.8: "tab:blue"}
    for P in Ps:
        lo = np.array([weir_band(q, P)[0] for q in qq])
        hi = np.array([weir_band(q, P)[1] for q in qq])
        c = band_col.get(round(P, 3), "tab:green")
        ax.fill_between(qq * 1000, lo, hi, color=c, alpha=0.25, lw=0, label=f"weir equations' band, P = {P:g} m")
        for e in WEIR_EQUATIONS:
            ax.plot(qq * 1000, [e.head(q, P) for q in qq], styles[e.name], color=c, lw=0.8,
                    label=f"{e.name} (P = {P:g} m)")
    for solver, marker in (("sph", "o"), ("vof", "s")):
        ps = sorted((p for p in points if p.solver == solver and p.head), key=lambda p: p.Q)
        if ps:
            ax.plot([p.Q * 1000 for p in ps], [p.head for p in ps], marker + "-", color=_colour(solver), ms=6,
                    mfc="none" if solver == "sph" else _colour(solver),
                    label=f"{solver.upper()} (P = {', '.join(sorted({f'{p.P:g}' for p in ps}))} m)")
            for p in ps:
                if not p.settled:
                    ax.annotate("not settled", (p.Q * 1000, p.head), fontsize=7, xytext=(4, -10),
                                textcoords="offset points")
    mq = sorted(MEASURED_HEAD)
    ax.plot([q * 1000 for q in mq], [MEASURED_HEAD[q] for q in mq], "kx", ms=9, mew=2,
            label="measured (Lodomez et al.; P = 2.8 m)")
    ax.set_xlabel("Q [l/s] (flume width 0.2 m)")
    ax.set_ylabel("head h 1.5 m upstream [m]")
    ax.set_title("Rating curve: head against discharge")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    fig.savefig(out / "rating.png", dpi=110)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(7.5, 5.0))
    hh = np.linspace(0.2, 0.75, 60)
    for P in Ps:
        c = band_col.get(round(P, 3), "tab:green")
        for e in WEIR_EQUATIONS:
            ax.plot(hh / P, [cd_of(e.discharge(h, P), h) for h in hh], styles[e.name], color=c, lw=1,
                    label=f"{e.name} (P = {P:g} m)")
    for solver, marker in (("sph", "o"), ("vof", "s")):
        ps = [p for p in points if p.solver == solver and p.cd]
        if ps:
            ax.plot([p.head / p.P for p in ps], [p.cd for p in ps], marker, color=_colour(solver), ms=7,
                    mfc="none" if solver == "sph" else _colour(solver), label=f"{solver.upper()} runs")
    ax.plot([h / WEIR_HEIGHT for h in MEASURED_HEAD.values()], [cd_of(q, h) for q, h in MEASURED_HEAD.items()],
            "kx", ms=9, mew=2, label="measured (P = 2.8 m)")
    ax.set_xlabel("h / P [-]")
    ax.set_ylabel("Cd = Q / ((2/3) b sqrt(2g) h^1.5) [-]")
    ax.set_title("Discharge coefficient against h/P")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out / "cd.png", dpi=110)
    plt.close(fig)


INTRO = ("Head h (free-surface elevation above the crest, 1.5 m upstream) against discharge Q for the SPH and "
         "the VOF model, each run's settled head (the steady rule of weirlab.settle). Yardstick: the band of the "
         "weir equations (Rehbock 1929, Kindsvater-Carter, SIA; weirlab/reference.py) at the model's OWN weir "
         "height P (the trimmed SPH domain's is 2.0 m, the full domain's and the VOF's 2.8 m; the band moves by "
         "less than 1 % between them). The measured heads (0.565 / 0.474 / 0.406 m at 156 / 111 / 89 l/s) sit "
         "4-6 % above every weir equation at 89 and 111 l/s: they are shown, not used as targets. "
         "Cd = Q / ((2/3) b sqrt(2 g) h^1.5), b = 0.2 m, is each run's discharge coefficient from its own head; "
         "the equations' Cd are in the same form (Rehbock: 0.611 + 0.08 h/P; Kindsvater-Carter's +1 mm head "
         "correction folded in). core-s: the solver's CPU seconds (the SPH core's; interFoam's ExecutionTime times "
         "its MPI ranks; for a VOF run that does not record it, the driver's wall seconds times the ranks).")


PAIR_HEADER = ["Q [l/s]", "SPH h [m] (P)", "VOF h [m] (P)", "SPH vs VOF", "SPH vs its band", "VOF vs its band",
               "Cd SPH", "Cd VOF"]


def pair_rows(points: list[Point]) -> list[list[str]]:
    """Per discharge with a head from both solvers: the two heads, their relative difference (SPH - VOF) / VOF
    and each one's distance to the weir-equation band at its own P (the two P differ: so do the bands)."""
    out = []
    for Q in sorted({p.Q for p in points}):
        s = next((p for p in points if p.Q == Q and p.solver == "sph" and p.head), None)
        v = next((p for p in points if p.Q == Q and p.solver == "vof" and p.head), None)
        if s is None or v is None:
            continue
        out.append([f"{Q * 1000:g}", f"{s.head:.4f} ({s.P:g})", f"{v.head:.4f} ({v.P:g})",
                    _pct((s.head - v.head) / v.head), _pct(s.vs_band), _pct(v.vs_band), _f(s.cd), _f(v.cd)])
    return out


AGREE = 0.01  # [-] the page's yardstick: a head within 1 % of its band, the two solvers within 1 % of each other


def summary_lines(points: list[Point]) -> list[str]:
    """The curve in three sentences: for each solver the largest distance of a head from its band (and whether
    every discharge has a head within AGREE of it), and the largest SPH-VOF difference."""
    Qs = sorted({p.Q for p in points})
    out = []
    for solver in ("sph", "vof"):
        mine = [p for p in points if p.solver == solver]
        if not mine:
            continue
        got = [p for p in mine if p.head and p.vs_band is not None]
        if not got:
            out.append(f"{solver.upper()}: no settled head.")
            continue
        worst = max(got, key=lambda p: abs(p.vs_band))
        every = len(got) == len(Qs) and all(abs(p.vs_band) <= AGREE for p in got)
        missing = "" if len(got) == len(Qs) else f" ({len(Qs) - len(got)} without a settled head)"
        out.append(f"{solver.upper()}: settled heads at {len(got)} of {len(Qs)} discharges; the largest distance from "
                   f"the band at its P is {_pct(worst.vs_band)} at {worst.Q * 1000:g} l/s: every discharge within "
                   f"{100 * AGREE:g} % of its band: {'yes' if every else 'no'}{missing}.")
    pr = []
    for Q in Qs:
        s = next((p for p in points if p.Q == Q and p.solver == "sph" and p.head), None)
        v = next((p for p in points if p.Q == Q and p.solver == "vof" and p.head), None)
        if s and v:
            pr.append((Q, (s.head - v.head) / v.head))
    if pr:
        Q, d = max(pr, key=lambda t: abs(t[1]))
        every = len(pr) == len(Qs) and all(abs(x) <= AGREE for _, x in pr)
        missing = "" if len(pr) == len(Qs) else f" ({len(Qs) - len(pr)} without a head from both)"
        out.append(f"SPH against VOF at {len(pr)} of {len(Qs)} discharges: the largest difference is {_pct(d)} at "
                   f"{Q * 1000:g} l/s: every discharge within {100 * AGREE:g} %: {'yes' if every else 'no'}{missing}.")
    return out


def render_md(points: list[Point], Ps: list[float], meta: dict) -> str:
    lines = ["# Rating curve", "", INTRO, "", f"Runs: SPH dx = {meta['dx']:g} m ({meta['domain']} domain, {meta.get('start', 'table')} start), VOF "
             f"cell = {meta['cell']:g} m; commit {meta['commit']}; written {meta['date']} by "
             "`python -m studies.rating` (`make rating`).", "", "![rating curve](rating.png)", "",
             "![discharge coefficient](cd.png)", "", "## Summary", "", *[f"- {x}" for x in summary_lines(points)],
             "", "## Every run", "",
             "| " + " | ".join(HEADER) + " |", "|" + "---|" * len(HEADER)]
    lines += ["| " + " | ".join(r) + " |" for r in rows(points)]
    pr = pair_rows(points)
    if pr:
        lines += ["", "## SPH against VOF", "", "| " + " | ".join(PAIR_HEADER) + " |", "|" + "---|" * len(PAIR_HEADER)]
        lines += ["| " + " | ".join(r) + " |" for r in pr]
    eh = ["Q [l/s]", "P [m]", *[e.name + " [m]" for e in WEIR_EQUATIONS], "measured [m]"]
    lines += ["", "## The weir equations' heads", "", "| " + " | ".join(eh) + " |", "|" + "---|" * len(eh)]
    lines += ["| " + " | ".join(r) + " |" for r in equation_rows(sorted({p.Q for p in points}), Ps)]
    notes = [f"- {p.solver.upper()} {p.Q * 1000:g} l/s: {p.message}" for p in points
             if p.message and p.status != "done" and p.status != "reused"]
    if notes:
        lines += ["", "## Notes", "", *notes]
    return "\n".join(lines) + "\n"


def _table_html(header: list[str], body: list[list[str]]) -> str:
    h = "".join(f"<th>{html.escape(c)}</th>" for c in header)
    b = "".join("<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in r) + "</tr>" for r in body)
    return f"<table><thead><tr>{h}</tr></thead><tbody>{b}</tbody></table>"


def render_html(points: list[Point], Ps: list[float], meta: dict, out: Path) -> str:
    img = {n: base64.b64encode((out / n).read_bytes()).decode() for n in ("rating.png", "cd.png")}
    eh = ["Q [l/s]", "P [m]", *[e.name + " [m]" for e in WEIR_EQUATIONS], "measured [m]"]
    pairs = pair_rows(points)
    notes = "".join(f"<li>{html.escape(p.solver.upper())} {p.Q * 1000:g} l/s: {html.escape(p.message)}</li>"
                    for p in points if p.message and p.status not in ("done", "reused"))
    return f"""<!DOCTYPE html><html><head><meta charset="utf-8"><title>weirlab: rating curve</title>
<style>body{{font-family:sans-serif;max-width:1100px;margin:auto}} table{{border-collapse:collapse;font-size:12px}}
td,th{{border:1px solid #bbb;padding:2px 5px;text-align:right}} img{{max-width:100%}}</style></head><body>
<h1>Rating curve</h1><p>{html.escape(INTRO)}</p>
<p>Runs: SPH dx = {meta['dx']:g} m ({html.escape(meta['domain'])} domain, {html.escape(meta.get('start', 'table'))} start), VOF cell = {meta['cell']:g} m;
commit {html.escape(meta['commit'])}; written {html.escape(meta['date'])} by <code>python -m studies.rating</code>
(<code>make rating</code>). <a href="../default/index.html">The report</a>.</p>
<img src="data:image/png;base64,{img['rating.png']}" alt="rating curve">
<img src="data:image/png;base64,{img['cd.png']}" alt="discharge coefficient">
<h2>Summary</h2><ul>{"".join(f"<li>{html.escape(x)}</li>" for x in summary_lines(points))}</ul>
<h2>Every run</h2>{_table_html(HEADER, rows(points))}
{f'<h2>SPH against VOF</h2>{_table_html(PAIR_HEADER, pairs)}' if pairs else ''}
<h2>The weir equations' heads</h2>{_table_html(eh, equation_rows(sorted({p.Q for p in points}), Ps))}
{f'<h2>Notes</h2><ul>{notes}</ul>' if notes else ''}
</body></html>
"""


def _commit() -> str:
    try:
        return subprocess.run(["git", "rev-parse", "--short=10", "HEAD"], cwd=REPO, capture_output=True,
                              text=True, timeout=10).stdout.strip() or "?"
    except (OSError, subprocess.SubprocessError):
        return "?"


def is_rating_page(path: Path) -> bool:
    """An earlier rating page: a directory holding only the files this tool writes."""
    try:
        names = list(path.iterdir())
    except OSError:
        return False
    return all(p.is_file() and not p.is_symlink() and p.name in PAGE_FILES for p in names)


def write_page(points: list[Point], out: Path, meta: dict) -> Path:
    """Write the page into out (a fresh directory, or an earlier rating page, replaced as a whole)."""
    if out.exists() and not (out.is_dir() and is_rating_page(out)):
        raise UsageError(f"-o {out}: exists and is not an earlier rating page (it holds other files than "
                         f"{', '.join(PAGE_FILES)}); not replacing it")
    Ps = sorted({round(p.P, 6) for p in points if p.P is not None}) or [2.0, WEIR_HEIGHT]
    out.parent.mkdir(parents=True, exist_ok=True)
    with staged_dir(out) as tmp:
        figures(points, Ps, tmp)
        (tmp / "rating.md").write_text(render_md(points, Ps, meta))
        (tmp / "index.html").write_text(render_html(points, Ps, meta, tmp))
        (tmp / "rating.json").write_text(json.dumps({**meta, "points": [asdict(p) for p in points],
                                                     "equations": {f"{Q:g}": {f"{P:g}": {e.name: e.head(Q, P) for e in WEIR_EQUATIONS}
                                                                              for P in Ps} for Q in sorted({p.Q for p in points})}},
                                                    indent=1) + "\n")
    return out


# ----------------------------------------------------------------------------------------------- the CLI
def _parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog="python -m studies.rating",
        description="The rating curve: run or reuse one SPH and one VOF run per discharge (independent jobs "
                    "through Dask: studies/engine.py) and write reports/rating/ (index.html, rating.md, PNGs, "
                    "rating.json): head against discharge beside the weir equations at each model's P, the "
                    "measured heads, and Cd(h/P).")
    ap.add_argument("--Q", nargs="+", type=float, default=list(DEFAULT_Q), metavar="m3/s",
                    help="discharges [m^3/s] (default: %(default)s)")
    ap.add_argument("--dx", type=float, default=0.04, metavar="m", help="SPH particle spacing [m] (default 0.04)")
    ap.add_argument("--domain", choices=("trim", "full"), default="trim", help="SPH domain (default trim: P = 2.0 m)")
    ap.add_argument("--start", choices=("table", "weir_equations"), default="table",
                    help="SPH start: table (the reservoir at rest at z, default) or weir_equations (warm: the "
                         "level and the nappe of the weir equations; python -m sph weir --start)")
    ap.add_argument("--cell", type=float, default=0.04, metavar="m", help="VOF cell size [m] (default 0.04)")
    ap.add_argument("--solvers", nargs="+", choices=SOLVERS, default=list(SOLVERS), help="default: both")
    ap.add_argument("--runs", action="append", type=Path, metavar="DIR",
                    help="where to look for runs to reuse, matched by their resolved parameters (repeatable; "
                         "default: runs/)")
    ap.add_argument("--new-runs", type=Path, default=REPO / "runs", metavar="DIR",
                    help="where new runs go: DIR/sph/NAME, DIR/foam/NAME (default: runs/)")
    ap.add_argument("--threads", type=int, default=1, help="OpenMP threads of each SPH run (default 1)")
    add_cli_options(ap)
    ap.add_argument("-o", "--out", type=Path, default=REPO / "reports" / "rating", metavar="DIR",
                    help="the page (default: reports/rating; an earlier rating page is replaced as a whole)")
    ap.add_argument("--check", action="store_true", help="print which runs would be reused and which run, then stop")
    return ap


def _validate(a: argparse.Namespace) -> None:
    for key, vals in (("--Q", a.Q), ("--dx", [a.dx]), ("--cell", [a.cell])):
        for v in vals:
            if not (math.isfinite(v) and v > 0):
                raise UsageError(f"{key}: must be a finite number > 0 (got {v})")
    if len(set(round(q, 9) for q in a.Q)) != len(a.Q):
        raise UsageError(f"--Q: a discharge is given twice (got {' '.join(map(str, a.Q))})")
    if a.threads < 1:
        raise UsageError(f"--threads: must be >= 1 (got {a.threads})")


def main(argv: list[str] | None = None) -> int:
    a = _parser().parse_args(argv)
    try:
        _validate(a)
        engine = cli_options(a)
        plans = plan(sorted(a.Q), a.solvers, a.dx, a.domain, a.cell, a.runs or [REPO / "runs"], a.new_runs,
                     a.threads, a.start)
    except (UsageError, ValueError) as exc:
        print(f"studies.rating: {exc}", file=sys.stderr)
        return 2
    except Exception as exc:  # the solvers' front ends refuse a value (a bad scene override, a bad parameter)
        print(f"studies.rating: {type(exc).__name__}: {exc}", file=sys.stderr)
        return 2
    for p in plans:
        print(f"studies.rating: {p.solver.upper()} {p.Q * 1000:g} l/s: "
              + (f"reuse {p.run}" if p.reused else f"run -> {p.run}"), flush=True)
    if a.check:
        return 0
    jobs = [p.job for p in plans if p.job is not None]

    def said(r: JobResult) -> None:
        print(f"studies.rating: {r.job.name}: {r.status}" + (f" ({r.message})" if r.message else ""), flush=True)

    results = run_jobs(jobs, on_result=said, **engine)
    by_dir = {str(r.job.run_dir): r for r in results}
    points = [point_of(p, by_dir.get(str(p.run))) for p in plans]
    meta = {"dx": a.dx, "domain": a.domain, "start": a.start, "cell": a.cell, "commit": _commit(),
            "date": _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%d"), "jobs": a.jobs, "cluster": a.cluster}
    try:
        out = write_page(points, a.out, meta)
    except UsageError as exc:
        print(f"studies.rating: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:
        print(f"studies.rating: {exc.filename or a.out}: cannot write ({exc.strerror or exc})", file=sys.stderr)
        return 1
    for p in points:
        print(f"studies.rating: {p.solver.upper()} {p.Q * 1000:g} l/s: h = {_f(p.head)} m, band at P = "
              f"{_f(p.P, 'g')} m {p.band[0]:.4f}-{p.band[1]:.4f} ({_pct(p.vs_band)}), Cd = {_f(p.cd)}"
              if p.band else f"studies.rating: {p.solver.upper()} {p.Q * 1000:g} l/s: {p.status} ({p.message})")
    print(f"studies.rating: wrote {out}/index.html, rating.md, rating.json, rating.png, cd.png")
    if any(r.status == "interrupted" for r in results):
        return 130
    return 1 if any(p.status in ("failed", "unreadable") for p in points) else 0


if __name__ == "__main__":
    sys.exit(main())
