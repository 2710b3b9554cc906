"""Files in and out: result folders (:mod:`~apfplan.io.output` writes them,
:mod:`~apfplan.io.resultdir` is their one reader), mission export
(:mod:`~apfplan.io.export`), figures (:mod:`~apfplan.io.viz`) and the plotly viewer
(:mod:`~apfplan.io.viewer`). The only layer below the CLI that touches files,
matplotlib or plotly.
"""
