"""A protocol-2.0 emulator of the leader arm's 8 Dynamixel servos (7 x XC330-M288-T + XL330-M077-T).

- :class:`DynamixelEmulator`: in-process, on a pty served by a thread (``.port``, ``set_angles``, faults).
- :class:`EmulatorProcess`: the same as ``python -m exoskeleton.emulator`` in a child process.
- :class:`ServoChain`: the transport-free protocol engine (bytes in, status packets out).
"""

from exoskeleton.emulator.chain import ServoChain
from exoskeleton.emulator.operator import ScriptedTrajectory, StreamedPose, sine_trajectory
from exoskeleton.emulator.process import EmulatorProcess
from exoskeleton.emulator.pty import DEFAULT_IDS, DEFAULT_MODELS, DynamixelEmulator
from exoskeleton.emulator.servo import Servo

__all__ = ["DEFAULT_IDS", "DEFAULT_MODELS", "DynamixelEmulator", "EmulatorProcess", "ScriptedTrajectory",
           "Servo", "ServoChain", "StreamedPose", "sine_trajectory"]
