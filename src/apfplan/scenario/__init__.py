"""Problems: the :class:`Scenario` type (:mod:`~apfplan.scenario.types`), the fleet's
specifications (:mod:`~apfplan.scenario.specs`), the file format
(:mod:`~apfplan.scenario.schema`), seeded generators
(:mod:`~apfplan.scenario.generators`), benchmark sets (:mod:`~apfplan.scenario.sets`,
:mod:`~apfplan.scenario.hard_sets`) and the built-in files (``builtin/``).

``from apfplan.scenario import Scenario`` keeps working.
"""

from apfplan.scenario.types import Scenario

__all__ = ["Scenario"]
