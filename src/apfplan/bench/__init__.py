"""Benchmarking planners side by side: runners, scoring, executors, reports, tuning.

* :mod:`apfplan.bench.outcome` -- what one planner run returns before it is scored.
* :mod:`apfplan.bench.ompl_planners` -- OMPL's RRT, RRTConnect, RRT*, Informed RRT*
  on apfplan's exact collision geometry (optional extra ``apfplan[ompl]``).

Nothing here imports OMPL or Dask at start-up; they are imported when first used.
"""
