"""Studies over many runs of both solvers: the rating curve (studies/rating.py) and the job engine that
dispatches their runs (studies/engine.py)."""
