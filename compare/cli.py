"""`python -m compare RUN [RUN ...] [-o DIR] [--window T0 T1]`: the report of one or more runs;
`python -m compare validation` writes docs/validation.md (compare.validation)."""
from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

from .analysis import MAX_FRAMES, analyse
from .readers import RunError, read_run
from .report import write_report
from .validation import main_validation


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="python -m compare",
        description="Score SPH and OpenFOAM weir runs against the measurements, the classical weir equations and "
                    "the paper's nappe equations (Lodomez et al. 2014, Eqs. 1-2), and write a report: "
                    "DIR/index.html (self-contained), DIR/report.md with PNG figures, DIR/scores.json.",
        epilog="Runs are told apart by summary.json 'solver' (else by their files). The window defaults to the "
               "settled part each run reported (summary.json steady.window); a run that did not settle is "
               "averaged over the second half of its record and the report says so.")
    p.add_argument("runs", nargs="+", metavar="RUN", help="run directory (runs/sph/NAME or runs/foam/NAME)")
    p.add_argument("-o", "--out", default="reports/default", metavar="DIR",
                   help="report directory, replaced as a whole (default: %(default)s)")
    p.add_argument("--window", nargs=2, type=float, metavar=("T0", "T1"),
                   help="averaging window [s] for every run (the paper: 10 30)")
    p.add_argument("--max-frames", type=int, default=MAX_FRAMES, metavar="N",
                   help="at most N frames per run, evenly spread over the window (default: %(default)s)")
    p.add_argument("--animate", action="store_true",
                   help="also animation.gif (an SPH and a VOF run side by side, compare/animate.py) and "
                        "paraview_view.py (both runs in ParaView, the same view)")
    return p


# what a report directory holds (compare/report.py): anything else in an existing -o refuses it
_REPORT_FILE = re.compile(r"(index\.html|report\.md|scores\.json|sweep\.md|sweep\.json|animation\.gif|paraview_view\.py"
                          r"|[A-Za-z0-9_.+=-]+\.png)")
# files that mark a run directory of either solver
_RUN_MARKERS = ("summary.json", "scene.json", "series.pvd", "probes.csv", "case.foam", "head.csv",
                "system/controlDict")


def is_run_dir(path: Path) -> bool:
    """A run directory of either solver (or the OpenFOAM template): it holds one of the run markers."""
    return path.is_dir() and any((path / m).exists() for m in _RUN_MARKERS)


def is_report_dir(path: Path) -> bool:
    """An earlier report (or sweep page): a directory holding only the files compare writes, index.html
    among them."""
    try:
        names = [p for p in path.iterdir()]
    except OSError:
        return False
    return (any(p.name == "index.html" for p in names)
            and all(p.is_file() and not p.is_symlink() and _REPORT_FILE.fullmatch(p.name) for p in names))


def check_out(out: Path, runs: list[Path]) -> str:
    """Why the report may not go to `out` ('' if it may): never into, onto or above a run directory, and
    an existing `out` must be an earlier report (it is replaced as a whole) or empty."""
    o = out.resolve()
    for r in runs:
        rr = r.resolve()
        if o == rr or rr in o.parents or o in rr.parents:
            return f"is, is inside or holds the run directory {r}; a report never goes into a run directory"
    for d in [o, *o.parents]:
        if is_run_dir(d):
            return f"is or is inside the run directory {d}; a report never goes into a run directory"
    if out.is_symlink():
        return "is a symbolic link; give a directory"
    if out.exists():
        if not out.is_dir():
            return "exists and is not a directory"
        if any(out.iterdir()) and not is_report_dir(out):
            return ("exists and is not an earlier report (it holds other files than index.html, report.md, "
                    "scores.json and PNG figures); not replacing it")
    return ""


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    if argv[:1] == ["validation"]:  # the validation page (docs/validation.md)
        return main_validation(argv[1:])
    if argv[:1] in (["sweep"], ["weir-runs"]):  # studies that run the solvers live above compare
        print(f"compare: {argv[0]}: it runs the solvers, so it is `python -m studies {argv[0]}` (make "
              f"{argv[0]}); compare only reads run directories", file=sys.stderr)
        return 2
    if argv[:1] == ["animate"]:  # `python -m compare animate RUN_SPH RUN_FOAM -o out.gif` (compare/animate.py)
        from .animate import main as animate_main

        return animate_main(argv[1:])
    args = _parser().parse_args(argv)
    if args.max_frames < 1:
        print(f"compare: --max-frames: must be >= 1 (got {args.max_frames})", file=sys.stderr)
        return 2
    bad = check_out(Path(args.out), [Path(r) for r in args.runs])
    if bad:
        print(f"compare: -o {args.out}: {bad}", file=sys.stderr)
        return 2
    try:
        analyses = [analyse(read_run(r), args.window, args.max_frames) for r in args.runs]
        rep = write_report(analyses, args.out, animate=args.animate)
    except RunError as exc:
        print(f"compare: {exc}", file=sys.stderr)
        return 1
    except OSError as exc:
        print(f"compare: {exc.filename or args.out}: cannot write ({exc.strerror or exc})", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print(f"compare: interrupted; {args.out} is as it was", file=sys.stderr)
        return 130
    for s in rep.scores:
        refs = ", ".join(f"{r['name']} {100 * r['rel_error']:+.1f}%" for r in s.head_refs[:4])
        up = f"{s.upper.rms:.4f}" if s.upper else "-"
        lo = f"{s.lower.rms:.4f}" if s.lower else "-"
        print(f"{s.run}: h = {s.head:.4f} m ({refs}); nappe RMS upper {up}, lower {lo} [y/h]")
    print(f"compare: wrote {rep.out}/index.html, report.md, scores.json")
    return 0
