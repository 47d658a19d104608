"""Running a built system: the fixed-step ``master``, its stepping rules (``algorithms``),
the observers that watch a run (``observers``, with the run's ``Outcome``) and the ``recorder``.

Layer: imports ``cosim.system`` and below; knows nothing of files on disk (``cosim.results``
observes it).
"""
