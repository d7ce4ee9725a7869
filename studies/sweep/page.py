"""The sweep's page: DIR/index.html (self-contained), sweep.md, sweep.png and sweep.json, written under a
temporary name and renamed over the old page."""
from __future__ import annotations

import base64
import datetime as _dt
import html
import json
import math
from dataclasses import asdict
from pathlib import Path

from compare.convergence import describe
from weirlab.reference import CASES, WEIR_EQUATIONS, WEIR_HEIGHT, measured_head

from weirlab.rundir import staged_dir
from .model import HEAD_LEVELS, NAPPE_LEVELS, PAPER_CORE_S, Point, apply_fits, cheapest, paper_point


_STYLE = {"SPH trim": ("tab:brown", "o"), "SPH full": ("0.3", "s"), "VOF": ("tab:blue", "D")}


def _fmt(v, f="{:.3g}", none="-") -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return none
    return f.format(v)


def pct(v) -> str:
    return _fmt(None if v is None else 100 * v, "{:+.1f}%")


def kind_label(p: Point) -> str:
    if p.kind == "estimated":
        lb = " (lower bound)" if (p.estimate or {}).get("lower_bound") else ""
        return "ESTIMATE" + lb + (", head from fit" if (p.estimate or {}).get("head_from_fit") else "")
    return p.kind


def _figure(points: list[Point], paper: Point, out: Path) -> None:
    from matplotlib.figure import Figure  # noqa: PLC0415 (Agg canvas without pyplot)

    fig = Figure(figsize=(11, 4.6), layout="constrained")
    axs = fig.subplots(1, 2)
    panels = ((axs[0], "err_measured", "|head error| vs measured [-]"),
              (axs[1], "nappe_rms", "nappe RMS vs Eqs. 1-2, worse of upper/lower [y/h]"))
    for ax, metric, ylabel in panels:
        for series in sorted({p.series for p in points}):
            col, mk = _STYLE.get(series, ("k", "^"))
            ser = sorted([p for p in points if p.series == series and p.core_s], key=lambda p: p.core_s)
            meas = [p for p in ser if p.kind == "measured" and getattr(p, metric) is not None]
            est = [p for p in ser if p.kind == "estimated" and getattr(p, metric) is not None]
            if meas:
                ax.plot([p.core_s for p in meas], [abs(getattr(p, metric)) for p in meas], "-", color=col,
                        marker=mk, label=f"{series} (measured)")
                for p in meas:
                    ax.annotate(f"{p.resolution:g}", (p.core_s, abs(getattr(p, metric))), fontsize=7,
                                xytext=(3, 3), textcoords="offset points", color=col)
            if est:
                ax.plot([p.core_s for p in est], [abs(getattr(p, metric)) for p in est], ":", color=col,
                        marker=mk, mfc="none", label=f"{series} (ESTIMATED cost, head from fit)")
                for p in est:
                    ax.annotate(f"{p.resolution:g}", (p.core_s, abs(getattr(p, metric))), fontsize=7,
                                xytext=(3, -9), textcoords="offset points", color=col)
            uns = [p for p in ser if p.kind == "unsettled" and getattr(p, metric) is not None]
            if uns:
                ax.plot([p.core_s for p in uns], [abs(getattr(p, metric)) for p in uns], "x", color=col, ms=8,
                        ls="none", label=f"{series} (never settled)")
            nomet = [p for p in ser if p.kind == "estimated" and getattr(p, metric) is None]
            for p in nomet:  # cost known (estimated), accuracy unknown: a tick on the cost axis
                ax.axvline(p.core_s, color=col, ls=(0, (1, 4)), lw=0.8)
                ax.annotate(f"{series} {p.resolution:g} (est. cost)", (p.core_s, 0.02),
                            xycoords=("data", "axes fraction"),
                            rotation=90, fontsize=6, color=col, va="bottom", ha="right")
        v = getattr(paper, metric)
        if v is not None:
            ax.plot([paper.core_s], [abs(v)], "*", ms=14, color="tab:red", label="paper (24 h x 6 cores, dx 0.01)")
        else:
            ax.axvline(paper.core_s, color="tab:red", ls="--", lw=1, label="paper's cost (24 h x 6 cores)")
        levels = HEAD_LEVELS if metric == "err_measured" else NAPPE_LEVELS
        for lv in levels:
            ax.axhline(lv, color="0.8", lw=0.8, zorder=0)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("core-seconds to a settled head (wall x threads or ranks)")
        ax.set_ylabel(ylabel)
        ax.grid(True, which="both", color="0.93")
        ax.legend(fontsize=7, loc="best")
    fig.suptitle("Speed-accuracy trade of the weir models (filled: measured; hollow: estimated cost)", fontsize=10)
    fig.savefig(out, dpi=110)


def _rows(points: list[Point]) -> tuple[list[str], list[list[str]]]:
    header = ["series", "resolution [m]", "kind", "particles / cells", "core-s", "wall [s]", "CPU [s]",
              "t_settled [s]", "head [m]", "err vs measured", "err vs Rehbock at the run's P", "upper RMS", "lower RMS",
              "SPH-VOF dist.", "note"]
    rows = []
    for p in points:
        note = p.note
        if p.estimate and p.kind == "estimated":
            e = p.estimate
            if e.get("reference"):
                why = (f"work ratio of {Path(e['reference']).name} up to its t_settled = "
                       f"{e.get('reference_t_settled', 0):.3g} s")
            else:
                why = f"earliest t_settled the rule allows, {e.get('reference_t_settled', 0):.3g} s: a lower bound"
            note = (f"short run: {e.get('short_core_s', 0):.0f} core-s to t = {e.get('short_t', 0):.3g} s, x "
                    f"{e.get('work_ratio', 0):.3g} ({why})" + (f"; {e['note']}" if e.get("note") else "")
                    + (f"; {note}" if note else ""))
        rows.append([p.series if p.solver != "paper" else "paper (SPH full)", f"{p.resolution:g}", kind_label(p),
                     _fmt(p.n, "{:,}"), _fmt(p.core_s, "{:,.0f}"), _fmt(p.wall_s, "{:.0f}"), _fmt(p.cpu_s, "{:.0f}"),
                     _fmt(p.t_settled, "{:.2f}"), _fmt(p.head, "{:.4f}"), pct(p.err_measured), pct(p.err_rehbock),
                     _fmt(p.upper_rms, "{:.4f}"), _fmt(p.lower_rms, "{:.4f}"), _fmt(p.vof_distance, "{:.4f}"), note])
    return header, rows


def _cheapest_rows(points: list[Point]) -> tuple[list[str], list[list[str]]]:
    header = ["series", "target", "cheapest run", "core-s", "kind", "value"]
    rows = []
    series = sorted({p.series for p in points if p.solver != "paper"})
    targets = [("err_measured", lv, f"head within {100 * lv:g}% of measured") for lv in HEAD_LEVELS] + \
              [("err_rehbock", lv, f"head within {100 * lv:g}% of Rehbock at the run's P") for lv in HEAD_LEVELS] + \
              [("nappe_rms", lv, f"nappe RMS <= {lv:g}") for lv in NAPPE_LEVELS]
    for s in series + ["paper (SPH full)"]:
        pts = [p for p in points
               if (p.series == s and p.solver != "paper") or (s.startswith("paper") and p.solver == "paper")]
        for metric, lv, text in targets:
            c = cheapest(pts, metric, lv)
            if c is None:
                vals = [abs(getattr(p, metric)) for p in pts if getattr(p, metric) is not None]
                rows.append([s, text, "not reached" + (f" (best {min(vals):.3g})" if vals else ""), "-", "-", "-"])
                continue
            v = getattr(c, metric)
            rows.append([s, text, f"{'dx' if c.solver != 'foam' else 'cell'} = {c.resolution:g} m",
                         f"{c.core_s:,.0f}", kind_label(c), pct(v) if metric != "nappe_rms" else f"{v:.4f}"])
    return header, rows


def _md_table(header, rows) -> str:
    out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    out += ["| " + " | ".join(str(c).replace("|", "/") for c in r) + " |" for r in rows]
    return "\n".join(out)


def _html_table(header, rows) -> str:
    h = "".join(f"<th>{html.escape(c)}</th>" for c in header)
    b = "".join("<tr>" + "".join(f"<td>{html.escape(str(c))}</td>" for c in r) + "</tr>" for r in rows)
    return f"<table><thead><tr>{h}</tr></thead><tbody>{b}</tbody></table>"


def _fits_text(fits: dict) -> list[str]:
    lines = []
    for s, e in fits.items():
        f = e["fit"]
        if f and f["p"] is None:
            lines.append(f"{s}: {f['n']} measured runs, {describe(f)}")
        elif f:
            lines.append(f"{s}: head(res) = {f['h0']:.4f} m + {f['C']:.3g} res^{f['p']:.2f} over {f['n']} measured "
                         f"runs (fit RMS {1000 * f['rms']:.1f} mm)" + (" - p at the search bound: not in the "
                                                                       "asymptotic range" if f["at_bound"] else ""))
        else:
            lines.append(f"{s}: {e['n_measured']} measured run(s): too few (3 needed) for an observed order")
        if e["slope_err_vs_dx"] is not None:
            lines.append(f"{s}: slope of log|head error vs measured| against log resolution: "
                         f"{e['slope_err_vs_dx']:.2f}; against log core-s: {_fmt(e['slope_err_vs_cost'], '{:.2f}')}")
    return lines


def write_sweep_report(points: list[Point], out: Path, case: str, fits: dict | None = None,
                       meta: dict | None = None) -> Path:
    """Write index.html, sweep.md, sweep.png and sweep.json into out (replaced as a whole)."""
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    paper = paper_point(case)
    fits = fits if fits is not None else apply_fits(points)
    allp = points + [paper]
    with staged_dir(out) as tmp:
        _figure(points, paper, tmp / "sweep.png")
        header, rows = _rows(allp)
        ch, crows = _cheapest_rows(allp)
        fit_lines = _fits_text(fits)
        Q = CASES[case].Q
        intro = (f"Weir case {case} (Q = {Q} m^3/s, measured head {measured_head(Q)} m, Rehbock "
                 f"{WEIR_EQUATIONS[0].head(Q):.4f} m at P = {WEIR_HEIGHT:g} m (full domain), "
                 f"{WEIR_EQUATIONS[0].head(Q, 2.0):.4f} m at P = 2.0 m (trimmed domain); each row's Rehbock error is at that run's own P). Core-seconds: wall time x threads (SPH) "
                 f"or MPI ranks (VOF) up to the first time the steady rule held (t_settled). 'ESTIMATE': "
                 f"the run was stopped after a short time and its cost to settle extrapolated (see the "
                 f"note); an estimated run's head, when shown, comes from the fitted convergence law, not "
                 f"from a run. The paper's point: ~24 h on 6 cores = {PAPER_CORE_S:,} core-s, dx = 0.01 m, "
                 f"full domain, its SPH head for {case}.")
        if meta and meta.get("partial"):
            intro = f"PARTIAL: {meta['partial']}; the sweep is still running. " + intro
        if meta and meta.get("load"):
            intro += (f" The machine was shared while the sweep ran (load average {meta['load']}); wall "
                      f"times, hence core-seconds, include that contention; CPU [s] is the CPU time the "
                      f"sweep's own processes used (runs it completed).")
        md = ["# Speed-accuracy sweep", "", intro, "", "![sweep](sweep.png)", "", "## Runs", "",
              _md_table(header, rows), "", "## Cheapest run reaching each accuracy level", "",
              _md_table(ch, crows), "", "## Observed order of convergence", ""] + [f"- {x}" for x in fit_lines] + [""]
        (tmp / "sweep.md").write_text("\n".join(md))
        b64 = base64.b64encode((tmp / "sweep.png").read_bytes()).decode("ascii")
        page = ("<!DOCTYPE html><html><head><meta charset='utf-8'><title>weir sweep</title><style>"
                "body{font-family:sans-serif;max-width:1400px;margin:1em auto;font-size:14px}"
                "table{border-collapse:collapse;font-size:12px}td,th{border:1px solid #ccc;padding:2px 5px}"
                "img{max-width:100%}</style></head><body><h1>Speed-accuracy sweep</h1>"
                f"<p>{html.escape(intro)}</p><img src='data:image/png;base64,{b64}' alt='error against core-seconds'>"
                f"<h2>Runs</h2>{_html_table(header, rows)}<h2>Cheapest run reaching each accuracy level</h2>"
                f"{_html_table(ch, crows)}<h2>Observed order of convergence</h2><ul>"
                + "".join(f"<li>{html.escape(x)}</li>" for x in fit_lines) + "</ul></body></html>")
        (tmp / "index.html").write_text(page)
        data = {"format": "weirlab-sweep/1", "case": case, "written": _dt.datetime.now(_dt.timezone.utc).isoformat(
            timespec="seconds"), "meta": meta or {}, "paper": asdict(paper),
                "points": [asdict(p) for p in points], "fits": fits,
                "cheapest": [dict(zip(ch, r)) for r in crows]}
        (tmp / "sweep.json").write_text(json.dumps(data, indent=1, default=str) + "\n")
    return out
