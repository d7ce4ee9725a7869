"""`python -m studies sweep`: the speed-accuracy trade of both solvers, measured (`make sweep`).

The weir (one Table 1 case, default A2) is run at a ladder of resolutions: the SPH at particle spacings dx
(each for the trimmed and the full, paper's, domain) and interFoam at surface cell sizes. For each rung:
particles or cells, core-seconds to a settled head (wall time x threads or ranks, up to t_settled), the
head error against the measured head and against Rehbock (1929), the RMS of the nappes against the paper's
Eqs. 1-2 (y/h) and the SPH-VOF distance between time-mean profiles, all from the compare package's API
(`read_run`, `analyse`, `score_run`, `profile_distance`).

A rung predicted to take longer than `--budget-s` (wall) is not run to the end: it runs for at most
`--short-s` and is stopped, and its cost to settle is ESTIMATED from that short run's cost and the shape of
the cost curve of the finest settled run of the same solver and scene (work up to its t_settled over work
up to the short run's simulated time; work = particle-steps for the SPH, interFoam's execution time for
VOF). Estimates are marked as such in the table, the JSON and the plot (hollow markers); their head error,
when shown, is the fitted convergence law h(dx) = h0 + C dx^p at that resolution, never a measurement.

    python -m studies sweep -o reports/sweep                  # the default ladder (make sweep)
    python -m studies sweep --solvers foam --foam-cell 0.08,0.04,0.02
    python -m studies sweep --runs RUN [RUN ...] -o DIR       # score existing run directories only

Writes DIR/index.html (self-contained), DIR/sweep.md, DIR/sweep.png, DIR/sweep.json; the directory is
written under a temporary name and renamed at the end.

Modules: model (rungs, points, fits, work records, estimates, scores), matching (which run directory holds a
rung), launch (a rung's solver command line), ladder (the rungs run through studies.engine, reused or
estimated), page (the report), cli.
"""
from .cli import main
from .ladder import Options, ladder, run_ladder
from .launch import foam_command, sph_command
from .matching import foam_matches, foam_wanted, sph_matches, sph_wanted
from .model import _K_DEFAULT, _SWEEP_Q  # noqa: F401 (the tests set and read them)
from .model import (DEFAULT_FOAM_CELL, DEFAULT_SPH_DX, PAPER_CORE_S, PAPER_DX, PAPER_PARTICLES,
                    Point, Rung, apply_fits, cheapest, cost_exponent, estimate_from_short, fit_order, foam_point,
                    foam_work, loglog_slope, paper_point, predict_core_s, score_points, sph_point, sph_work)
from .page import write_sweep_report

__all__ = ["main", "Options", "ladder", "run_ladder", "sph_command", "foam_command", "foam_matches", "foam_wanted",
           "sph_matches", "sph_wanted", "DEFAULT_FOAM_CELL", "DEFAULT_SPH_DX", "PAPER_CORE_S", "PAPER_DX",
           "PAPER_PARTICLES", "Point", "Rung", "apply_fits", "cheapest", "cost_exponent", "estimate_from_short",
           "fit_order", "foam_point", "foam_work", "loglog_slope", "paper_point", "predict_core_s", "score_points",
           "sph_point", "sph_work", "write_sweep_report"]
