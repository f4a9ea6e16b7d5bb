"""Configuration of the leader arm: bus, trigger, teleoperation and safety (plain dataclasses).

These are the schemas of the Hydra group ``conf/exo/*.yaml`` (registered by ``tactic_data.exo_stage``);
``exoskeleton`` itself does not depend on Hydra, so any caller can build them in code.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from exoskeleton import control_table as ct


@dataclass
class ExoBusConfig:
    port: str = "/dev/ttyUSB0"  # serial device of the U2D2 (or the emulator's pty)
    baud_rate: int = 4_000_000  # bps; the servos' Baud Rate register must match (index 6 = 4 Mbps)
    joint_ids: list[int] = field(default_factory=lambda: [1, 2, 3, 4, 5, 6, 7])  # servo ids of joints 1..7
    trigger_id: int = 8  # servo id of the trigger handle
    joint_model: int = ct.MODEL_XC330_M288  # model number every joint servo must report on PING
    trigger_model: int = ct.MODEL_XL330_M077  # model number the trigger servo must report on PING
    return_delay_time: int = 0  # Return Delay Time register (x2 us) written at connect when different
    retries: int = 2  # extra attempts of a failed read before it is reported as a failure
    read_block_s: float = 0.002  # serial read timeout: wait for reply bytes in select() (0: the SDK's busy poll)
    trigger_spring_current: int = 0  # >0: trigger in current-based position mode with this goal current (mA) as a return spring
    trigger_spring_position: int = 2048  # goal position (ticks) the spring returns the trigger to


@dataclass
class TriggerConfig:
    press_rad: float = 0.35  # trigger angle from released (rad) above which it counts as pressed
    release_rad: float = 0.15  # angle below which it counts as released again (hysteresis: < press_rad)
    direction: int = 1  # +1 or -1: sign of the shaft angle when pressing
    mode: str = "toggle"  # toggle: each press starts/stops recording; hold: record while pressed


@dataclass
class TeleopConfig:
    rate_hz: float = 40.0  # joint-velocity command rate
    kp: float = 6.0  # 1/s, feedback gain from target error to velocity
    feedforward: bool = True  # add the target's own velocity (finite difference of targets)
    velocity_scale: float = 1.0  # fraction of the robot's velocity limits the teleop may use
    position_margin_rad: float = 0.02  # targets and commands stay this far inside the position limits
    max_command_step_rad: float = 0.02  # bound on any joint's commanded motion per tick (|v| / rate_hz), rad
    max_target_step_rad: float = 0.3  # a target change larger than this between two ticks holds the robot
    stale_timeout_s: float = 0.05  # no exoskeleton sample younger than this holds the robot (bus lost)
    pair_tolerance_rad: float = 0.05  # per-joint agreement needed before teleoperation engages
    pair_mode: str = "approach"  # approach: move the robot slowly to the exoskeleton; refuse: do not move
    approach_speed_rad_s: float = 0.2  # per-joint speed bound while approaching
    approach_max_delta_rad: float = 1.5  # farther than this on any joint: refuse even in approach mode
    auto_repair: bool = True  # after a hold clears, pair again automatically (never jumping)


@dataclass
class ExoConfig:
    bus: ExoBusConfig = field(default_factory=ExoBusConfig)  # the Dynamixel bus
    trigger: TriggerConfig = field(default_factory=TriggerConfig)  # recording trigger
    teleop: TeleopConfig = field(default_factory=TeleopConfig)  # mapping, clamping, pairing, safety
    calibration: str = "exo_calibration.json"  # calibration file written by `tactic exo-calibrate`
    joint_directions: list[int] = field(default_factory=lambda: [1] * 7)  # +1/-1 per joint: servo sense vs robot joint
    joint_scales: list[float] = field(default_factory=lambda: [1.0] * 7)  # robot rad per servo rad (gearing of the replica)
    read_rate_hz: float = 250.0  # rate of the background reader (>= 200 Hz)
