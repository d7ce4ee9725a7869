"""studies: the top layer, studies that run both solvers and read their runs with compare.

``python -m studies sweep`` (``make sweep``): the speed-accuracy ladder (studies.sweep);
``python -m studies weir-runs`` (``make weir-runs``): the SPH weir runs of the validation page (studies.weir_runs);
``python -m studies.rating`` (``make rating``): the rating curve (studies.rating), its runs dispatched as
independent jobs by the job engine (studies.engine).
"""
