"""weirlab: the bottom layer of the weir project, imported by every other part and importing none.

``weirlab.reference`` (the paper's data, the weir equations), ``weirlab.geometry`` (meshes/weir.geo's
parameters), ``weirlab.settle`` (the steady rule of both solvers), ``weirlab.sound`` (the speed-of-sound rule),
``weirlab.rundir`` (the run-directory rule, atomic writes), ``weirlab.readers`` (run files read by more than one
layer).
"""
