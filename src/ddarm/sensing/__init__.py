"""What the controller can know: the sensor-model protocol, the DD Arm II's sensors (force
sensor, resolvers, averaged velocity, thesis §6.7), ideal sensors, and a camera of the moving
obstacles with its estimators (§8.3)."""

from collections.abc import Callable

from ddarm.sensing.camera import Camera, CameraParams
from ddarm.sensing.force_sensor import ForceSensor, ForceSensorParams
from ddarm.sensing.ideal import IdealSensors, ideal_sensors
from ddarm.sensing.model import SensorModel, SensorSetup
from ddarm.sensing.observation import Observation, SensorColumns
from ddarm.sensing.obstacle_estimate import ConstantVelocityKalman, HeldFrame, KalmanParams
from ddarm.sensing.resolver import Resolvers
from ddarm.sensing.suite import SensorSuite, dd_arm_sensors
from ddarm.sensing.velocity import AveragedVelocity

#: A sensor factory: builds a run's sensors from its setup (called again on a reseeding reset).
SensorFactory = Callable[[SensorSetup], SensorModel]

#: The shipped sensor models, by the name a scenario gives in ``sensors.model``.
SENSOR_MODELS: dict[str, SensorFactory] = {"dd_arm": dd_arm_sensors, "ideal": ideal_sensors}

__all__ = [
    "SENSOR_MODELS",
    "AveragedVelocity",
    "Camera",
    "CameraParams",
    "ConstantVelocityKalman",
    "ForceSensor",
    "ForceSensorParams",
    "HeldFrame",
    "IdealSensors",
    "KalmanParams",
    "Observation",
    "Resolvers",
    "SensorColumns",
    "SensorFactory",
    "SensorModel",
    "SensorSetup",
    "SensorSuite",
    "dd_arm_sensors",
    "ideal_sensors",
]
