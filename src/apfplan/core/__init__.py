"""The model's core: obstacles and worlds, the potential fields, the vehicle models,
parameters, results and path metrics.

:mod:`~apfplan.core.geometry` (obstacles, exact segment tests),
:mod:`~apfplan.core.world` (bounds, free-space queries, the edge-test grid),
:mod:`~apfplan.core.fields` (eqs 1-10), :mod:`~apfplan.core.vehicle` (kinematics),
:mod:`~apfplan.core.params` (:class:`PlannerParams`), :mod:`~apfplan.core.result`
(:class:`Status`, :class:`PlanResult`), :mod:`~apfplan.core.metrics`,
:mod:`~apfplan.core.errors`. Imports only the engine below it.
"""
