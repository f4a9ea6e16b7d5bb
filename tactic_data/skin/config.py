"""Schemas of the ``skin`` config group (conf/skin/*.yaml): the UDP driver and the board emulator."""

from __future__ import annotations

from dataclasses import dataclass, field

from tactic_data.stage import register_schema


@dataclass
class SkinDriverConfig:
    bind_host: str = "127.0.0.1"  # address the driver's UDP socket binds to (0.0.0.0 for the real boards)
    bind_port: int = 5005  # UDP port the boards send to (0: any free port, see SkinDriver.address)
    publish_hz: float = 100.0  # rate of the published force vector
    sample_hz: float = 800.0  # boards' sample rate (sets the low-pass coefficient)
    median_window: int = 5  # samples in the median filter (odd)
    lowpass_hz: float = 30.0  # cut-off of the first-order low-pass after the median
    calibration: str = ""  # skin calibration JSON from `tactic skin-calibrate` ("" = pass one in code)
    auto_tare: bool = True  # tare by itself once every board's window is stable
    tare_window_s: float = 0.25  # window of raw readings a tare averages
    tare_max_std: float = 6.0  # ADC counts: a tare is refused if any channel's std in the window is above
    board_timeout_s: float = 0.05  # no packet from a board for this long: DISCONNECTED
    reorder_window_s: float = 0.02  # a sequence gap not filled within this is counted lost
    low_battery_mv: int = 3500  # battery below this: LOW_BATTERY
    inactive_window: int = 40  # samples: a channel that does not change (or sits at 0/4095) this long is INACTIVE
    flag_hold_s: float = 0.5  # transient flags (loss, reorder, duplicate, corrupt) stay up this long
    poll_interval_s: float = 0.0  # drain the socket this often between publish ticks (0: only at each tick)
    realtime_priority: int = 0  # >0: SCHED_FIFO priority of the driver thread (Linux, needs CAP_SYS_NICE)
    log_interval_s: float = 10.0  # log the counters this often (0: only at stop)
    history: int = 4096  # published frames kept for drain()
    socket_buffer_bytes: int = 4_194_304  # SO_RCVBUF requested


@dataclass
class SkinEmulatorConfig:
    rate_hz: float = 800.0  # packets per board per second
    noise_lsb: float = 2.0  # ADC noise std, counts
    battery_mv: int = 4000  # reported battery voltage
    seed: int = 0  # seeds the per-channel gains/offsets (the emulated skin's truth) and the noise


@dataclass
class SkinConfig:
    driver: SkinDriverConfig = field(default_factory=SkinDriverConfig)  # the UDP driver
    emulator: SkinEmulatorConfig = field(default_factory=SkinEmulatorConfig)  # used when the boards are emulated
    emulated: bool = True  # true: run the 4-board emulator on loopback; false: real boards


register_schema("skin_schema", SkinConfig, group="skin")
