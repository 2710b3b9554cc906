"""Single-UAV planning: the RRT pre-planner (:mod:`~apfplan.planning.rrt`) and the
planners behind :func:`apfplan.plan` (:mod:`~apfplan.planning.planners`).

Imports the scenario and core layers and the engine; nothing above it.
"""
