"""The Dynamixel leader arm (exoskeleton) of TACTIC: bus, calibration, teleoperation, trigger, emulator.

Imports nothing from tactic_data / tactic_train / tactic_deploy: the follower robot's limits are passed in
(:class:`RobotLimits`). Layers, bottom up:

- :mod:`exoskeleton.protocol`, :mod:`exoskeleton.control_table` — protocol 2.0 framing and the X330 table
- :class:`ExoBus` — dynamixel_sdk, one GroupSyncRead per cycle, retries + counters, timestamped samples
- :class:`ExoStream` — the bus read at a fixed rate in a thread (latest / drain / health)
- :class:`ExoCalibration` — exoskeleton -> robot joint mapping, JSON file
- :class:`Teleoperator` — targets, clamped 40 Hz velocity commands, paired start, holds
- :class:`Trigger` — start/stop recording with hysteresis
- :mod:`exoskeleton.emulator` — the 8 servos on a pty (``python -m exoskeleton.emulator``)
"""

from exoskeleton.bus import BusCounters, ExoBus, ExoBusError, ExoReadError, ExoSample
from exoskeleton.calibration import CalibrationError, ExoCalibration, JointCalibration
from exoskeleton.config import ExoBusConfig, ExoConfig, TeleopConfig, TriggerConfig
from exoskeleton.leader import LeaderArm
from exoskeleton.stream import ExoStream, StreamHealth
from exoskeleton.teleop import ENGAGED, HOLD, PAIRING, REFUSED, Command, RobotLimits, TeleopEvent, Teleoperator
from exoskeleton.trigger import Trigger, TriggerEvent

__all__ = ["BusCounters", "CalibrationError", "Command", "ENGAGED", "ExoBus", "ExoBusConfig", "ExoBusError",
           "ExoCalibration", "ExoConfig", "ExoReadError", "ExoSample", "ExoStream", "HOLD", "JointCalibration", "LeaderArm",
           "PAIRING", "REFUSED", "RobotLimits", "StreamHealth", "TeleopConfig", "TeleopEvent", "Teleoperator",
           "Trigger", "TriggerConfig", "TriggerEvent"]
