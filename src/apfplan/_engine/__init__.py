"""The compiled engine: apfplan's only implementation of its hot loops (numba).

:mod:`~apfplan._engine.kernels` holds the geometry queries, the field, the roll-out and
the fleet step; :mod:`~apfplan._engine.rrt_kernels` the pre-planner (RRT growth,
shortcut, taut, waypoint cutting, the probe and overflight flights);
:mod:`~apfplan._engine.fieldmath` applies the kernels' scalar field, turn and distance
helpers to arrays for :mod:`apfplan.core`'s public functions;
:mod:`~apfplan._engine.jit` times numba's one-off work (compiling, loading from its
cache) for the planning clocks. Nothing outside this package imports numba. Private:
the public layers call these kernels with plain arrays, and their numpy references
live in ``tests/reference.py`` and ``tests/reference_maths.py``.
"""
