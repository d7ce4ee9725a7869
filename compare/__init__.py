"""compare: score SPH and OpenFOAM sharp-crested weir runs against Lodomez et al. (2014) and report.

    run = read_run("runs/sph/A2-dx0.04-trim")      # either solver
    a = analyse(run)                               # surfaces over the settled window, read off on stations
    s = score_run(a)                               # heads vs measurement / weir equations, nappes vs Eqs. 1-2
    write_report([a], "reports/default")           # index.html, report.md, *.png, scores.json
"""
from weirlab.reference import (MEASURED_HEAD, PAPER_SPH, WEIR_EQUATIONS, WeirEquation, lower_nappe, lower_nappe_apex,
                               measured_head, upper_nappe)
from weirlab.settle import Steady, settle

from .analysis import Analysis, analyse
from .readers import Run, RunError, detect_solver, read_run
from .report import Report, write_report
from .scores import NappeScore, RunScores, profile_distance, score_run
from .surfaces import Profiles, Surface, cubic_spline_2d, foam_surface, particle_indicator, read_off, sph_surface

__all__ = [
    "Analysis", "analyse", "Run", "RunError", "detect_solver", "read_run", "MEASURED_HEAD", "PAPER_SPH",
    "WEIR_EQUATIONS", "WeirEquation", "lower_nappe", "lower_nappe_apex", "measured_head", "upper_nappe",
    "Report", "write_report", "NappeScore", "RunScores", "profile_distance", "score_run", "Steady", "settle",
    "Profiles", "Surface", "cubic_spline_2d", "foam_surface", "particle_indicator", "read_off", "sph_surface",
]
