"""An animation of a run pair: the SPH particles coloured by pressure beside the VOF water (alpha.water >= 0.5,
its 0.5 iso-line outlined), the paper's Eqs. 1-2 drawn over both.

``python -m compare.animate RUN_SPH RUN_FOAM -o out.gif [--frames N] [--fps F]`` (or ``python -m compare
animate ...``; ``python -m compare RUN ... --animate`` puts ``animation.gif`` into the report). A GIF (matplotlib +
pillow), 600 x 260 pixels at the defaults, small enough to embed in a page (about 1 MB for 40 frames).

The frames span [0, the end of the shorter run], evenly; each panel shows its run's frame nearest in time.
Eq. 1 (the upper nappe, -1 < x/h < 2) and Eq. 2 (the lower nappe, 0 < x/h < 1.5; weirlab.reference) are drawn
in metres with each run's own head h: its settled head, else the Rehbock head at its Q and P.

The GIF is written under a temporary name and renamed; an existing ``-o`` is replaced only when it is a GIF
(an earlier animation), never a file of another kind, and never inside a run directory.
"""
from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

import numpy as np

from .readers import Run, RunError, read_run
from weirlab.reference import LOWER_RANGE, UPPER_RANGE, WEIR_EQUATIONS, WEIR_HEIGHT, lower_nappe, upper_nappe

VIEW = (-1.6, 1.6, -1.3, 0.9)  # x0, x1, y0, y1 [m]: the approach, the crest and the upper fall
FRAMES = 40
FPS = 8


def head_of(run: Run) -> float:
    """The run's settled head [m], else the Rehbock head at its Q and its own P."""
    if run.steady.settled and run.steady.mean:
        return float(run.steady.mean)
    if run.Q is None:
        raise RunError(f"{run.path}: no settled head and no discharge: cannot scale Eqs. 1-2")
    return WEIR_EQUATIONS[0].head(run.Q, run.P if run.P is not None else WEIR_HEIGHT)


def nappes(h: float, n: int = 60) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Eq. 1 and Eq. 2 in metres for head h: (x_up, y_up, x_low, y_low) inside their validity ranges."""
    xu = np.linspace(UPPER_RANGE[0], UPPER_RANGE[1], n)
    xl = np.linspace(LOWER_RANGE[0], LOWER_RANGE[1], n)
    return xu * h, upper_nappe(xu) * h, xl * h, lower_nappe(xl) * h


def frame_plan(t_sph: np.ndarray, t_foam: np.ndarray, frames: int) -> list[tuple[float, int, int]]:
    """(time, SPH frame index, VOF frame index) for ``frames`` times spread over [first, end of the shorter
    run]; each index is the run's frame nearest that time. Raises RunError when a run has no frame."""
    if t_sph.size == 0 or t_foam.size == 0:
        raise RunError("a run has no frames to animate")
    t0 = max(float(t_sph[0]), float(t_foam[0]))
    t1 = min(float(t_sph[-1]), float(t_foam[-1]))
    ts = np.linspace(t0, t1, frames) if t1 > t0 else np.array([t1])
    return [(float(t), int(np.argmin(np.abs(t_sph - t))), int(np.argmin(np.abs(t_foam - t)))) for t in ts]


def _foam_triangles(run: Run, i: int):
    """The VOF mid-plane of frame i as (x, y, triangles, alpha at the points)."""
    from .surfaces import foam_slice  # noqa: PLC0415

    sl = foam_slice(run.foam_mesh(i))
    if "alpha.water" not in sl.point_data:
        sl = sl.cell_data_to_point_data(pass_cell_data=True)
    tri = sl.triangulate()
    faces = np.asarray(tri.faces).reshape(-1, 4)[:, 1:]
    pts = np.asarray(tri.points)
    return pts[:, 0], pts[:, 1], faces, np.asarray(tri.point_data["alpha.water"], dtype=float)


def _weir(ax, P: float) -> None:
    ax.plot([0.0, 0.0], [max(-P, VIEW[2]), 0.0], color="k", lw=2.0, solid_capstyle="butt")


def animate(sph_run: str | Path, foam_run: str | Path, out: str | Path, frames: int = FRAMES, fps: int = FPS,
            dpi: int = 60) -> Path:
    """Write the GIF of the run pair to ``out`` (atomically) and return its path."""
    import matplotlib  # noqa: PLC0415

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # noqa: PLC0415
    from matplotlib.animation import PillowWriter  # noqa: PLC0415
    from matplotlib.tri import Triangulation  # noqa: PLC0415

    s, f = read_run(sph_run), read_run(foam_run)
    if s.solver != "sph" or f.solver != "openfoam":
        raise RunError(f"give an SPH run and then an OpenFOAM run (got {s.solver} {s.path}, {f.solver} {f.path})")
    out = Path(out)
    plan = frame_plan(s.frame_times, f.frame_times, frames)
    hs, hf = head_of(s), head_of(f)
    # one pressure scale for the whole animation: the fluid's 99.5th percentile at the last frame
    last = s.sph_particles(plan[-1][1])
    kind = np.asarray(last.point_data["kind"])
    p_last = np.asarray(last.point_data["pressure"])[kind == 0] if "pressure" in last.point_data else np.zeros(1)
    pmax = max(float(np.nanpercentile(p_last, 99.5)) / 1e3 if p_last.size else 1.0, 1.0)  # [kPa]

    fig, axes = plt.subplots(1, 2, figsize=(10.0, 4.3), sharey=True)
    fig.subplots_adjust(left=0.075, right=0.9, bottom=0.12, top=0.85, wspace=0.06)
    cax = fig.add_axes((0.915, 0.16, 0.015, 0.66))
    sm = matplotlib.cm.ScalarMappable(norm=matplotlib.colors.Normalize(0.0, pmax), cmap="jet")
    fig.colorbar(sm, cax=cax, label="SPH pressure [kPa]")
    title = fig.suptitle("", fontsize=10)
    tmp = out.with_name(f".{out.name}.tmp.gif")
    out.parent.mkdir(parents=True, exist_ok=True)
    writer = PillowWriter(fps=fps)
    try:
        with writer.saving(fig, str(tmp), dpi):
            for t, i_s, i_f in plan:
                for ax in axes:
                    ax.clear()
                    ax.set_xlim(VIEW[0], VIEW[1])
                    ax.set_ylim(VIEW[2], VIEW[3])
                    ax.set_aspect("equal")
                    ax.set_xlabel("x [m]")
                p = s.sph_particles(i_s)
                xy = np.asarray(p.points)
                k = np.asarray(p.point_data["kind"])
                inside = ((xy[:, 0] > VIEW[0] - 0.1) & (xy[:, 0] < VIEW[1] + 0.1) & (xy[:, 1] > VIEW[2] - 0.1)
                          & (xy[:, 1] < VIEW[3] + 0.1))
                pr = np.asarray(p.point_data["pressure"]) / 1e3 if "pressure" in p.point_data else np.zeros(len(k))
                fl = inside & (k == 0)
                axes[0].scatter(xy[fl, 0], xy[fl, 1], s=2.0, c=pr[fl], cmap="jet", vmin=0.0, vmax=pmax,
                                linewidths=0)
                axes[0].scatter(xy[inside & (k != 0), 0], xy[inside & (k != 0), 1], s=1.0, c="k", linewidths=0)
                axes[0].set_title(f"SPH {s.name}: t = {s.frame_times[i_s]:.1f} s", fontsize=9)
                x, y, tri, al = _foam_triangles(f, i_f)
                T = Triangulation(x, y, tri)
                axes[1].tricontourf(T, al, levels=[0.5, 1.01], colors=["#9ecae1"])
                axes[1].tricontour(T, al, levels=[0.5], colors=["#08519c"], linewidths=1.0)
                _weir(axes[1], f.P or WEIR_HEIGHT)
                axes[1].set_title(f"VOF {f.name}: t = {f.frame_times[i_f]:.1f} s (alpha.water = 0.5)", fontsize=9)
                for ax, h in ((axes[0], hs), (axes[1], hf)):
                    xu, yu, xl, yl = nappes(h)
                    ax.plot(xu, yu, "r-", lw=1.2)
                    ax.plot(xl, yl, "r--", lw=1.2)
                axes[0].set_ylabel("y [m] (crest at 0)")
                title.set_text(f"t = {t:.1f} s; red: Eq. 1 (upper nappe, -1 < x/h < 2) and Eq. 2 (lower, dashed, "
                               f"0 < x/h < 1.5) at h = {hs:.3f} m (SPH), {hf:.3f} m (VOF)")
                writer.grab_frame()
        os.replace(tmp, out)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    finally:
        plt.close(fig)
    return out


def check_out(out: Path, runs: list[Path]) -> str:
    """Why the animation may not be written to out ('' if it may)."""
    from .cli import is_run_dir  # noqa: PLC0415

    o = out.resolve()
    for d in o.parents:
        if is_run_dir(d):
            return f"is inside the run directory {d}; nothing is written into a run directory"
    if out.is_symlink() or (out.exists() and not out.is_file()):
        return "exists and is not a regular file"
    if out.exists():
        with open(out, "rb") as fh:
            if fh.read(4) != b"GIF8":
                return "exists and is not a GIF (an earlier animation); not replacing it"
    return ""


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m compare.animate",
                                description="Animate an SPH and a VOF run side by side (SPH particles by "
                                            "pressure, the VOF alpha.water = 0.5 surface, Eqs. 1-2) into a GIF.")
    p.add_argument("sph", metavar="RUN_SPH", help="SPH run directory (runs/sph/NAME)")
    p.add_argument("foam", metavar="RUN_FOAM", help="OpenFOAM run directory (runs/foam/NAME)")
    p.add_argument("-o", "--out", default="animation.gif", metavar="GIF", help="the GIF (default %(default)s)")
    p.add_argument("--frames", type=int, default=FRAMES, help="number of frames (default %(default)s)")
    p.add_argument("--fps", type=int, default=FPS, help="frames per second (default %(default)s)")
    return p


def main(argv: list[str] | None = None) -> int:
    a = _parser().parse_args(argv)
    for key, v, hi in (("--frames", a.frames, 1000), ("--fps", a.fps, 60)):
        if not 1 <= v <= hi:
            print(f"compare.animate: {key}: must be 1 to {hi} (got {v})", file=sys.stderr)
            return 2
    out = Path(a.out)
    if out.suffix.lower() != ".gif":
        print(f"compare.animate: -o: must end in .gif (got {a.out})", file=sys.stderr)
        return 2
    bad = check_out(out, [Path(a.sph), Path(a.foam)])
    if bad:
        print(f"compare.animate: -o {a.out}: {bad}", file=sys.stderr)
        return 2
    try:
        path = animate(a.sph, a.foam, out, a.frames, a.fps)
    except RunError as exc:
        print(f"compare.animate: {exc}", file=sys.stderr)
        return 1
    except OSError as exc:
        print(f"compare.animate: {exc.filename or out}: cannot write ({exc.strerror or exc})", file=sys.stderr)
        return 1
    print(f"compare.animate: wrote {path} ({path.stat().st_size / 1e6:.2f} MB, {a.frames} frames)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
