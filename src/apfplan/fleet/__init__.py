"""Fleets: the multi-UAV simulation (:mod:`~apfplan.fleet.swarm`), state sharing
(:mod:`~apfplan.fleet.comms`) and moving obstacles (:mod:`~apfplan.fleet.moving`).

The specifications a scenario gives a fleet live in :mod:`apfplan.scenario.specs`;
``from apfplan.fleet import UAVSpec`` (and the others) keeps working.
"""

from apfplan.scenario.specs import Comms, MovingObstacleSpec, Sensing, Separation, UAVSpec

__all__ = ["Comms", "MovingObstacleSpec", "Sensing", "Separation", "UAVSpec"]
