"""The 22-pad tactile skin: UDP packet format, 4-board emulator, driver (tare, filter, calibrate, watchdog).

- :mod:`tactic_data.skin.packet` — the versioned packet (documented byte by byte there and in docs/hardware.md)
- :class:`SkinEmulator` — 4 boards x 800 Hz on loopback, from a profile or the simulator's pad forces
- :class:`SkinDriver` — the driver; :class:`SkinFrame` its 100 Hz output; :class:`PadStatus` the flags
- :class:`SkinCalibration` — per-channel linear raw -> N, fitted by `tactic skin-calibrate`
"""

from tactic_data.skin.calibration import SkinCalibration, SkinCalibrationError
from tactic_data.skin.config import SkinConfig, SkinDriverConfig, SkinEmulatorConfig
from tactic_data.skin.driver import DriverState, PadStatus, SkinDriver, SkinFrame, TareResult
from tactic_data.skin.emulator import SkinEmulator, random_calibration
from tactic_data.skin.layout import BOARDS, N_PADS

__all__ = ["BOARDS", "DriverState", "N_PADS", "PadStatus", "SkinCalibration", "SkinCalibrationError",
           "SkinConfig", "SkinDriver", "SkinDriverConfig", "SkinEmulator", "SkinEmulatorConfig", "SkinFrame",
           "TareResult", "random_calibration"]
