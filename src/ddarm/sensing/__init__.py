"""What the controller can know: force sensor, resolvers, averaged velocity (thesis §6.7)."""

from ddarm.sensing.force_sensor import ForceSensor, ForceSensorParams
from ddarm.sensing.observation import Observation, SensorColumns, SensorSuite
from ddarm.sensing.resolver import Resolvers
from ddarm.sensing.velocity import AveragedVelocity

__all__ = [
    "AveragedVelocity",
    "ForceSensor",
    "ForceSensorParams",
    "Observation",
    "Resolvers",
    "SensorColumns",
    "SensorSuite",
]
