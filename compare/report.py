"""The report: figures (matplotlib, Agg), a self-contained HTML page (images embedded as base64), a Markdown
twin with PNG files beside it, and scores.json. Written into a temporary directory renamed at the end."""
from __future__ import annotations

import base64
import datetime as _dt
import html
import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure as _MplFigure  # the Agg canvas, without pyplot's global state

from .analysis import Analysis
from weirlab.rundir import staged_dir
from weirlab.reference import (FLUME_WIDTH, G, GAUGE_X, LOWER_RANGE, MEASURED_HEAD, UPPER_RANGE, WEIR_EQUATIONS,
                               WEIR_HEIGHT, lower_nappe, measured_head, upper_nappe)
from .scores import RunScores, profile_distance, score_run
from .surfaces import foam_slice

_DPI = 110
_COLORS = {"sph": "0.35", "openfoam": "tab:blue"}
_PALETTE = {"sph": ("0.35", "tab:brown", "tab:olive", "k"), "openfoam": ("tab:blue", "tab:green", "tab:cyan",
                                                                        "tab:purple")}


@dataclass
class Figure:
    name: str  # file name (png)
    caption: str


@dataclass
class Report:
    """What was written: the directory, the scores, the figures."""

    out: Path
    scores: list[RunScores]
    pairs: list[dict]
    figures: list[Figure] = field(default_factory=list)


def _subplots(nrows: int, ncols: int, figsize: tuple[float, float], layout: str | None = None):
    fig = _MplFigure(figsize=figsize, layout=layout)
    return fig, fig.subplots(nrows, ncols, squeeze=False)


def _groups(analyses: list[Analysis]) -> list[tuple[float | None, list[Analysis]]]:
    out: dict = {}
    for a in analyses:
        out.setdefault(round(a.run.Q, 4) if a.run.Q else None, []).append(a)
    return sorted(out.items(), key=lambda kv: (kv[0] is None, kv[0] or 0.0))


def _win(a: Analysis) -> str:
    return f"{a.window[0]:.4g}-{a.window[1]:.4g} s"


def _fig_profiles(analyses: list[Analysis], norm: str, path: Path) -> str | None:
    groups = _groups(analyses)
    if norm == "measured":
        groups = [(q, g) for q, g in groups if measured_head(q) is not None]
        if not groups:
            return None
    fig, axes = _subplots(1, len(groups), (6.2 * len(groups), 5.0))
    for ax, (q, group) in zip(axes[0], groups):
        xu = np.linspace(*UPPER_RANGE, 200)
        xl = np.linspace(*LOWER_RANGE, 200)
        ax.plot(xu, upper_nappe(xu), "r-", lw=1.6, label="Eq. 1 (upper), Eq. 2 (lower)")
        ax.plot(xl, lower_nappe(xl), "r-", lw=1.6)
        seen = {"sph": 0, "openfoam": 0}
        for a in group:
            h = a.head if norm == "own" else measured_head(q)
            pal = _PALETTE[a.run.solver]
            c = pal[seen[a.run.solver] % len(pal)]
            seen[a.run.solver] += 1
            xh = a.profiles.x / h
            for which in ("upper", "lower"):
                m, lo, hi = a.profiles.stat(which)
                ax.fill_between(xh, lo / h, hi / h, color=c, alpha=0.25, lw=0,
                                label=f"{a.run.label}: envelope, {_win(a)}" if which == "upper" else None)
                ax.plot(xh, m / h, color=c, lw=1.0, ls="--" if a.run.solver == "openfoam" else "-",
                        label=f"{a.run.label}: time mean ({len(a.frames)} frames)" if which == "upper" else None)
        ax.axhline(0, color="k", lw=0.5)
        ax.plot([0, 0], [-1.4, 0], color="k", lw=2.5)  # the plate
        ax.set_xlim(-1.2, 2.2)
        ax.set_ylim(-1.4, 1.15)
        ax.set_aspect("equal")
        ax.set_xlabel("x/h")
        ax.set_ylabel("y/h")
        qs = f"Q = {q * 1000:g} l/s" if q else "Q unknown"
        hs = ", ".join(f"{a.run.name}: h = {a.head:.3f} m" for a in group) if norm == "own" else \
            f"measured h = {measured_head(q):.3f} m"
        by = "each run's own head" if norm == "own" else "the measured head"
        ax.set_title(f"{qs}; normalised by {by}\n{hs}", fontsize=9)
        ax.legend(fontsize=7, loc="lower left")
        ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=_DPI)
    return path.name


def _fig_heads(analyses: list[Analysis], path: Path) -> str:
    fig, axes = _subplots(len(analyses), 1, (12, 2.6 * len(analyses)))
    for ax, a in zip(axes[:, 0], analyses):
        r = a.run
        ax.plot(r.probe_t, r.probe_head, color=_COLORS[r.solver], lw=0.8, label=f"gauge record (x = {GAUGE_X:g} m)")
        ax.plot(a.profiles.t, a.profiles.head, "k.", ms=3, label="surface at the gauge (frames used)")
        ax.axvspan(*a.window, color="gold", alpha=0.3, label=f"window {_win(a)} ({a.window_source})")
        hm = measured_head(r.Q)
        if hm:
            ax.axhline(hm, color="r", lw=1, label=f"measured {hm:.3f} m")
        if r.Q:
            he = WEIR_EQUATIONS[0].head(r.Q)
            ax.axhline(he, color="m", lw=1, ls=":", label=f"{WEIR_EQUATIONS[0].name} {he:.3f} m")
        ax.axhline(a.head, color="k", lw=0.8, ls="--", label=f"run mean {a.head:.4f} m")
        ax.set_ylabel("head above crest [m]")
        ax.set_title(f"{r.label}, Q = {r.Q * 1000 if r.Q else float('nan'):g} l/s", fontsize=9)
        ok = np.isfinite(r.probe_head)
        if ok.any():
            top = max(np.nanmax(r.probe_head[ok]), hm or 0)
            ax.set_ylim(max(0.0, min(np.nanmin(r.probe_head[ok]), a.head) - 0.05), top + 0.05)
        ax.legend(fontsize=7, loc="center left", bbox_to_anchor=(1.01, 0.5))
        ax.grid(alpha=0.3)
    axes[-1, 0].set_xlabel("t [s]")
    fig.tight_layout()
    fig.savefig(path, dpi=_DPI)
    return path.name


def _fig_sph_particles(a: Analysis, path: Path) -> str:
    """Like the paper's Fig. 6: every bin (dx square) a fluid particle visited in the window, against Eqs. 1-2."""
    h = a.head
    x0, x1, y0, y1 = a.occupancy_extent
    fig, axes = _subplots(1, 1, (7.5, 6))
    ax = axes[0, 0]
    occ = np.ma.masked_equal(a.occupancy, 0)
    im = ax.imshow(occ / len(a.frames), origin="lower", extent=(x0 / h, x1 / h, y0 / h, y1 / h),
                   cmap="Greys", vmin=0, vmax=1, interpolation="nearest")
    xu = np.linspace(*UPPER_RANGE, 200)
    xl = np.linspace(*LOWER_RANGE, 200)
    ax.plot(xu, upper_nappe(xu), "r-", lw=1.4, label="Eq. 1 (upper), Eq. 2 (lower)")
    ax.plot(xl, lower_nappe(xl), "r-", lw=1.4)
    ax.set_xlim(-1.2, 2.2)
    ax.set_ylim(-1.4, 1.15)
    ax.set_xlabel("x/h")
    ax.set_ylabel("y/h")
    ax.legend(fontsize=8, loc="lower left")
    fig.colorbar(im, ax=ax, shrink=0.7, label="fraction of the frames with a fluid particle [-]")
    ax.set_title(f"{a.run.label}: fluid particles of {len(a.frames)} frames, window {_win(a)}\n"
                 f"normalised by the run's own head h = {h:.3f} m (cf. the paper's Fig. 6)", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=_DPI)
    return path.name


def _fig_sph_pressure(a: Analysis, path: Path, n_panels: int = 4) -> str:
    r = a.run
    idx = np.unique(np.linspace(0, len(r.frame_times) - 1, n_panels).round().astype(int))
    last = int(a.frames[-1])
    if last not in idx:
        idx[-1] = last
    ncol = 2 if len(idx) > 1 else 1
    nrow = (len(idx) + ncol - 1) // ncol
    fig, axes = _subplots(nrow, ncol, (7.5 * ncol, 3.6 * nrow + 0.6), layout="constrained")
    for ax in axes.ravel()[len(idx):]:
        ax.set_visible(False)
    sc = None
    pmax = 0.0
    data = []
    for i in idx:
        p = r.sph_particles(int(i))
        data.append((int(i), p))
        k = np.asarray(p.point_data["kind"])
        if "pressure" in p.point_data and (k == 0).any():
            pmax = max(pmax, float(np.nanpercentile(np.asarray(p.point_data["pressure"])[k == 0], 99.5)))
    for ax, (i, p) in zip(axes.ravel(), data):
        pts = np.asarray(p.points)
        k = np.asarray(p.point_data["kind"])
        ax.scatter(pts[k != 0, 0], pts[k != 0, 1], s=0.5, c="k", marker="s", rasterized=True)
        if "pressure" in p.point_data:
            sc = ax.scatter(pts[k == 0, 0], pts[k == 0, 1], s=0.6, c=np.asarray(p.point_data["pressure"])[k == 0] / 1e5,
                            cmap="jet", vmin=0.0, vmax=max(pmax, 1.0) / 1e5, rasterized=True)
        if i == last:
            s = a.last_surface
            for seg in s.segments:
                ax.plot(seg[:, 0], seg[:, 1], "m-", lw=0.8)
        ax.set_aspect("equal")
        ax.set_title(f"{r.label}: t = {r.frame_times[i]:g} s"
                     + (f"\n(last frame of the window {_win(a)}; magenta: the 0.5 iso-line)" if i == last else ""),
                     fontsize=9)
        ax.set_ylabel("y [m]")
        ax.set_xlabel("x [m]")
    if sc is not None:
        fig.colorbar(sc, ax=axes.ravel().tolist(), shrink=0.8, label="fluid particle pressure p [bar]")
    fig.savefig(path, dpi=_DPI)
    return path.name


def _fig_vof_fields(a: Analysis, path: Path) -> str:
    r = a.run
    i = int(a.frames[-1])
    sl = foam_slice(r.foam_mesh(i)).triangulate()
    pts = np.asarray(sl.points)
    faces = np.asarray(sl.faces).reshape(-1, 4)[:, 1:]
    names = ["alpha.water"] + [n for n in ("p", "p_rgh") if n in sl.cell_data][:1]  # p if written, else p_rgh
    fig, axes = _subplots(len(names), 1, (10, 3.4 * len(names)))
    for ax, n in zip(axes[:, 0], names):
        v = np.asarray(sl.cell_data[n], dtype=float)
        scale, unit, cmap = (1.0, "-", "Blues") if n == "alpha.water" else (1e-5, "bar", "jet")
        tp = ax.tripcolor(pts[:, 0], pts[:, 1], faces, facecolors=v * scale, cmap=cmap, rasterized=True)
        for seg in a.last_surface.segments:
            ax.plot(seg[:, 0], seg[:, 1], "r-", lw=0.7)
        fig.colorbar(tp, ax=ax, label=f"{n} [{unit}]")
        ax.set_aspect("equal")
        ax.set_title(f"{r.label}: {n} on the mid-plane, t = {r.frame_times[i]:g} s (last frame of the window "
                     f"{_win(a)}); red: alpha.water = 0.5", fontsize=9)
        ax.set_ylabel("y [m]")
    axes[-1, 0].set_xlabel("x [m]")
    fig.tight_layout()
    fig.savefig(path, dpi=_DPI)
    return path.name


def _f(v, fmt: str = ".4f") -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "-"
    try:
        return format(v, fmt)
    except (TypeError, ValueError):  # a malformed summary.json value: shown as it is
        return repr(v)[:40]


def _tables(scores: list[RunScores], pairs: list[dict]) -> list[tuple[str, list[str], list[list[str]]]]:
    """(title, header, rows) of each table."""
    heads_hdr = ["run", "solver", "resolution [m]", "Q [l/s]", "window [s] (source)", "frames",
                 "h gauge [m] (std)", "h surface [m]", "reference: h [m], rel. error of the run"]
    heads = []
    for s in scores:
        refs = "; ".join(f"{r['name']}: {r['head']:.4f} ({100 * r['rel_error']:+.2f} %)" for r in s.head_refs)
        heads.append([s.run, s.solver, f"{s.resolution:g}", _f(s.Q * 1000 if s.Q else None, "g"),
                      f"{s.window[0]:.4g}-{s.window[1]:.4g} ({s.window_source})", str(s.n_frames),
                      f"{_f(s.head)} ({_f(s.head_std)})", _f(s.head_surface), refs])
    nap_hdr = ["run", "upper vs Eq. 1: RMS / max / bias [y/h]", "lower vs Eq. 2: RMS / max / bias [y/h]",
               "coverage upper / lower", "by measured h: upper / lower RMS", "lower apex (x/h, y/h)",
               "Eq. 2 apex", "WES apex (recollected)"]
    naps = []
    for s in scores:
        def ns(n):
            return "-" if n is None else f"{_f(n.rms)} / {_f(n.max)} / {_f(n.bias, '+.4f')}"
        naps.append([s.run, ns(s.upper), ns(s.lower),
                     f"{_f(s.upper.coverage if s.upper else None, '.0%')} / {_f(s.lower.coverage if s.lower else None, '.0%')}",
                     f"{_f(s.upper_measured.rms if s.upper_measured else None)} / "
                     f"{_f(s.lower_measured.rms if s.lower_measured else None)}",
                     "-" if s.apex is None else f"({s.apex[0]:.3f}, {s.apex[1]:.3f})",
                     f"({s.apex_eq2[0]:.3f}, {s.apex_eq2[1]:.3f})", f"({s.apex_wes[0]:.2f}, {s.apex_wes[1]:.2f})"])
    out = [("Heads (h: the run's own gauge record averaged over the window)", heads_hdr, heads),
           ("Nappes (time-mean profiles, x and y divided by each run's own head; RMS, max |d| and mean d of "
            "d = y/h - Eq(x/h) over the equation's validity range)", nap_hdr, naps)]
    if pairs:
        out.append(("SPH vs VOF at the same discharge: vertical distance of the time-mean profiles [y/h] "
                    "(each normalised by its own head)",
                    ["SPH run", "VOF run", "upper RMS / max", "lower RMS / max", "upper / lower RMS [m]"],
                    [[p["a"], p["b"], f"{_f(p['upper']['rms'])} / {_f(p['upper']['max'])}",
                      f"{_f(p['lower']['rms'])} / {_f(p['lower']['max'])}",
                      f"{_f(p['upper']['rms_m'])} / {_f(p['lower']['rms_m'])}"] for p in pairs]))
    qs = sorted({0.056, *MEASURED_HEAD, *[s.Q for s in scores if s.Q]})
    out.append((f"Weir equations: head [m] for Q = Cd (2/3) sqrt(2g) b h^1.5, P = {WEIR_HEIGHT:g} m, "
                f"b = {FLUME_WIDTH:g} m, g = {G:g} m/s^2 (solved numerically)",
                ["equation"] + [f"{q * 1000:g} l/s" for q in qs],
                [[e.name] + [f"{e.head(q):.4f}" for q in qs] for e in WEIR_EQUATIONS]
                + [["measured (paper)"] + [_f(measured_head(q)) for q in qs]]))
    return out


def _health(analyses: list[Analysis]) -> tuple[str, list[str], list[list[str]]]:
    """Run health from each summary.json: status, the SPH core's health checks (sph/SCENE.md) and particle
    books, the VOF mass balance; warnings and failures as the solver wrote them."""
    rows = []
    for a in analyses:
        s = a.run.summary
        if a.run.solver == "sph":
            h = s.get("health") or {}
            pc = s.get("particles") or {}
            energy = ("closed: max gain " + _f(100 * h["energy_gain_max"], ".3f") + " % of E_ref"
                      if h.get("energy_check") else "off (open scene)")
            checks = (f"max rho_err {_f(100 * h['rho_err_max'], '.2f') if 'rho_err_max' in h else '-'} %, "
                      f"max Mach {_f(h.get('mach_max'), '.3f')}, energy {energy}; lost {pc.get('lost', '-')}, "
                      f"through a wall {pc.get('crossed_wall', '-')}")
            notes = list(h.get("warnings") or [])
            if not h:
                checks = f"no health record (a core before the health checks); lost {pc.get('lost', '-')}"
        else:
            mb = s.get("mass_balance") or {}
            checks = (f"mass balance (in - out - storage) / in {_f(100 * mb['error_with_storage'], '+.4f')} %"
                      if mb.get("error_with_storage") is not None else "mass balance: -")
            h = s.get("health") or {}
            if "U_max" in h:
                checks += f"; max |U| {_f(h['U_max'], '.3g')} m/s"
            if "alpha_min" in h:
                checks += f"; alpha.water in [{_f(h['alpha_min'], '.2g')}, {_f(h['alpha_max'], '.6g')}]"
            notes = []
        notes += list(getattr(a.run, "warnings", []))
        f = s.get("failure")
        if f:
            notes.append(f"FAILED ({f.get('kind', '?')}) at t = {_f(f.get('time'), '.4g')} s: "
                         f"{f.get('what') or ''} {f.get('hint') or ''}".strip())
        rows.append([a.run.name, a.run.solver, str(s.get("status", "-")), checks, "; ".join(notes) or "-"])
    return ("Run health (summary.json: the SPH core's health checks, sph/SCENE.md; the VOF mass balance)",
            ["run", "solver", "status", "checks", "warnings / failure"], rows)


def _sweep_page(out: Path) -> tuple[str, str]:
    """(markdown, html) of the link to the speed-accuracy page (`make sweep` writes reports/sweep beside
    this report), or how to make it."""
    page = out.parent / "sweep" / "index.html"
    if page.is_file():
        when = _dt.datetime.fromtimestamp(page.stat().st_mtime, _dt.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
        text = ("The speed-accuracy sweep (error against core-seconds for both solvers and scenes, the cheapest "
                f"run per accuracy level, the paper's cost): ../sweep/index.html, written {when} by `make sweep`.")
        return (text.replace("../sweep/index.html", "[../sweep/index.html](../sweep/index.html)"),
                html.escape(text).replace("../sweep/index.html", '<a href="../sweep/index.html">../sweep/index.html</a>'))
    text = "No speed-accuracy sweep beside this report yet: `make sweep` writes it to ../sweep/."
    return text, html.escape(text)


def _rating_page(out: Path) -> tuple[str, str]:
    """(markdown, html) of the link to the rating curve (`make rating` writes reports/rating beside this
    report), or how to make it."""
    page = out.parent / "rating" / "index.html"
    if page.is_file():
        when = _dt.datetime.fromtimestamp(page.stat().st_mtime, _dt.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
        text = ("The rating curve (head against discharge of both solvers, 56-200 l/s, beside the weir equations "
                f"and the measured heads; Cd against h/P): ../rating/index.html, written {when} by `make rating`.")
        return (text.replace("../rating/index.html", "[../rating/index.html](../rating/index.html)"),
                html.escape(text).replace("../rating/index.html",
                                          '<a href="../rating/index.html">../rating/index.html</a>'))
    text = "No rating curve beside this report yet: `make rating` writes it to ../rating/."
    return text, html.escape(text)


def _animation(analyses: list[Analysis], tmp: Path) -> tuple[str, str] | None:
    """animation.gif and paraview_view.py of the first SPH / VOF pair (the same discharge if there is one) into
    tmp; (markdown, html) of the section, or None without a pair."""
    from .animate import animate  # noqa: PLC0415
    from .paraview_view import write_view  # noqa: PLC0415

    sph = [a for a in analyses if a.run.solver == "sph"]
    vof = [a for a in analyses if a.run.solver == "openfoam"]
    pair = next(((s, v) for s in sph for v in vof if s.run.Q and v.run.Q and abs(s.run.Q - v.run.Q) < 1e-9),
                (sph[0], vof[0]) if sph and vof else None)
    if pair is None:
        return None
    s, v = pair
    gif = animate(s.run.path, v.run.path, tmp / "animation.gif")
    write_view(s.run.path, v.run.path, tmp / "paraview_view.py")
    cap = (f"{s.run.label} (particles by pressure) beside {v.run.label} (alpha.water >= 0.5) over the runs, "
           "Eqs. 1-2 in red at each run's own head.")
    pv = ("paraview_view.py opens both runs in ParaView with the same view: `paraview --script=paraview_view.py`, "
          "or `pvpython --force-offscreen-rendering paraview_view.py --screenshot view.png`.")
    b64 = base64.b64encode(gif.read_bytes()).decode("ascii")
    return (f"![{cap}](animation.gif)\n\n*{cap}*\n\n{pv}",
            f'<figure><img src="data:image/gif;base64,{b64}" alt="{html.escape(cap)}">'
            f"<figcaption>{html.escape(cap)}</figcaption></figure><p>{html.escape(pv)}</p>")


def _md_table(header: list[str], rows: list[list[str]]) -> str:
    esc = [[c.replace("|", "\\|") for c in r] for r in rows]
    return "\n".join(["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
                     + ["| " + " | ".join(r) + " |" for r in esc])


def _html_table(header: list[str], rows: list[list[str]]) -> str:
    h = "".join(f"<th>{html.escape(c)}</th>" for c in header)
    b = "".join("<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in r) + "</tr>" for r in rows)
    return f"<table><thead><tr>{h}</tr></thead><tbody>{b}</tbody></table>"


_INTRO = ("Free surfaces: OpenFOAM, the alpha.water = 0.5 iso-line of the mid-plane slice; SPH, the 0.5 iso-line "
          "of the fluid particle volume fraction sum_j V_j W(|x - x_j|, h_j) (cubic B-spline, h_j = the run's h/dx "
          "times dx, grid dx/2; with particle refinement each particle's own h_j and mass, the grid half the finest "
          f"spacing). The head is the free-surface elevation above the crest at x = {GAUGE_X:g} m; the "
          "upper / lower nappe are the top / bottom of the topmost water column on each vertical station. "
          "Profiles are time means over each run's window with their min-max envelope (the grey band of the "
          "paper's Figs. 6-7); Eq. 1 (cubic) is the upper nappe, Eq. 2 (quartic) the lower.")


def write_report(analyses: list[Analysis], out: str | Path, animate: bool = False) -> Report:
    """Write index.html, report.md, the PNG figures and scores.json into `out` (replaced as a whole); with
    `animate`, also animation.gif and paraview_view.py of an SPH / VOF pair (compare/animate.py)."""
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    scores = [score_run(a) for a in analyses]
    pairs = []
    for q, group in _groups(analyses):
        for a in group:
            for b in group:
                if q is not None and a.run.solver == "sph" and b.run.solver == "openfoam":
                    pairs.append(profile_distance(a, b))
    with staged_dir(out) as tmp:
        figs: list[Figure] = []
        n = _fig_profiles(analyses, "own", tmp / "profiles.png")
        figs.append(Figure(n, "Upper and lower nappe, time mean and envelope over each run's window, against "
                              "Eqs. 1-2, normalised by each run's own head (cf. the paper's Fig. 7)."))
        n = _fig_profiles(analyses, "measured", tmp / "profiles_measured.png")
        if n:
            figs.append(Figure(n, "The same profiles normalised by the measured head at the run's discharge."))
        figs.append(Figure(_fig_heads(analyses, tmp / "heads.png"),
                           f"Head above the crest at x = {GAUGE_X:g} m over time; the averaging window shaded."))
        for k, a in enumerate(analyses):
            if a.run.solver == "sph" and a.occupancy is not None:
                figs.append(Figure(_fig_sph_particles(a, tmp / f"particles_sph_{k}_{_safe(a.run.name)}.png"),
                                   f"Superposed SPH fluid particles of {a.run.label} over its window against "
                                   "Eqs. 1-2 (cf. the paper's Fig. 6)."))
            if a.run.solver == "sph":
                figs.append(Figure(_fig_sph_pressure(a, tmp / f"pressure_sph_{k}_{_safe(a.run.name)}.png"),
                                   f"SPH particle pressure of {a.run.label} over the run (cf. the paper's Fig. 4)."))
            else:
                figs.append(Figure(_fig_vof_fields(a, tmp / f"fields_vof_{k}_{_safe(a.run.name)}.png"),
                                   f"VOF alpha.water and pressure of {a.run.label} on the mid-plane."))
        tables = _tables(scores, pairs) + [_health(analyses)]
        stamp = _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
        runs = ", ".join(f"{a.run.label} [{a.run.path}]" for a in analyses)
        md = [f"# Sharp-crested weir: runs against Lodomez et al. (2014)", "", f"{stamp}. Runs: {runs}.", "",
              _INTRO, ""]
        for title, hdr, rows in tables:
            md += [f"## {title}", "", _md_table(hdr, rows), ""]
        sweep = _sweep_page(out)
        md += ["## Speed and accuracy", "", sweep[0], ""]
        rating = _rating_page(out)
        md += ["## Rating curve", "", rating[0], ""]
        anim = _animation(analyses, tmp) if animate else None
        if anim:
            md += ["## Animation", "", anim[0], ""]
        md += ["## Figures", ""]
        for f in figs:
            md += [f"![{f.caption}]({f.name})", "", f"*{f.caption}*", ""]
        (tmp / "report.md").write_text("\n".join(md))
        body = [f"<h1>Sharp-crested weir: runs against Lodomez et al. (2014)</h1>",
                f"<p>{html.escape(stamp)}. Runs: {html.escape(runs)}.</p>", f"<p>{html.escape(_INTRO)}</p>"]
        for title, hdr, rows in tables:
            body += [f"<h2>{html.escape(title)}</h2>", _html_table(hdr, rows)]
        body += ["<h2>Speed and accuracy</h2>", f"<p>{sweep[1]}</p>"]
        body += ["<h2>Rating curve</h2>", f"<p>{rating[1]}</p>"]
        if anim:
            body += ["<h2>Animation</h2>", anim[1]]
        body.append("<h2>Figures</h2>")
        for f in figs:
            b64 = base64.b64encode((tmp / f.name).read_bytes()).decode("ascii")
            body.append(f'<figure><img src="data:image/png;base64,{b64}" alt="{html.escape(f.caption)}">'
                        f"<figcaption>{html.escape(f.caption)}</figcaption></figure>")
        page = ("<!DOCTYPE html><html><head><meta charset='utf-8'><title>weir report</title><style>"
                "body{font-family:sans-serif;max-width:1300px;margin:auto}table{border-collapse:collapse;"
                "font-size:12px;margin-bottom:1em}td,th{border:1px solid #999;padding:3px 6px}"
                "img{max-width:100%}</style></head><body>" + "\n".join(body) + "</body></html>\n")
        (tmp / "index.html").write_text(page)
        runs_json = []
        for s, a in zip(scores, analyses):
            d = s.as_dict()
            prof = {"x": a.profiles.x.round(6).tolist(), "t": a.profiles.t.tolist(),
                    "head": a.profiles.head.tolist()}
            for which in ("upper", "lower"):
                for key, v in zip(("mean", "min", "max"), a.profiles.stat(which)):
                    prof[f"{which}_{key}"] = v.round(6).tolist()
            d["profile"] = prof  # [m] on the stations x [m]; head per frame [m] at the gauge
            runs_json.append(d)
        data = {"generated": stamp, "runs": runs_json, "pairs": pairs, "figures": [f.name for f in figs]}
        (tmp / "scores.json").write_text(json.dumps(_jsonable(data), indent=1, allow_nan=False))
    return Report(out, scores, pairs, figs)


def _safe(name: str) -> str:
    return "".join(c if c.isalnum() or c in "-_." else "_" for c in name)


def _jsonable(v):
    """NaN and inf become null; tuples lists."""
    if isinstance(v, dict):
        return {k: _jsonable(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_jsonable(x) for x in v]
    if isinstance(v, float) and not math.isfinite(v):
        return None
    if isinstance(v, np.generic):
        return _jsonable(v.item())
    return v
