"""Control tables of the XC330-M288-T (joints) and XL330-M077-T (trigger), protocol 2.0 firmware.

Both belong to the X330 family and share one layout (ROBOTIS e-Manual); they differ in model number
and a few defaults. Addresses below 64 are EEPROM (writable only with torque off), the rest RAM.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

MODEL_XC330_M288 = 1240
MODEL_XL330_M077 = 1190
MODEL_NAMES = {MODEL_XC330_M288: "XC330-M288-T", MODEL_XL330_M077: "XL330-M077-T"}

EEPROM_END = 64
TABLE_SIZE = 252  # last valid address + 1 (indirect data 28 ends at 251)

TICKS_PER_REV = 4096
CENTER_TICK = 2048
RAD_PER_TICK = 2.0 * math.pi / TICKS_PER_REV
VELOCITY_UNIT_RPM = 0.229
RAD_S_PER_VELOCITY_UNIT = VELOCITY_UNIT_RPM * 2.0 * math.pi / 60.0
BAUD_RATES = {0: 9600, 1: 57600, 2: 115200, 3: 1_000_000, 4: 2_000_000, 5: 3_000_000, 6: 4_000_000}
OPERATING_MODES = {0: "current", 1: "velocity", 3: "position", 4: "extended position", 5: "current-based position",
                   16: "pwm"}


@dataclass(frozen=True)
class Item:
    address: int
    size: int
    writable: bool
    lo: int | None = None  # inclusive range of accepted values (None: any value of the size)
    hi: int | None = None


# name -> Item. Defaults are in DEFAULTS below (model specific where they differ).
ITEMS: dict[str, Item] = {
    "model_number": Item(0, 2, False),
    "model_information": Item(2, 4, False),
    "firmware_version": Item(6, 1, False),
    "id": Item(7, 1, True, 0, 252),
    "baud_rate": Item(8, 1, True, 0, 6),
    "return_delay_time": Item(9, 1, True, 0, 254),
    "drive_mode": Item(10, 1, True, 0, 13),
    "operating_mode": Item(11, 1, True, 0, 16),
    "secondary_id": Item(12, 1, True, 0, 255),
    "protocol_type": Item(13, 1, True, 1, 2),
    "homing_offset": Item(20, 4, True, -1_044_479, 1_044_479),
    "moving_threshold": Item(24, 4, True, 0, 1023),
    "temperature_limit": Item(31, 1, True, 0, 100),
    "max_voltage_limit": Item(32, 2, True, 31, 70),
    "min_voltage_limit": Item(34, 2, True, 31, 70),
    "pwm_limit": Item(36, 2, True, 0, 885),
    "current_limit": Item(38, 2, True, 0, 2352),
    "velocity_limit": Item(44, 4, True, 0, 2047),
    "max_position_limit": Item(48, 4, True, 0, 4095),
    "min_position_limit": Item(52, 4, True, 0, 4095),
    "startup_configuration": Item(60, 1, True, 0, 3),
    "pwm_slope": Item(62, 1, True, 1, 255),
    "shutdown": Item(63, 1, True, 0, 255),
    "torque_enable": Item(64, 1, True, 0, 1),
    "led": Item(65, 1, True, 0, 1),
    "status_return_level": Item(68, 1, True, 0, 2),
    "registered_instruction": Item(69, 1, False),
    "hardware_error_status": Item(70, 1, False),
    "velocity_i_gain": Item(76, 2, True, 0, 16383),
    "velocity_p_gain": Item(78, 2, True, 0, 16383),
    "position_d_gain": Item(80, 2, True, 0, 16383),
    "position_i_gain": Item(82, 2, True, 0, 16383),
    "position_p_gain": Item(84, 2, True, 0, 16383),
    "feedforward_2nd_gain": Item(88, 2, True, 0, 16383),
    "feedforward_1st_gain": Item(90, 2, True, 0, 16383),
    "bus_watchdog": Item(98, 1, True, 0, 127),
    "goal_pwm": Item(100, 2, True, -885, 885),
    "goal_current": Item(102, 2, True, -2352, 2352),
    "goal_velocity": Item(104, 4, True, -2047, 2047),
    "profile_acceleration": Item(108, 4, True, 0, 32767),
    "profile_velocity": Item(112, 4, True, 0, 32767),
    "goal_position": Item(116, 4, True, -1_048_575, 1_048_575),
    "realtime_tick": Item(120, 2, False),
    "moving": Item(122, 1, False),
    "moving_status": Item(123, 1, False),
    "present_pwm": Item(124, 2, False),
    "present_current": Item(126, 2, False),
    "present_velocity": Item(128, 4, False),
    "present_position": Item(132, 4, False),
    "velocity_trajectory": Item(136, 4, False),
    "position_trajectory": Item(140, 4, False),
    "present_input_voltage": Item(144, 2, False),
    "present_temperature": Item(146, 1, False),
    "backup_ready": Item(147, 1, False),
}
for _k in range(28):  # Indirect Address k+1 (2 bytes each) and Indirect Data k+1 (1 byte each)
    ITEMS[f"indirect_address_{_k + 1}"] = Item(168 + 2 * _k, 2, True, 64, 661)
    ITEMS[f"indirect_data_{_k + 1}"] = Item(224 + _k, 1, True)

SIGNED = {"homing_offset", "goal_pwm", "goal_current", "goal_velocity", "goal_position", "present_pwm",
          "present_current", "present_velocity", "present_position", "velocity_trajectory", "position_trajectory"}

_COMMON_DEFAULTS = {
    "firmware_version": 52, "id": 1, "baud_rate": 1, "return_delay_time": 250, "operating_mode": 3,
    "secondary_id": 255, "protocol_type": 2, "moving_threshold": 10, "temperature_limit": 70,
    "max_voltage_limit": 70, "min_voltage_limit": 35, "pwm_limit": 885, "max_position_limit": 4095,
    "min_position_limit": 0, "pwm_slope": 140, "shutdown": 53, "status_return_level": 2,
    "velocity_i_gain": 1600, "velocity_p_gain": 180, "position_p_gain": 400, "goal_pwm": 885,
    "present_input_voltage": 50, "present_temperature": 30,
}
DEFAULTS: dict[int, dict[str, int]] = {
    MODEL_XC330_M288: {**_COMMON_DEFAULTS, "model_number": MODEL_XC330_M288, "current_limit": 1193,
                       "velocity_limit": 445, "goal_current": 1193},
    MODEL_XL330_M077: {**_COMMON_DEFAULTS, "model_number": MODEL_XL330_M077, "current_limit": 1750,
                       "velocity_limit": 1023, "goal_current": 1750},
}

#: address -> (name, Item) for the first byte of every item.
BY_ADDRESS: dict[int, tuple[str, Item]] = {it.address: (name, it) for name, it in ITEMS.items()}


def ticks_to_rad(ticks: int) -> float:
    """Present Position (ticks, 2048 = centre) to shaft angle in rad (0 at the centre tick)."""
    return (ticks - CENTER_TICK) * RAD_PER_TICK


def rad_to_ticks(angle: float) -> int:
    return int(round(angle / RAD_PER_TICK)) + CENTER_TICK


def to_signed(value: int, size: int) -> int:
    bits = 8 * size
    return value - (1 << bits) if value >= 1 << (bits - 1) else value
